//! Grid axes, `KEY=SPEC`: a list (`retreat_distance=0.1,0.2,0.4`), an inclusive range
//! (`sensor_range=0.2:0.8:0.1`) or a list of words (`memory=hebbian,corrective`).
//!
//! Ranges are stepped in decimal, not in floating point: `0.2:0.8:0.1` is exactly the seven
//! values 0.2, 0.3, ..., 0.8, each written with the most decimals of its three numbers.

use amnav_engine::error::{Error, Result};
use amnav_engine::model::params::param;

/// The most values one axis may hold.
pub const MAX_AXIS_VALUES: usize = 10_000;

/// One swept key and its values, in order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Axis {
    pub key: String,
    /// The spec as written, for the manifest.
    pub spec: String,
    pub values: Vec<String>,
}

/// Whether `key` may be swept: a parameter of SPEC, or `world`, or `preset`, or a family's
/// knob `family.KEY`.
pub fn sweepable(key: &str) -> bool {
    key == "world" || key == "preset" || param(key).is_some() || world_knob(key).is_some()
}

/// The knob of an axis that changes a cell's worlds: a family's `family.KEY`, or `robots` (the
/// robots of each world, as `--robots`).
pub fn world_knob(key: &str) -> Option<&str> {
    family_knob(key).or((key == "robots").then_some("robots"))
}

/// The knob of a `family.KEY` axis.
pub fn family_knob(key: &str) -> Option<&str> {
    key.strip_prefix("family.")
        .filter(|k| amnav_engine::model::family::Family::KNOBS.contains(k))
}

/// Parses `KEY=SPEC`; `place` names where it was written (a flag, or a file and line).
pub fn parse_axis(text: &str, place: &str) -> Result<Axis> {
    let err = |reason: String| Error::Sweep {
        place: place.to_string(),
        reason,
    };
    let (key, spec) = text
        .split_once('=')
        .ok_or_else(|| err(format!("`{text}` is not KEY=SPEC")))?;
    let (key, spec) = (key.trim(), spec.trim());
    if !sweepable(key) {
        return Err(err(format!(
            "`{key}` cannot be swept: it is not a parameter (a key ⟨set⟩ takes), `world`, `preset`, `robots` or a family's knob (family.density, family.gap, family.clearance, family.size)"
        )));
    }
    if spec.is_empty() {
        return Err(err(format!("`{key}` has no values")));
    }
    let values = if spec.contains(':') {
        range(spec).map_err(|reason| err(format!("`{key}={spec}`: {reason}")))?
    } else {
        let values: Vec<String> = spec.split(',').map(|v| v.trim().to_string()).collect();
        if values.iter().any(String::is_empty) {
            return Err(err(format!("`{key}={spec}` has an empty value")));
        }
        values
    };
    if values.len() > MAX_AXIS_VALUES {
        return Err(err(format!(
            "`{key}={spec}` has {} values, more than {MAX_AXIS_VALUES}",
            values.len()
        )));
    }
    for (i, v) in values.iter().enumerate() {
        if let Some(same) = values[..i].iter().find(|u| same_value(u, v)) {
            return Err(err(if same == v {
                format!("`{key}={spec}` lists `{v}` twice")
            } else {
                format!("`{key}={spec}` lists one value twice, as `{same}` and `{v}`")
            }));
        }
    }
    Ok(Axis {
        key: key.to_string(),
        spec: spec.to_string(),
        values,
    })
}

/// A decimal number as an integer and its count of decimals: "-0.25" is (-25, 2).
fn decimal(text: &str) -> std::result::Result<(i128, u32), String> {
    let bad = || format!("`{text}` is not a decimal number");
    let (negative, digits) = match text.strip_prefix('-') {
        Some(rest) => (true, rest),
        None => (false, text.strip_prefix('+').unwrap_or(text)),
    };
    let (whole, fraction) = digits.split_once('.').unwrap_or((digits, ""));
    if (whole.is_empty() && fraction.is_empty())
        || !whole.chars().all(|c| c.is_ascii_digit())
        || !fraction.chars().all(|c| c.is_ascii_digit())
        || whole.len() + fraction.len() > 30
    {
        return Err(bad());
    }
    let magnitude: i128 = format!("{whole}{fraction}").parse().map_err(|_| bad())?;
    Ok((
        if negative { -magnitude } else { magnitude },
        fraction.len() as u32,
    ))
}

