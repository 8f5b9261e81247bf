//! A CSV file amnav writes (trials.csv, a trace, cells.csv) as columns of NumPy arrays. The
//! arrays are read from the same bytes the files hold, so every value is the file's value
//! (a run's `trials.csv` is made from its records directly, each value the one the file
//! would give: [`trials`]); each array owns the Rust vector it was made into (NumPy's `base`
//! is that buffer).

use numpy::{IntoPyArray, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A column's NumPy dtype.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dtype {
    /// `int64`.
    Int,
    /// `uint32` (codes and hashes).
    UInt,
    /// `float64`; an empty field is NaN, as `pandas.read_csv` reads it.
    Float,
    /// Fixed-width unicode (`<Un`).
    Str,
}

/// One parsed column.
pub enum Column {
    Int(Vec<i64>),
    UInt(Vec<u32>),
    Float(Vec<f64>),
    Str(Vec<String>),
    /// Text already as `<Un` code points: `width` of them a row.
    Codes(Vec<u32>, usize),
}

/// The dtype that holds every value of a column: int64 when each is an integer, float64 when
/// each is a number or empty, text otherwise.
fn infer(values: &[&str]) -> Dtype {
    if !values.is_empty() && values.iter().all(|v| v.parse::<i64>().is_ok()) {
        Dtype::Int
    } else if values
        .iter()
        .all(|v| v.is_empty() || v.parse::<f64>().is_ok())
    {
        Dtype::Float
    } else {
        Dtype::Str
    }
}

fn column(values: &[&str], dtype: Dtype, file: &str, name: &str) -> Result<Column, String> {
    let bad = |v: &str, what: &str| format!("{file}: column `{name}`: `{v}` is not {what}");
    Ok(match dtype {
        Dtype::Int => Column::Int(
            values
                .iter()
                .map(|v| v.parse().map_err(|_| bad(v, "an integer")))
                .collect::<Result<_, _>>()?,
        ),
        Dtype::UInt => Column::UInt(
            values
                .iter()
                .map(|v| v.parse().map_err(|_| bad(v, "a 32-bit unsigned integer")))
                .collect::<Result<_, _>>()?,
        ),
        Dtype::Float => Column::Float(
            values
                .iter()
                .map(|v| {
                    if v.is_empty() {
                        Ok(f64::NAN)
                    } else {
                        v.parse().map_err(|_| bad(v, "a number"))
                    }
                })
                .collect::<Result<_, _>>()?,
        ),
        Dtype::Str => Column::Str(values.iter().map(|v| v.to_string()).collect()),
    })
}

/// Parses `bytes`, a CSV file with a header. With a `schema`, the header must be its names in
/// order and each column takes its dtype; without one, each column's dtype is inferred.
pub fn parse(
    bytes: &[u8],
    file: &str,
    schema: Option<&[(&str, Dtype)]>,
) -> Result<Vec<(String, Column)>, String> {
    let mut reader = csv::Reader::from_reader(bytes);
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| format!("{file}: {e}"))?
        .iter()
        .map(str::to_string)
        .collect();
    if let Some(schema) = schema {
        let names: Vec<&str> = schema.iter().map(|(n, _)| *n).collect();
        if header != names {
            return Err(format!(
                "{file}: its columns are {header:?}, not the {names:?} this package reads"
            ));
        }
    }
    let rows: Vec<csv::StringRecord> = reader
        .records()
        .collect::<Result<_, _>>()
        .map_err(|e| format!("{file}: {e}"))?;
    header
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let values: Vec<&str> = rows.iter().map(|r| r.get(c).unwrap_or("")).collect();
            let dtype = schema.map_or_else(|| infer(&values), |s| s[c].1);
            Ok((name.clone(), column(&values, dtype, file, name)?))
        })
        .collect()
}

