//! A scenario fuzzer that stays: seeded mutants of every shipped scenario
//! (deleted keys, wrong types, extreme and non-finite numbers, huge arrays,
//! tables as scalars and arrays) go through the scenario reader, and those it
//! accepts are run for one short replicate. Every mutant must be accepted
//! and run, or refused with one short line naming what is wrong; none may
//! panic, and no message may show a Rust type name.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

use kilobee_random::stream::{self, StreamRng};
use kilobee_random::uniform;
use kilobee_run::{Overrides, Scenario};
use toml::{Table, Value};

/// Mutants per shipped scenario: a fixed budget that keeps the test to
/// seconds.
const MUTANTS: usize = 100;

/// Longest message a refused mutant may give, characters.
const MAX_MESSAGE: usize = 300;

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

/// One mutation of `t` at a random path, described.
fn mutate(t: &mut Table, rng: &mut StreamRng) -> String {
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

#[test]
fn mutants_of_every_shipped_scenario_are_run_or_refused_in_one_short_line() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    let (mut accepted, mut refused, mut ran) = (0, 0, 0);
    for (f, path) in files.iter().enumerate() {
        let text = std::fs::read_to_string(path).unwrap();
        let base: Table = toml::from_str(&text).unwrap();
        let file = path.display().to_string();
        // C programs are compiled per define set: their mutants are read, not run.
        let compiles = text.contains("program");
        let mut rng = stream::rng(23, f as u64, 0);
        for m in 0..MUTANTS {
            let mut t = base.clone();
            let what = mutate(&mut t, &mut rng);
            let outcome = catch_unwind(AssertUnwindSafe(|| {
                let s = Scenario::from_table(t, &file, &Overrides::default())?;
                if compiles {
                    return Ok(false);
                }
                // One short replicate of what was accepted.
                let short = s.edit([("replicates", 1.into()), ("time.steps", 2.into()), ("time.transient", 1.into())]);
                let Ok(short) = short else { return Ok(false) };
                if short.model().is_some()
                    && let Err(e) = kilobee_run::run::replicate_stats(&short, 0)
                {
                    check(&e.to_string(), &file, &what);
                }
                Ok::<bool, kilobee_run::ScenarioError>(true)
            }));
            match outcome {
                Err(_) => panic!("{file} mutant {m} ({what}) panicked"),
                Ok(Ok(r)) => {
                    accepted += 1;
                    ran += usize::from(r);
                }
                Ok(Err(e)) => {
                    refused += 1;
                    check(&e.to_string(), &file, &what);
                }
            }
        }
    }
    eprintln!("{} mutants: {accepted} accepted ({ran} run), {refused} refused", accepted + refused);
    assert!(refused > 0 && accepted > 0, "{accepted} accepted, {refused} refused");
}

/// A refusal's message: one line, short, without Rust type names.
fn check(message: &str, file: &str, what: &str) {
    assert!(!message.contains('\n'), "{file} ({what}): several lines: {message}");
    assert!(message.len() <= MAX_MESSAGE, "{file} ({what}): {} characters: {message}", message.len());
    for leak in ["struct ", "enum ", "$__toml", "Option<", "Vec<"] {
        assert!(!message.contains(leak), "{file} ({what}): a Rust type name: {message}");
    }
}