/// Writes `value / 10^scale` with exactly `scale` decimals.
fn format_decimal(value: i128, scale: u32) -> String {
    let sign = if value < 0 { "-" } else { "" };
    let m = value.unsigned_abs();
    if scale == 0 {
        return format!("{sign}{m}");
    }
    let p = 10u128.pow(scale);
    format!("{sign}{}.{:0width$}", m / p, m % p, width = scale as usize)
}

/// `LO:HI:STEP`, inclusive: LO, LO + STEP, ... up to HI (HI itself when the steps land on it).
fn range(spec: &str) -> std::result::Result<Vec<String>, String> {
    let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
    if parts.len() != 3 {
        return Err("a range is LO:HI:STEP".into());
    }
    let (lo, hi, step) = (decimal(parts[0])?, decimal(parts[1])?, decimal(parts[2])?);
    let scale = lo.1.max(hi.1).max(step.1);
    let at = |(v, s): (i128, u32)| v * 10i128.pow(scale - s);
    let (lo, hi, step) = (at(lo), at(hi), at(step));
    if step <= 0 {
        return Err("the step must be above 0".into());
    }
    if hi < lo {
        return Err("HI is below LO".into());
    }
    let count = (hi - lo) / step + 1;
    if count > MAX_AXIS_VALUES as i128 {
        return Err(format!(
            "it has {count} values, more than {MAX_AXIS_VALUES}"
        ));
    }
    Ok((0..count)
        .map(|k| format_decimal(lo + k * step, scale))
        .collect())
}

/// Whether two values of an axis are one: the same word, or the same number however written
/// (`0.1`, `0.10`, `1e-1`).
fn same_value(a: &str, b: &str) -> bool {
    a == b
        || matches!(
            (a.parse::<f64>(), b.parse::<f64>()),
            (Ok(x), Ok(y)) if x == y
        )
}

/// The most cells a sweep may hold.
pub const MAX_CELLS: u128 = 1_000_000;

/// How many cells the axes span, checked against [`MAX_CELLS`] before any is made.
pub fn check_cells(axes: &[Axis]) -> Result<usize> {
    let count: u128 = axes.iter().map(|a| a.values.len() as u128).product();
    if count > MAX_CELLS {
        let sizes: Vec<String> = axes
            .iter()
            .map(|a| format!("{} {}", a.values.len(), a.key))
            .collect();
        return Err(Error::Sweep {
            place: "the grid".into(),
            reason: format!(
                "{} makes {count} cells, more than {MAX_CELLS}: sweep fewer values",
                sizes.join(" x ")
            ),
        });
    }
    Ok(count as usize)
}

/// Every combination of the axes' values, the first axis outermost: for each cell, the index
/// of its value on each axis.
pub fn expand(axes: &[Axis]) -> Vec<Vec<usize>> {
    let mut cells = vec![Vec::new()];
    for axis in axes {
        cells = cells
            .into_iter()
            .flat_map(|cell| {
                (0..axis.values.len()).map(move |i| {
                    let mut c = cell.clone();
                    c.push(i);
                    c
                })
            })
            .collect();
    }
    cells
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimals_format_back() {
        assert_eq!(format_decimal(-25, 2), "-0.25");
        assert_eq!(format_decimal(7, 0), "7");
        assert_eq!(format_decimal(5, 3), "0.005");
        assert_eq!(decimal("+1.50"), Ok((150, 2)));
        assert!(decimal("1e3").is_err());
        assert!(decimal(".").is_err());
    }
}
