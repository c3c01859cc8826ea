//! Tables must be tables. serde reads a struct from an array by position
//! (`robot = [1, 2]` would set `robot.loop_s = 1` and `robot.speed = 2`),
//! so before serde reads a file, every key that the file's layout holds as a
//! table is checked to be one, against the layout of a sample scenario that
//! has every kind of table; TOML date-times, which no key takes, are refused
//! too. serde's own messages are then put in words without Rust type names.

use std::sync::LazyLock;

use toml::{Table, Value};

use super::ScenarioError;
use super::file::FileScenario;

/// A scenario with one of every table the layout has, lists of tables
/// included, as the layout writes it back: the shapes to check against.
const SAMPLE: &str = r#"
[model]
lambda = 0.5
sites = [{ quality = 7, discovery = 0.1 }]
[decision]
defines = { X = 1 }
[[group]]
count = 1
defines = { X = 1 }
led_states = { green = 1 }
"#;

static SHAPES: LazyLock<Table> = LazyLock::new(|| {
    let sample: FileScenario = toml::from_str(SAMPLE).expect("the sample scenario reads");
    Table::try_from(&sample).expect("the sample scenario writes")
});

/// Longest excerpt of a value quoted in a message, characters.
const EXCERPT: usize = 40;

/// Checks that every key of `input` held as a table in the layout is a
/// table (every element a table, for lists of tables), and that no value is
/// a date-time.
///
/// # Errors
///
/// [`ScenarioError::Invalid`] naming the first key in file order that is
/// not, with a short excerpt of its value.
pub(super) fn check(input: &Table, file: &str) -> Result<(), ScenarioError> {
    walk(input, Some(&SHAPES), "").map_err(|message| ScenarioError::Invalid { file: file.to_string(), message })
}

fn walk(input: &Table, shapes: Option<&Table>, prefix: &str) -> Result<(), String> {
    for (key, value) in input {
        let path = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
        let shape = shapes.and_then(|s| s.get(key));
        check_value(value, shape, &path)?;
    }
    Ok(())
}

fn check_value(value: &Value, shape: Option<&Value>, path: &str) -> Result<(), String> {
    match (value, shape) {
        (Value::Datetime(_), _) => Err(format!("{path} = {}: a date-time, which no key takes", excerpt(value))),
        (Value::Table(t), Some(Value::Table(s))) => walk(t, Some(s), path),
        (_, Some(Value::Table(_))) => Err(format!(
            "{path} = {}: must be a table (a [{path}] section, or {path} = {{ key = value, ... }})",
            excerpt(value)
        )),
        (Value::Array(items), Some(Value::Array(s))) if matches!(s.first(), Some(Value::Table(_))) => {
            for (i, item) in items.iter().enumerate() {
                let at = format!("{path}.{i}");
                if !item.is_table() {
                    return Err(format!("{at} = {}: each entry of {path} must be a table", excerpt(item)));
                }
                check_value(item, s.first(), &at)?;
            }
            Ok(())
        }
        (Value::Table(t), _) => walk(t, None, path),
        (Value::Array(items), _) => {
            items.iter().enumerate().try_for_each(|(i, item)| check_value(item, None, &format!("{path}.{i}")))
        }
        _ => Ok(()),
    }
}

/// `value` as TOML, cut to [`EXCERPT`] characters.
pub(crate) fn excerpt(value: &Value) -> String {
    let text = value.to_string();
    if text.chars().count() <= EXCERPT {
        return text;
    }
    let cut: String = text.chars().take(EXCERPT).collect();
    format!("{cut}...")
}

