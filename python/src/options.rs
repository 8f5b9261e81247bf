//! Python's keywords as the library reads a command's options ([`Given`]): the package passes
//! the options a caller gave as a dict, checked in Python's words for their Python types, and
//! the library reads them into the command's request as it reads the command line's flags.

use crate::errors::to_py;
use amnav::options::{Arg, Field, Given};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyTuple};

/// The options of `fields` in `options` (name to value; `None` is not given).
pub fn given(fields: &'static [Field], options: &Bound<'_, PyDict>) -> PyResult<Given> {
    let mut given = Given::new(fields);
    for (key, value) in options.iter() {
        if value.is_none() {
            continue;
        }
        let name: String = key.extract()?;
        given.set(&name, arg(&value)?).map_err(to_py)?;
    }
    Ok(given)
}

/// A keyword's value as an option's argument: a bool is a flag, a list or tuple several
/// values, anything else one, as its text (a number in decimal).
fn arg(value: &Bound<'_, PyAny>) -> PyResult<Arg> {
    if let Ok(on) = value.cast::<PyBool>() {
        return Ok(Arg::Flag(on.is_true()));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let values = value
            .try_iter()?
            .map(|v| Ok(v?.str()?.to_string()))
            .collect::<PyResult<Vec<String>>>()?;
        return Ok(Arg::Many(values));
    }
    Ok(Arg::One(value.str()?.to_string()))
}
