//! The library's errors as Python exceptions: bad input is a `ValueError` with the command
//! line's message, a refused output folder an `amnav.FolderError`, Ctrl-C a
//! `KeyboardInterrupt`.

use amnav::Error;
use pyo3::exceptions::{
    PyException, PyKeyboardInterrupt, PyMemoryError, PyOSError, PyRuntimeError, PyValueError,
};
use pyo3::prelude::*;

pyo3::create_exception!(
    _amnav,
    FolderError,
    PyException,
    "An output folder was refused: it holds something amnav did not make, or another run."
);

/// The exception an error raises, its message the command line's: the error and each cause
/// under it (the OS's reason a file cannot be read), as `amnav: error:` prints them; an
/// option is named as Python's keyword (`image_size=`), not as the command line's flag.
pub fn to_py(e: Error) -> PyErr {
    let mut message = match &e {
        Error::Option { name, reason } => format!("{name}=: {reason}"),
        Error::Flag { flag, reason } => format!("{}: {reason}", keyword(flag)),
        Error::Sweep { place, reason } => format!("{}: {reason}", keyword(place)),
        e => e.to_string(),
    };
    let mut cause = std::error::Error::source(&e);
    while let Some(c) = cause {
        message = format!("{message}: {c}");
        cause = c.source();
    }
    match e {
        Error::World { .. }
        | Error::Param { .. }
        | Error::Input { .. }
        | Error::Flag { .. }
        | Error::Option { .. }
        | Error::Sweep { .. }
        | Error::Batch(_) => PyValueError::new_err(message),
        Error::Read { .. } | Error::Write { .. } => PyOSError::new_err(message),
        Error::Folder { .. } => FolderError::new_err(message),
        Error::Interrupted => PyKeyboardInterrupt::new_err(message),
        Error::Memory(_) => PyMemoryError::new_err(message),
        Error::Gpu(_) | Error::Render { .. } | Error::Paper { .. } => {
            PyRuntimeError::new_err(message)
        }
    }
}

/// A command-line flag as Python's keyword: `--frame-size` is `frame_size=`, `--backend gpu`
/// is `backend='gpu'`; anything else (a file, a cell) is said as it is.
fn keyword(place: &str) -> String {
    let Some(flag) = place.strip_prefix("--") else {
        return place.to_string();
    };
    let (name, value) = flag.split_once(' ').unwrap_or((flag, ""));
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_lowercase() || c == '-') {
        return place.to_string();
    }
    let name = name.replace('-', "_");
    if value.is_empty() {
        format!("{name}=")
    } else {
        format!("{name}={value:?}").replace('"', "'")
    }
}

/// Adds the package's exceptions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("FolderError", m.py().get_type::<FolderError>())
}
