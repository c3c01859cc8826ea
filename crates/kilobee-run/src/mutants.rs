//! Mutants of scenario files for robustness tests (the fuzzers in
//! `crates/kilobee-run/tests/fuzz.rs` and `crates/kilobee/tests/fuzz.rs`):
//! one change at a random key of a parsed file, of the kinds users get wrong
//! or attackers try: a deleted key, a wrong type, an extreme or non-finite
//! number, a huge array, a table replaced by something else.
//!
//! ```
//! let mut t: toml::Table = toml::from_str("[swarm]\nn = 35\n").unwrap();
//! let mut rng = kilobee_random::stream::rng(1, 0, 0);
//! let what = kilobee_run::mutants::mutate(&mut t, &mut rng);
//! assert!(what.starts_with("swarm"), "{what}");
//! ```

use kilobee_random::stream::StreamRng;
use kilobee_random::uniform;
use toml::{Table, Value};

/// Every leaf and table of `t` as a dotted path (list entries by index).
fn paths(t: &Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in t {
        let p = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        out.push(p.clone());
        match v {
            Value::Table(inner) => paths(inner, &p, out),
            Value::Array(items) => {
                for (i, item) in items.iter().enumerate().take(3) {
                    let at = format!("{p}.{i}");
                    out.push(at.clone());
                    if let Value::Table(inner) = item {
                        paths(inner, &at, out);
                    }
                }
            }
            _ => {}
        }
    }
}

/// The value at `path`, to replace or delete.
fn slot<'a>(t: &'a mut Table, path: &str) -> Option<(&'a mut Table, String)> {
    let mut parts: Vec<&str> = path.split('.').collect();
    let last = parts.pop()?;
    let mut table = t;
    let mut i = 0;
    while i < parts.len() {
        let next = table.get_mut(parts[i])?;
        table = match next {
            Value::Table(inner) => inner,
            Value::Array(items) => {
                // A list entry: the next part is its index, then its table.
                let idx: usize = parts.get(i + 1)?.parse().ok()?;
                i += 1;
                match items.get_mut(idx)? {
                    Value::Table(inner) => inner,
                    _ => return None,
                }
            }
            _ => return None,
        };
        i += 1;
    }
    table.contains_key(last).then_some((table, last.to_string()))
}

/// One mutation of `t` at a random key, described (`path = value` or
/// `path deleted`); the draws come from `rng`.
pub fn mutate(t: &mut Table, rng: &mut StreamRng) -> String {
    let mut below = |n: usize| ((uniform(rng) * n as f64) as usize).min(n - 1);
    let mut all = Vec::new();
    paths(t, "", &mut all);
    for _ in 0..20 {
        let path = &all[below(all.len())];
        let Some((table, key)) = slot(t, path) else { continue };
        let kind = below(12);
        let value = match kind {
            0 => {
                table.remove(&key);
                return format!("{path} deleted");
            }
            1 => Value::String("x".into()),
            2 => Value::Boolean(true),
            3 => Value::Array(vec![Value::Integer(1), Value::Integer(2)]),
            4 => Value::Table(Table::new()),
            5 => Value::Float(f64::NAN),
            6 => Value::Float(f64::INFINITY),
            7 => Value::Float(1e308),
            8 => Value::Float(-1e308),
            9 => Value::Integer(i64::MAX),
            10 => Value::Integer(-1),
            _ => Value::Array(vec![Value::Integer(1); 100_000]),
        };
        let shown = match &value {
            Value::Array(a) if a.len() > 3 => format!("[1; {}]", a.len()),
            v => v.to_string(),
        };
        table.insert(key, value);
        return format!("{path} = {shown}");
    }
    "unchanged".into()
}
