//! Edits of a scenario's TOML table by dotted path (`model.sites.0.discovery`):
//! what sweep axes, the study and the Python package change.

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
}