/// serde's message without Rust type names: `struct FileTime` is "a table",
/// `untagged enum ProgramFiles` "any of the forms the key takes",
/// `$__toml_private_datetime` "a date-time".
pub(crate) fn plain(message: &str) -> String {
    let mut out =
        short_quotes(&kilobee_model::short_numbers(&message.replace("$__toml_private_datetime", "a date-time")));
    for (kind, words) in [
        ("data did not match any variant of untagged enum ", "a value of none of the forms the key takes"),
        ("expected struct ", "expected a table"),
        ("untagged enum ", "any of the forms the key takes"),
        ("variant of enum ", "one of the names the key takes"),
        ("expected enum ", "expected one of the names the key takes"),
    ] {
        while let Some(at) = out.find(kind) {
            let rest = &out[at + kind.len()..];
            let name = rest.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(rest.len());
            out = format!("{}{words}{}", &out[..at], &rest[name..]);
        }
    }
    out
}

/// serde quotes the value it refused in backticks: a long quote is shown by
/// its start (long numbers are shortened before, by
/// [`kilobee_model::short_numbers`]).
fn short_quotes(message: &str) -> String {
    let parts: Vec<&str> = message.split('`').collect();
    let mut out = String::with_capacity(message.len().min(400));
    for (i, part) in parts.iter().enumerate() {
        if i > 0 {
            out.push('`');
        }
        // Odd parts lie between backticks.
        if i % 2 == 1 && i + 1 < parts.len() && part.chars().count() > EXCERPT {
            out.extend(part.chars().take(EXCERPT));
            out.push_str("...");
        } else {
            out.push_str(part);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shape_error(text: &str) -> String {
        let t: Table = toml::from_str(text).unwrap();
        check(&t, "s.toml").unwrap_err().to_string()
    }

    #[test]
    fn tables_given_as_arrays_or_scalars_are_refused_naming_the_key() {
        let e = shape_error("robot = [1, 2]\n");
        assert_eq!(e, "s.toml: robot = [1, 2]: must be a table (a [robot] section, or robot = { key = value, ... })");
        assert!(shape_error("time = [5, 1]\n").starts_with("s.toml: time = [5, 1]: must be a table"));
        assert!(shape_error("[decision]\nled_states = 3\n").contains("decision.led_states = 3: must be a table"));
        let e = shape_error("[model]\nlambda = 0.5\nsites = [{ quality = 7 }, [1, 2]]\n");
        assert!(e.contains("model.sites.1 = [1, 2]: each entry of model.sites must be a table"), "{e}");
        let e = shape_error("[[group]]\ncount = 1\nled_states = [1]\n");
        assert!(e.contains("group.0.led_states = [1]: must be a table"), "{e}");
        assert!(shape_error("seed = 1979-05-27\n").contains("seed = 1979-05-27: a date-time"));
        let long = format!("ir = [{}]\n", vec!["1"; 3000].join(", "));
        let e = shape_error(&long);
        assert!(e.len() < 200 && e.contains("ir = [1, 1, 1"), "{e}");
    }

    #[test]
    fn every_shipped_scenario_has_the_right_shapes() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let mut n = 0;
        for e in std::fs::read_dir(dir).unwrap() {
            let path = e.unwrap().path();
            if path.extension().is_some_and(|x| x == "toml") {
                let t: Table = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
                check(&t, &path.display().to_string()).unwrap();
                n += 1;
            }
        }
        assert!(n > 10, "{n} scenarios");
    }

    #[test]
    fn long_quoted_values_are_cut() {
        let huge = format!("invalid type: floating point `-1{}.0`, expected a sequence", "0".repeat(308));
        assert_eq!(plain(&huge), "invalid type: floating point `-1e308`, expected a sequence");
        let long = format!("invalid type: string `{}`, expected a number", "a".repeat(100));
        assert_eq!(plain(&long), format!("invalid type: string `{}...`, expected a number", "a".repeat(40)));
    }

    #[test]
    fn messages_lose_rust_type_names() {
        assert_eq!(
            plain("invalid type: integer `5`, expected struct FileTime"),
            "invalid type: integer `5`, expected a table"
        );
        assert_eq!(
            plain("data did not match any variant of untagged enum ProgramFiles"),
            "a value of none of the forms the key takes"
        );
        assert_eq!(
            plain("invalid type: map, expected $__toml_private_datetime"),
            "invalid type: map, expected a date-time"
        );
    }
}
