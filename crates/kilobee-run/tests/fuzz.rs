//! A scenario fuzzer that stays: seeded mutants of every shipped scenario
//! (deleted keys, wrong types, extreme and non-finite numbers, huge arrays,
//! tables as scalars and arrays) go through the scenario reader, and those it
//! accepts are run for one short replicate. Every mutant must be accepted
//! and run, or refused with one short line naming what is wrong; none may
//! panic, and no message may show a Rust type name.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

use kilobee_random::stream;
use kilobee_run::mutants::mutate;
use kilobee_run::{Overrides, Scenario};
use toml::Table;

/// Mutants per shipped scenario: a fixed budget that keeps the test to
/// seconds.
const MUTANTS: usize = 100;

/// Longest message a refused mutant may give, characters.
const MAX_MESSAGE: usize = 300;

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
