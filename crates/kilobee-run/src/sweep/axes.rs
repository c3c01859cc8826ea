//! Sweep axes: a dotted path and its values, given as a list or as a range
//! `{ from, to, step }`, and the points of their Cartesian product.

use super::{Axis, MAX_POINTS, SweepError};

pub(super) fn show(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

pub(super) fn axis_values(file: &str, path: &str, spec: &toml::Value) -> Result<Vec<toml::Value>, SweepError> {
    let err = |message: String| SweepError::Axis { file: file.to_string(), path: path.to_string(), message };
    match spec {
        toml::Value::Array(values) if !values.is_empty() => Ok(values.clone()),
        toml::Value::Array(_) => Err(err("allowed a non-empty list of values".into())),
        toml::Value::Table(t) => {
            for key in t.keys() {
                if !["from", "to", "step"].contains(&key.as_str()) {
                    return Err(err(format!("unknown key `{key}` in a range: allowed from, to, step")));
                }
            }
            let get = |k: &str| t.get(k).ok_or_else(|| err(format!("a range needs `{k}`")));
            let (from, to, step) = (get("from")?, get("to")?, get("step")?);
            if let (Some(a), Some(b), Some(s)) = (from.as_integer(), to.as_integer(), step.as_integer()) {
                if s <= 0 || b < a {
                    return Err(err(format!("from = {a}, to = {b}, step = {s}: allowed step > 0 and from <= to")));
                }
                let n = ((b - a) / s + 1) as usize;
                if n > MAX_POINTS {
                    return Err(err(format!("{n} values: allowed at most {MAX_POINTS}")));
                }
                return Ok((0..n as i64).map(|i| toml::Value::Integer(a + i * s)).collect());
            }
            let num = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
            let (Some(a), Some(b), Some(s)) = (num(from), num(to), num(step)) else {
                return Err(err("from, to and step must be numbers".into()));
            };
            if !(s > 0.0 && b >= a && a.is_finite() && b.is_finite()) {
                return Err(err(format!("from = {a}, to = {b}, step = {s}: allowed step > 0 and from <= to")));
            }
            let n = ((b - a) / s + 1e-9).floor() as usize + 1;
            if n > MAX_POINTS {
                return Err(err(format!("{n} values: allowed at most {MAX_POINTS}")));
            }
            Ok((0..n).map(|i| toml::Value::Float(a + i as f64 * s)).collect())
        }
        _ => Err(err("allowed a list of values or { from, to, step }".into())),
    }
}

/// The axes of a `[sweep]` table, in the file's key order (toml's
/// `preserve_order`); none when there is no table.
pub(super) fn parse(file: &str, table: Option<toml::Value>) -> Result<Vec<Axis>, SweepError> {
    let mut axes = Vec::new();
    match table {
        None => {}
        Some(toml::Value::Table(t)) => {
            for (path, spec) in t {
                let values = axis_values(file, &path, &spec)?;
                axes.push(Axis { path, values });
            }
        }
        Some(_) => {
            return Err(SweepError::Axis {
                file: file.into(),
                path: "sweep".into(),
                message: "allowed a table".into(),
            });
        }
    }
    let total = axes.iter().try_fold(1usize, |acc, a| acc.checked_mul(a.values.len()));
    if total.is_none_or(|t| t > MAX_POINTS) {
        return Err(SweepError::Axis {
            file: file.into(),
            path: "sweep".into(),
            message: format!("allowed at most {MAX_POINTS} points"),
        });
    }
    Ok(axes)
}

/// Points of the product (checked by [`parse`] to fit).
pub(super) fn count(axes: &[Axis]) -> usize {
    axes.iter().map(|a| a.values.len()).product()
}

/// Each point's values (one per axis), the first axis outermost.
pub(super) fn product(axes: &[Axis]) -> impl Iterator<Item = Vec<toml::Value>> + '_ {
    (0..count(axes)).map(move |p| {
        let mut rem = p;
        let mut values = vec![toml::Value::Boolean(false); axes.len()];
        for (a, axis) in axes.iter().enumerate().rev() {
            values[a] = axis.values[rem % axis.values.len()].clone();
            rem /= axis.values.len();
        }
        values
    })
}

/// A point's values as `path = value, ...`, for messages.
pub(super) fn shown(axes: &[Axis], values: &[toml::Value]) -> String {
    axes.iter().zip(values).map(|(a, v)| format!("{} = {}", a.path, show(v))).collect::<Vec<_>>().join(", ")
}
