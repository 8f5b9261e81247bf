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

/// The exception an error raises, its message the command line's but for the options: the
/// error and each cause under it (the OS's reason a file cannot be read), as `amnav: error:`
/// prints them, with each option's mark worded as Python's keyword (`image_size=`,
/// `backend='gpu'`), not as the command line's flag.
pub fn to_py(e: Error) -> PyErr {
    let mut message = e.to_string();
    let mut cause = std::error::Error::source(&e);
    while let Some(c) = cause {
        message = format!("{message}: {c}");
        cause = c.source();
    }
    let message = amnav::word(&message, &keyword);
    match e {
        Error::World { .. }
        | Error::Param { .. }
        | Error::Input { .. }
        | Error::Argument { .. }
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

/// An option's mark as Python's keyword: `⟨frame_size⟩` is `frame_size=`, `⟨backend gpu⟩`
/// is `backend='gpu'`.
pub fn keyword(name: &str, value: Option<&str>) -> String {
    match value {
        Some(value) => format!("{name}={value:?}").replace('"', "'"),
        None => format!("{name}="),
    }
}

/// Adds the package's exceptions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("FolderError", m.py().get_type::<FolderError>())
}
