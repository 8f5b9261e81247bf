//! The library's one error type: every variant says what went wrong and where.
//!
//! An option of a command is named in a message as the library declares it, between angle
//! brackets: `⟨seeds⟩`, or with a value `⟨backend gpu⟩`. The library never spells a front
//! end's syntax; each front end words the marks for its users with [`word`]: the command line
//! as `--seeds` and `--backend gpu`, Python as `seeds=` and `backend='gpu'`.

use std::path::PathBuf;

/// Where an option's mark begins in a message: `⟨name⟩` or `⟨name value⟩`.
pub const OPTION_OPEN: char = '⟨';
/// Where an option's mark ends.
pub const OPTION_CLOSE: char = '⟩';

/// How a front end spells an option: its name (`image_size`) and the value the message gives
/// it, if any.
pub type Spell<'a> = &'a dyn Fn(&str, Option<&str>) -> String;

/// `text` with each option's mark (`⟨name⟩`, `⟨name value⟩`) spelled by `spell`. A mark whose
/// name is not an option's (lower-case letters, digits and `_`) is left as it is.
pub fn word(text: &str, spell: Spell<'_>) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(open) = rest.find(OPTION_OPEN) {
        out.push_str(&rest[..open]);
        let inner = &rest[open + OPTION_OPEN.len_utf8()..];
        let Some(close) = inner.find(OPTION_CLOSE) else {
            out.push_str(&rest[open..]);
            return out;
        };
        let mark = &inner[..close];
        let (name, value) = match mark.split_once(' ') {
            Some((name, value)) => (name, Some(value)),
            None => (mark, None),
        };
        let is_name = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
        if is_name {
            out.push_str(&spell(name, value));
        } else {
            out.push(OPTION_OPEN);
            out.push_str(mark);
            out.push(OPTION_CLOSE);
        }
        rest = &inner[close + OPTION_CLOSE.len_utf8()..];
    }
    out.push_str(rest);
    out
}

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
    /// A sweep was refused: where (an option's mark, a file and line, an output folder) and
    /// why.
    #[error("{place}: {reason}")]
    Sweep {
        /// Where: an option's mark (`⟨grid⟩`), a file and line, or a folder.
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
    /// An argument of a call was refused (a session's `actions`, `reset_mask`), named as the
    /// call takes it.
    #[error("{name}: {reason}")]
    Argument {
        /// The argument.
        name: String,
        /// Why.
        reason: String,
    },
    /// An option of a command had a bad value. It is named as the library declares it
    /// (`seeds`, `image_size`: `crate::options` of the amnav crate), in its mark (`⟨seeds⟩`),
    /// which each front end words for its users ([`word`]): the command line as
    /// `--image-size`, Python as `image_size=`.
    #[error("⟨{name}⟩: {reason}")]
    Option {
        /// The option's name, and after a space the value refused, if the message gives it
        /// (`backend gpu`).
        name: String,
        /// Why.
        reason: String,
    },
}

/// A result whose error is an [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::word;

    fn spell(name: &str, value: Option<&str>) -> String {
        match value {
            Some(v) => format!("[{name}={v}]"),
            None => format!("[{name}]"),
        }
    }

    #[test]
    fn marks_are_spelled_and_the_rest_kept() {
        assert_eq!(
            word(
                "⟨image_size⟩: give ⟨backend gpu⟩ or ⟨Not A Name⟩, ⟨open",
                &spell
            ),
            "[image_size]: give [backend=gpu] or ⟨Not A Name⟩, ⟨open"
        );
        assert_eq!(word("no marks", &spell), "no marks");
    }
}
