//! Fingerprints of resolved scenarios: what a directory of results was made
//! from, so results of one scenario are never taken for another's.
//!
//! A fingerprint is the SHA-256 of a canonical text: the resolved scenario as
//! [`Scenario::to_toml`] writes it (every default filled in, the kilobee
//! version included) plus the coordinates of any positions file, whose
//! contents the TOML only names. When two fingerprints differ,
//! [`first_difference`] names the first field that does.

use std::fmt::Write as _;

use sha2::{Digest, Sha256};

use crate::output::push_f64;
use crate::scenario::Scenario;

/// SHA-256 of `text`, in lower-case hex.
pub fn sha256_hex(text: &str) -> String {
    sha256_hex_bytes(text.as_bytes())
}

/// SHA-256 of `bytes` (a file's contents), in lower-case hex.
pub fn sha256_hex_bytes(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    let mut hex = String::with_capacity(64);
    for b in digest {
        let _ = write!(hex, "{b:02x}");
    }
    hex
}

/// The canonical text of a resolved scenario: its TOML, then one `x,y` line
/// per given position.
pub fn canonical(scenario: &Scenario) -> String {
    let mut text = scenario.to_toml();
    // A C program's bytes depend on the contents of every file the compiler
    // reads for it (with its defines), not only on their names.
    for source in scenario.groups().iter().filter_map(|g| g.source.as_ref()) {
        match kilobee_kilolib::compile::source_fingerprint(source) {
            Ok(digest) => text.push_str(&format!("# program sources {digest}\n")),
            Err(e) => text.push_str(&format!("# program sources unreadable: {e}\n")),
        }
    }
    if let Some(p) = &scenario.positions() {
        text.push_str("# positions\n");
        for [x, y] in &p.points {
            push_f64(&mut text, *x);
            text.push(',');
            push_f64(&mut text, *y);
            text.push('\n');
        }
    }
    text
}

/// Every leaf of a TOML document as `(dotted path, value)`, in document order
/// (list items by index: `model.sites.1.quality`).
pub fn flatten(table: &toml::Table) -> Vec<(String, String)> {
    fn walk(prefix: &str, value: &toml::Value, out: &mut Vec<(String, String)>) {
        match value {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    walk(&join(prefix, k), v, out);
                }
            }
            toml::Value::Array(a) if a.iter().any(|v| v.is_table()) => {
                for (i, v) in a.iter().enumerate() {
                    walk(&join(prefix, &i.to_string()), v, out);
                }
            }
            leaf => out.push((prefix.to_string(), leaf.to_string())),
        }
    }
    fn join(prefix: &str, key: &str) -> String {
        if prefix.is_empty() { key.to_string() } else { format!("{prefix}.{key}") }
    }
    let mut out = Vec::new();
    for (k, v) in table {
        walk(k, v, &mut out);
    }
    out
}

/// The first field whose value differs between two TOML documents, as
/// `(path, old value, new value)`; `"(unset)"` stands for a missing field.
/// `None` when every field agrees (or a text does not parse).
pub fn first_difference(old: &str, new: &str) -> Option<(String, String, String)> {
    let (old, new): (toml::Table, toml::Table) = (toml::from_str(old).ok()?, toml::from_str(new).ok()?);
    let (old, new) = (flatten(&old), flatten(&new));
    let find = |list: &[(String, String)], key: &str| list.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone());
    let unset = || "(unset)".to_string();
    for (k, v) in &new {
        match find(&old, k) {
            Some(o) if &o == v => {}
            o => return Some((k.clone(), o.unwrap_or_else(unset), v.clone())),
        }
    }
    old.iter().find(|(k, _)| find(&new, k).is_none()).map(|(k, v)| (k.clone(), v.clone(), unset()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sha256_of_a_known_text() {
        // FIPS 180-2 example.
        assert_eq!(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    }

    #[test]
    fn a_changed_field_changes_the_fingerprint_and_is_named() {
        let a = Scenario::example();
        let b = a.edit([("model.sites.1.quality", 2.0.into())]).unwrap();
        assert_eq!(sha256_hex(&canonical(&a)), sha256_hex(&canonical(&a.clone())));
        assert_ne!(sha256_hex(&canonical(&a)), sha256_hex(&canonical(&b)));
        let d = first_difference(&a.to_toml(), &b.to_toml()).unwrap();
        assert_eq!(d, ("model.sites.1.quality".to_string(), "10.0".to_string(), "2.0".to_string()));
        assert_eq!(first_difference(&a.to_toml(), &a.to_toml()), None);
        assert_eq!(
            first_difference("a = 1\nb = 2\n", "a = 1\n"),
            Some(("b".to_string(), "2".to_string(), "(unset)".to_string()))
        );
    }
}
