//! Edits of a scenario's TOML table by dotted path (`model.sites.0.discovery`):
//! what sweep axes, the command line's `--set`, the study and the Python
//! package change. The path rules are [`set_path`]'s, for all of them.

use super::file::FileScenario;
use super::{Overrides, Scenario, ScenarioError, parse_table};

/// Sets the value at a dotted path in `table`, creating missing tables.
///
/// # Errors
///
/// A message naming the part of the path that does not fit: a list index
/// that is not a number or is out of range, or a path that goes inside a
/// value.
pub fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = path.split('.').collect();
    let (first, rest) = parts.split_first().ok_or("an empty path")?;
    if rest.is_empty() {
        table.insert(first.to_string(), value);
        return Ok(());
    }
    let mut cur = table.entry(first.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
    for (i, part) in rest.iter().enumerate() {
        let last = i + 1 == rest.len();
        let next: &mut toml::Value = match cur {
            toml::Value::Table(t) => {
                if last {
                    t.insert(part.to_string(), value);
                    return Ok(());
                }
                t.entry(part.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()))
            }
            toml::Value::Array(a) => {
                let idx: usize = part.parse().map_err(|_| format!("`{part}` indexes a list: allowed a number"))?;
                let len = a.len();
                let slot = a.get_mut(idx).ok_or_else(|| format!("index {idx} of a list of {len}"))?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            _ => return Err(format!("`{part}` is inside a value, not a table or list")),
        };
        cur = next;
    }
    Ok(())
}

/// One `--set KEY=VALUE` of the command line: `KEY` a dotted path as sweep
/// axes take them, `VALUE` read as a TOML value (`0.5`, `80`, `"c"`,
/// `[1, 2]`, `true`), a bare word (`c`, `../robots/bee.c`) taken as a string.
///
/// # Errors
///
/// A one-line message naming the argument when it has no `=`, an empty key
/// or part of a key, or a value that is neither TOML nor a bare word.
pub fn parse_assignment(arg: &str) -> Result<(String, toml::Value), String> {
    let (key, text) = arg
        .split_once('=')
        .ok_or_else(|| format!("--set {arg}: allowed KEY=VALUE (for example --set record.trajectory_every=80)"))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(format!("--set {arg}: `{key}` is not a dotted key (for example model.sites.0.discovery)"));
    }
    let text = text.trim();
    if text.is_empty() {
        return Err(format!("--set {key}=: allowed a value after `=` (\"\" for an empty string)"));
    }
    // TOML has no bare top-level value: read it as the value of a key.
    let parsed = toml::from_str::<toml::Table>(&format!("v = {text}")).ok().filter(|t| t.len() == 1);
    if let Some(v) = parsed.and_then(|mut t| t.remove("v")) {
        return Ok((key.to_string(), v));
    }
    let bare = |c: char| c.is_alphanumeric() || "_-./+:@".contains(c);
    if text.chars().all(bare) {
        return Ok((key.to_string(), toml::Value::String(text.to_string())));
    }
    Err(format!("--set {key}={text}: allowed a TOML value (0.5, 80, \"c\", [1, 2], true) or a bare word"))
}

/// Sets each `(path, value)` in `table`, in order.
///
/// # Errors
///
/// `PATH: what does not fit` for the first path [`set_path`] refuses.
pub fn set_paths<'a>(
    table: &mut toml::Table,
    edits: impl IntoIterator<Item = &'a (String, toml::Value)>,
) -> Result<(), String> {
    for (path, value) in edits {
        set_path(table, path, value.clone()).map_err(|m| format!("{path}: {m}"))?;
    }
    Ok(())
}

impl Scenario {
    /// As [`Scenario::from_toml`], with `edits` set in the file's table
    /// first, as a sweep axis is: the result is the scenario of the file
    /// edited by hand (`--set` on the command line).
    ///
    /// # Errors
    ///
    /// As [`Scenario::from_toml`] for the file itself; for the edits,
    /// [`ScenarioError::Invalid`] naming the key whose path or value does
    /// not fit, and [`ScenarioError::Param`] for values out of range.
    pub fn from_toml_edited(
        text: &str,
        file: &str,
        overrides: &Overrides,
        edits: &[(String, toml::Value)],
    ) -> Result<Self, ScenarioError> {
        if edits.is_empty() {
            return Self::from_toml(text, file, overrides);
        }
        // The file's own errors keep their line and column.
        super::read_raw(text, file)?;
        let invalid = |message: String| ScenarioError::Invalid { file: file.to_string(), message };
        let base = parse_table(text, file)?;
        let mut table = base.clone();
        set_paths(&mut table, edits).map_err(invalid)?;
        Self::from_table(table, file, overrides).map_err(|e| match e {
            ScenarioError::Invalid { message, .. } => invalid(name_the_edit(&base, edits).unwrap_or(message)),
            other => other,
        })
    }
}

