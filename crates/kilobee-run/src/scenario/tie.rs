//! Defines tied to scenario values: `LAMBDA = "model.lambda * 100"` gives a C
//! program the scenario's own lambda in percent, so that one value is the
//! source of truth and a sweep over `model.lambda` reaches the program.
//!
//! A define's text is a tie when it starts with a scenario table's name and a
//! dot (`model.`, `time.`, `decision.`, ...): `PATH` or `PATH * NUMBER`. The
//! value at `PATH` in the resolved scenario (defaults filled in, already
//! range-checked by its own table's validation) times `NUMBER` is rounded to
//! the nearest whole number, since Kilobot programs compute in integers.

use kilobee_kilobots::params::Define;

/// Tables a tie may read; `group` and the defines themselves are not among
/// them (a tie cannot read another tie).
const TABLES: [&str; 10] = ["model", "swarm", "time", "arena", "network", "robot", "ir", "walk", "decision", "record"];

/// A define's tie: the dotted path it reads and the factor it applies.
#[derive(Debug, Clone, PartialEq)]
pub struct Tie {
    /// The scenario key read (`model.sites.0.discovery`).
    pub path: String,
    /// The factor applied before rounding (1 without `* NUMBER`).
    pub scale: f64,
}

/// The tie of `define`, if its text is one.
///
/// # Errors
///
/// A message when the text starts as a tie but does not read as
/// `PATH` or `PATH * NUMBER`.
pub fn parse(define: &Define) -> Result<Option<Tie>, String> {
    let Define::Text(text) = define else { return Ok(None) };
    let text = text.trim();
    let first = text.split(['.', ' ', '*']).next().unwrap_or("");
    if !TABLES.contains(&first) || !text[first.len()..].starts_with('.') {
        return Ok(None);
    }
    let shape =
        || format!("\"{text}\": a tie reads \"PATH\" or \"PATH * NUMBER\" (for example \"model.lambda * 100\")");
    let (path, scale) = match text.split_once('*') {
        None => (text, 1.0),
        Some((path, factor)) => {
            let scale: f64 = factor.trim().parse().map_err(|_| shape())?;
            if !scale.is_finite() {
                return Err(shape());
            }
            (path.trim(), scale)
        }
    };
    let well_formed =
        path.split('.').all(|p| !p.is_empty() && p.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'));
    if !well_formed || path.starts_with("decision.defines") {
        return Err(shape());
    }
    Ok(Some(Tie { path: path.to_string(), scale }))
}

/// The value at `path` in `table` (list items by index).
pub(super) fn lookup<'a>(table: &'a toml::Table, path: &str) -> Option<&'a toml::Value> {
    let mut parts = path.split('.');
    let mut cur = table.get(parts.next()?)?;
    for part in parts {
        cur = match cur {
            toml::Value::Table(t) => t.get(part)?,
            toml::Value::Array(a) => a.get(part.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(cur)
}

/// The whole number `tie` gives in the resolved scenario `table`.
///
/// # Errors
///
/// A message when the path names no number in the scenario, or the product
/// is beyond what a C `long` holds exactly.
pub fn evaluate(tie: &Tie, table: &toml::Table) -> Result<i64, String> {
    let x = match lookup(table, &tie.path) {
        Some(toml::Value::Integer(i)) => *i as f64,
        Some(toml::Value::Float(x)) => *x,
        Some(v) => return Err(format!("{} is {v}, not a number", tie.path)),
        None => return Err(format!("{} is not a key of this scenario", tie.path)),
    };
    let y = (x * tie.scale).round();
    if y.abs() > 2f64.powi(53) {
        return Err(format!("{} x {} = {y} is beyond 2^53", tie.path, tie.scale));
    }
    Ok(y as i64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(s: &str) -> Define {
        Define::Text(s.into())
    }

    #[test]
    fn ties_read_a_path_and_a_factor() {
        let t = parse(&text("model.lambda * 100")).unwrap().unwrap();
        assert_eq!(t, Tie { path: "model.lambda".into(), scale: 100.0 });
        let t = parse(&text(" model.sites.1.quality ")).unwrap().unwrap();
        assert_eq!((t.path.as_str(), t.scale), ("model.sites.1.quality", 1.0));
        for plain in ["\"hello\"", "RGB(1,0,0)", "modelx.y", "models", "3 * model.lambda"] {
            assert_eq!(parse(&text(plain)).unwrap(), None, "{plain}");
        }
        assert_eq!(parse(&Define::Int(3)).unwrap(), None);
        for bad in ["model.lambda x 100", "model.lambda * ten", "model..lambda", "decision.defines.X * 1"] {
            assert!(parse(&text(bad)).unwrap_err().contains("PATH * NUMBER"), "{bad}");
        }
    }

    #[test]
    fn values_are_rounded_products() {
        let table: toml::Table =
            toml::from_str("[model]\nlambda = 0.6\ndance = \"fixed\"\nsites = [{ quality = 7, discovery = 0.304 }]")
                .unwrap();
        let eval = |s: &str| evaluate(&parse(&text(s)).unwrap().unwrap(), &table);
        assert_eq!(eval("model.lambda * 100"), Ok(60));
        assert_eq!(eval("model.sites.0.quality"), Ok(7));
        assert_eq!(eval("model.sites.0.discovery * 100"), Ok(30));
        assert!(eval("model.dance").unwrap_err().contains("not a number"));
        assert!(eval("model.sites.3.quality").unwrap_err().contains("not a key"));
        assert!(eval("model.lambda * 1e300").unwrap_err().contains("2^53"));
    }
}
