//! The scenario fuzzer on the command: seeded mutants of a few shipped
//! scenarios (made short first) run through `kilobee run`. Each must exit 0,
//! or 2 with one short line on stderr and nothing left in `--out`; none may
//! panic or abort. (`crates/kilobee-run/tests/fuzz.rs` reads many more
//! mutants through the library.)

#[allow(dead_code)] // Each test file uses some of the shared helpers.
mod common;

use common::{kilobee, s, scenario, scratch, stderr};

/// Mutants per scenario: each is a process, so a few dozen in all.
const MUTANTS: u64 = 30;

#[test]
fn mutated_scenarios_exit_0_or_2_with_one_line_and_leave_nothing_on_2() {
    let dir = scratch("fuzz");
    let (mut ok, mut refused) = (0, 0);
    for (f, name) in ["symmetric.toml", "quenched.toml", "kilobots.toml", "calibration.toml"].iter().enumerate() {
        // Short runs: one replicate of a few steps or windows.
        let mut base: toml::Table = toml::from_str(&scenario(name)).unwrap();
        base.insert("replicates".into(), 1.into());
        let time = base.entry("time").or_insert(toml::Value::Table(toml::Table::new()));
        if let toml::Value::Table(t) = time {
            t.insert("steps".into(), 3.into());
            t.insert("transient".into(), 1.into());
        }
        let mut rng = kilobee_random::stream::rng(23, 100 + f as u64, 0);
        for m in 0..MUTANTS {
            let mut t = base.clone();
            let what = kilobee_run::mutants::mutate(&mut t, &mut rng);
            let file = dir.join(format!("m{f}-{m}.toml"));
            std::fs::write(&file, toml::to_string(&t).unwrap()).unwrap();
            let out = dir.join(format!("out{f}-{m}"));
            let o = kilobee(&["run", s(&file), "--out", s(&out), "-q"]);
            let e = stderr(&o);
            assert!(!e.contains("panicked"), "{name} ({what}): {e}");
            match o.status.code() {
                Some(0) => ok += 1,
                Some(2) => {
                    refused += 1;
                    assert_eq!(e.trim_end().lines().count(), 1, "{name} ({what}): {e}");
                    assert!(e.len() < 400, "{name} ({what}): {} characters", e.len());
                    assert!(!out.exists(), "{name} ({what}): output left on exit 2");
                }
                other => panic!("{name} ({what}): exit {other:?}: {e}"),
            }
        }
    }
    eprintln!("{} mutants through kilobee run: {ok} ran, {refused} refused", ok + refused);
    assert!(ok > 0 && refused > 0, "{ok} ran, {refused} refused");
}
