//! The model as a user states it: worlds from their files, parameters and presets, and their
//! one-time conversion to the fixed-point structs of [`crate::layout`].

pub mod family;
pub mod params;
pub mod paths;
pub mod world;

use crate::error::{Error, Result};
use std::path::Path;

/// The most bytes an input file (a world, family or sweep file) may hold: a world has at most
/// 64 obstacles, so a real one is a few kilobytes, and a huge file is refused before parsing.
pub const MAX_INPUT_BYTES: u64 = 1 << 20;

/// Reads an input file as UTF-8 text, refusing one larger than [`MAX_INPUT_BYTES`] before
/// reading it.
/// A number as messages echo it: as written for everyday sizes, in exponent form (`1e308`)
/// beyond them, so that no message prints 309 digits.
pub fn number(x: f64) -> String {
    if x == 0.0 || (x.is_finite() && (1e-4..1e9).contains(&x.abs())) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Reads a world, family or sweep file; the error names the file and keeps the OS's reason.
pub fn read_input(path: &Path) -> Result<String> {
    let read_err = |source| Error::Read {
        path: path.to_path_buf(),
        source,
    };
    let bytes = std::fs::metadata(path).map_err(read_err)?.len();
    if bytes > MAX_INPUT_BYTES {
        return Err(Error::Input {
            path: path.display().to_string(),
            reason: format!(
                "the file holds {bytes} bytes, more than the {MAX_INPUT_BYTES} an input file may hold"
            ),
        });
    }
    let data = std::fs::read(path).map_err(read_err)?;
    String::from_utf8(data).map_err(|e| Error::Input {
        path: path.display().to_string(),
        reason: format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
    })
}

/// A TOML error's message on one line.
pub fn toml_reason(e: &toml::de::Error) -> String {
    e.message()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}
