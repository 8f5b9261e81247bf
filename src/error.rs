//! The library's one error type: every variant says what went wrong and where.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A world file was refused: the file, the line and the reason.
    #[error("{file}:{line}: {reason}")]
    World {
        file: String,
        line: usize,
        reason: String,
    },
    /// A parameter key or value was refused.
    #[error("parameter `{key}`: {reason}")]
    Param { key: String, reason: String },
    /// A file could not be read.
    #[error("cannot read {}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    /// An output could not be written.
    #[error("cannot write {}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The GPU path could not start or finish: no adapter, a device error, or a batch that
    /// cannot fit the adapter's limits.
    #[error("GPU: {0}")]
    Gpu(String),
    /// A sweep was refused: where (a flag, a file and line, an output folder) and why.
    #[error("{place}: {reason}")]
    Sweep { place: String, reason: String },
    /// A figure could not be drawn.
    #[error("drawing {file}: {reason}")]
    Render { file: String, reason: String },
    /// `amnav paper` could not complete a section: which one and why.
    #[error("amnav paper, {section}: {reason}")]
    Paper { section: String, reason: String },
    /// A command-line flag was refused.
    #[error("{flag}: {reason}")]
    Flag { flag: String, reason: String },
}

pub type Result<T> = std::result::Result<T, Error>;