/// The first edit whose value does not fit the file's layout (a wrong type,
/// an unknown key), as `KEY = VALUE: why`.
fn name_the_edit(base: &toml::Table, edits: &[(String, toml::Value)]) -> Option<String> {
    let mut table = base.clone();
    for (path, value) in edits {
        set_path(&mut table, path, value.clone()).ok()?;
        let read: Result<FileScenario, toml::de::Error> = toml::Value::Table(table.clone()).try_into();
        if let Err(e) = read {
            return Some(format!("{path} = {value}: {}", e.message().trim()));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_reach_tables_and_lists() {
        let mut t: toml::Table = toml::from_str("[model]\nsites = [{ quality = 7 }, { quality = 10 }]\n").unwrap();
        set_path(&mut t, "model.sites.1.quality", toml::Value::Integer(12)).unwrap();
        set_path(&mut t, "time.steps", toml::Value::Integer(5)).unwrap();
        set_path(&mut t, "seed", toml::Value::Integer(2)).unwrap();
        assert_eq!(t["model"]["sites"][1]["quality"].as_integer(), Some(12));
        assert_eq!(t["time"]["steps"].as_integer(), Some(5));
        assert_eq!(t["seed"].as_integer(), Some(2));
        let e = set_path(&mut t, "model.sites.5.quality", toml::Value::Integer(1)).unwrap_err();
        assert_eq!(e, "index 5 of a list of 2");
        let e = set_path(&mut t, "model.sites.x", toml::Value::Integer(1)).unwrap_err();
        assert_eq!(e, "`x` indexes a list: allowed a number");
        let e = set_path(&mut t, "seed.x.y", toml::Value::Integer(1)).unwrap_err();
        assert_eq!(e, "`x` is inside a value, not a table or list");
    }

    #[test]
    fn assignments_read_toml_values_and_bare_words() {
        let a = |s: &str| parse_assignment(s).map(|(k, v)| format!("{k} {v}"));
        assert_eq!(a("record.trajectory_every=80").unwrap(), "record.trajectory_every 80");
        assert_eq!(a("model.sites.0.discovery = 0.2").unwrap(), "model.sites.0.discovery 0.2");
        assert_eq!(a("decision.controller=c").unwrap(), "decision.controller \"c\"");
        assert_eq!(a("decision.controller=\"c\"").unwrap(), "decision.controller \"c\"");
        assert_eq!(a("record.contacts_delta_t=[1, 2]").unwrap(), "record.contacts_delta_t [1, 2]");
        assert_eq!(a("x=true").unwrap(), "x true");
        assert_eq!(a("decision.program=../robots/bee.c").unwrap(), "decision.program \"../robots/bee.c\"");
        assert_eq!(a("group.1.defines.LAMBDA=-5").unwrap(), "group.1.defines.LAMBDA -5");
        assert!(a("x").unwrap_err().contains("allowed KEY=VALUE"));
        assert!(a("=3").unwrap_err().contains("not a dotted key"));
        assert!(a("model..lambda=3").unwrap_err().contains("not a dotted key"));
        assert!(a("x=").unwrap_err().contains("allowed a value"));
        assert!(a("x=[1, 2").unwrap_err().contains("allowed a TOML value"));
    }

    #[test]
    fn edited_files_name_the_edit() {
        let set = |k: &str, v: toml::Value| vec![(k.to_string(), v)];
        let read = |edits: &[(String, toml::Value)]| {
            Scenario::from_toml_edited(super::super::EXAMPLE, "s.toml", &Overrides::default(), edits)
        };
        let s = read(&set("time.steps", 100.into())).unwrap();
        assert_eq!(s.steps(), 100);
        let e = read(&set("time.steps", "many".into())).unwrap_err().to_string();
        assert!(e.starts_with("s.toml: time.steps = \"many\": ") && !e.contains('\n'), "{e}");
        let e = read(&set("model.lambda", 2.into())).unwrap_err().to_string();
        assert_eq!(e, "s.toml: model.lambda = 2: allowed [0, 1]");
        let e = read(&set("model.sites.7.quality", 2.into())).unwrap_err().to_string();
        assert_eq!(e, "s.toml: model.sites.7.quality: index 7 of a list of 2");
        let e = read(&set("swarm.colour", 2.into())).unwrap_err().to_string();
        assert!(e.contains("swarm.colour = 2: ") && e.contains("colour"), "{e}");
    }
}