/// A run's `trials.csv` as columns, made from its records directly: each value what the file
/// holds and [`parse`] would read from it (lengths as written to 6 decimals,
/// [`amnav::metres_as_written`]; no first punishment is NaN), in its columns' order, with no
/// text in between.
pub fn trials(batch: &amnav::Batch, outcome: &amnav::Outcome) -> Vec<(String, Column)> {
    let robots = batch.has_robots();
    let rows: usize = batch
        .jobs
        .iter()
        .map(|j| batch.params[j.params].trials as usize)
        .sum();
    // The integer columns, in the file's order: world to retreats, then robot and contacts.
    let mut ints: Vec<Vec<i64>> = (0..13).map(|_| Vec::with_capacity(rows)).collect();
    // "reached" or "timeout", seven code points each.
    let mut outcomes = Vec::with_capacity(rows * 7);
    let mut floats: [Vec<f64>; 3] = std::array::from_fn(|_| Vec::with_capacity(rows));
    let mut codes = Vec::with_capacity(rows);
    for (i, job) in batch.jobs.iter().enumerate() {
        for t in 0..batch.params[job.params].trials as usize {
            let r = outcome.record(i, t);
            let c = &r.counts;
            let row = [
                batch.worlds[job.world].index as i64,
                i as i64,
                job.seed as i64,
                t as i64 + 1,
                r.decisions as i64,
                c.obstacle_punishments as i64,
                c.target_punishments as i64,
                c.stall_punishments as i64,
                c.rewards as i64,
                c.collisions as i64,
                c.retreats as i64,
                job.robot as i64,
                r.contacts as i64,
            ];
            for (column, value) in ints.iter_mut().zip(row) {
                column.push(value);
            }
            let reached = r.outcome == amnav::OUTCOME_REACHED;
            let word = if reached { "reached" } else { "timeout" };
            outcomes.extend(word.chars().map(|c| c as u32));
            floats[0].push(amnav::metres_as_written(r.path_length() as i64));
            floats[1].push(amnav::metres_as_written(r.final_distance as i64));
            let first = c.first_punishment;
            floats[2].push(if first == 0 { f64::NAN } else { first as f64 });
            codes.push(r.memory_code);
        }
    }
    let mut ints = ints.into_iter().map(Column::Int);
    let mut floats = floats.into_iter().map(Column::Float);
    let mut columns: Vec<Column> = ints.by_ref().take(4).collect();
    columns.push(Column::Codes(outcomes, 7));
    columns.extend(ints.by_ref().take(7));
    columns.extend(floats.by_ref());
    columns.push(Column::UInt(codes));
    let mut names = amnav::schema::TRIALS.to_vec();
    if robots {
        names.extend(amnav::schema::TRIALS_ROBOTS);
        columns.extend(ints);
    }
    names
        .into_iter()
        .map(|(name, _)| name.to_string())
        .zip(columns)
        .collect()
}

/// A text column as a fixed-width unicode array: the UCS-4 code points of each value, padded
/// with zeros to the widest, in one `u32` vector that NumPy then views as `<Un`.
fn text_array<'py>(py: Python<'py>, values: Vec<String>) -> PyResult<Bound<'py, PyAny>> {
    let width = values
        .iter()
        .map(|v| v.chars().count())
        .max()
        .unwrap_or(0)
        .max(1);
    let mut codes = vec![0u32; values.len() * width];
    for (row, value) in values.iter().enumerate() {
        for (k, ch) in value.chars().enumerate() {
            codes[row * width + k] = ch as u32;
        }
    }
    codes_array(py, codes, width)
}

/// Code points, `width` a row, viewed as a `<Un` array of their rows.
fn codes_array(py: Python<'_>, codes: Vec<u32>, width: usize) -> PyResult<Bound<'_, PyAny>> {
    let n = codes.len() / width;
    let grid = codes.into_pyarray(py).reshape([n, width])?;
    grid.call_method1("view", (format!("<U{width}"),))?
        .call_method1("reshape", (n,))
}

/// The columns as a dict of NumPy arrays, in the file's order.
pub fn to_dict(py: Python<'_>, columns: Vec<(String, Column)>) -> PyResult<Bound<'_, PyDict>> {
    let dict = PyDict::new(py);
    for (name, column) in columns {
        match column {
            Column::Int(v) => dict.set_item(name, v.into_pyarray(py))?,
            Column::UInt(v) => dict.set_item(name, v.into_pyarray(py))?,
            Column::Float(v) => dict.set_item(name, v.into_pyarray(py))?,
            Column::Str(v) => dict.set_item(name, text_array(py, v)?)?,
            Column::Codes(v, width) => dict.set_item(name, codes_array(py, v, width)?)?,
        }
    }
    Ok(dict)
}
