//! The library's one error type: every variant says what went wrong and where.

use std::path::PathBuf;

/// What went wrong, and where.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A world file was refused: the file, the line and the reason.
    #[error("{file}:{line}: {reason}")]
    World {
        /// The file.
        file: String,
        /// The line, from 1.
        line: usize,
        /// Why.
        reason: String,
    },
    /// A parameter key or value was refused.
    #[error("parameter `{key}`: {reason}")]
    Param {
        /// The key.
        key: String,
        /// Why.
        reason: String,
    },
    /// A file could not be read.
    #[error("cannot read {}", path.display())]
    Read {
        /// The path.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// An output could not be written.
    #[error("cannot write {}", path.display())]
    Write {
        /// The path.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The GPU path could not start or finish: no adapter, a device error, or a batch that
    /// cannot fit the adapter's limits.
    #[error("GPU: {0}")]
    Gpu(String),
    /// A sweep was refused: where (a flag, a file and line, an output folder) and why.
    #[error("{place}: {reason}")]
    Sweep {
        /// Where: a flag, a file and line, or a folder.
        place: String,
        /// Why.
        reason: String,
    },
    /// A figure could not be drawn.
    #[error("drawing {file}: {reason}")]
    Render {
        /// The file.
        file: String,
        /// Why.
        reason: String,
    },
    /// `amnav paper` could not complete a section: which one and why.
    #[error("amnav paper, {section}: {reason}")]
    Paper {
        /// The report's section.
        section: String,
        /// Why.
        reason: String,
    },
    /// An input file was refused as a whole (too large, not text).
    #[error("{path}: {reason}")]
    Input {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
    /// A run was stopped (Ctrl-C, or the caller's stop flag) before it finished.
    #[error("stopped before the batch finished")]
    Interrupted,
    /// A batch whose jobs do not fit its worlds (a world's robots apart).
    #[error("{0}")]
    Batch(String),
    /// A batch that cannot fit in memory, refused before allocating.
    #[error("{0}")]
    Memory(String),
    /// An output folder was refused or could not be claimed: the folder and why.
    #[error("{}: {reason}", folder.display())]
    Folder {
        /// The folder.
        folder: PathBuf,
        /// Why.
        reason: String,
    },
    /// A command-line flag was refused.
    #[error("{flag}: {reason}")]
    /// The flag.
    Flag {
        /// The flag.
        flag: String,
        /// Why.
        reason: String,
    },
    /// An option of a command had a bad value. It is named as the library declares it
    /// (`seeds`, `image_size`: `crate::options` of the amnav crate), and each front end words
    /// it for its users: the command line as `--image-size`, Python as `image_size=`.
    #[error("--{}: {reason}", .name.replace('_', "-"))]
    Option {
        /// The option's name.
        name: String,
        /// Why.
        reason: String,
    },
}

/// A result whose error is an [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
