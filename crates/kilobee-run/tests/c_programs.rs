//! Scenarios whose robots run a C program (`decision.controller = "c"`).

use std::path::{Path, PathBuf};

use kilobee_run::files::{Sinks, write};
use kilobee_run::{Overrides, Scenario, ScenarioError};

fn walk_c() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/walk.c").canonicalize().unwrap()
}

fn scenario_text(program: &Path, extra: &str) -> String {
    format!(
        r#"
level = "kilobots"
seed = 5
replicates = 4
[model]
lambda = 0.6
dance = "fixed"
sites = [ {{ quality = 7, discovery = 0.3 }}, {{ quality = 10, discovery = 0.3 }} ]
[swarm]
n = 12
[time]
steps = 3
transient = 1
[decision]
window = 200
controller = "c"
program = "{}"
{extra}
[record]
trajectory_every = 100
"#,
        program.display()
    )
}

fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml(text, "c.toml", &Overrides::default())
}

/// Parsed, then its program built and loaded (the step before a run).
fn load(text: &str) -> Result<Scenario, ScenarioError> {
    kilobee_run::program::load(parse(text)?)
}

fn outputs(s: &Scenario, threads: usize) -> (Vec<u8>, Vec<u8>) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let (mut ts, mut traj) = (Vec::new(), Vec::new());
        let mut sinks = Sinks::timeseries(&mut ts);
        sinks.trajectory = Some(&mut traj);
        write(s, &mut sinks, &|| {}).unwrap();
        (ts, traj)
    })
}

#[test]
fn a_c_program_runs_in_parallel_replicates_with_identical_bytes() {
    let parsed = parse(&scenario_text(&walk_c(), "defines = { STRAIGHT_MEAN_TICKS = 60 }")).unwrap();
    assert!(parsed.program().is_none(), "parsing loads nothing");
    let e = write(&parsed, &mut Sinks::timeseries(&mut Vec::new()), &|| {}).unwrap_err();
    assert!(matches!(e, kilobee_run::RunError::ProgramNotLoaded), "{e}");
    let s = kilobee_run::program::load(parsed).unwrap();
    assert!(s.program().is_some());
    let one = outputs(&s, 1);
    assert!(one == outputs(&s, 3), "output depends on the thread count");
    // White LEDs count as uncommitted: f_0 = 1 at every window.
    let ts = String::from_utf8(one.0).unwrap();
    assert_eq!(ts.lines().count(), 1 + 4 * 4);
    assert!(ts.lines().skip(1).all(|l| l.split(',').nth(2) == Some("1.0")), "{ts}");
    let traj = String::from_utf8(one.1).unwrap();
    assert!(traj.lines().skip(1).all(|l| l.ends_with(",white")));
    // The resolved scenario names the program by its absolute path and reads back.
    let again = Scenario::from_toml(&s.to_toml(), "/elsewhere/c.toml", &Overrides::default()).unwrap();
    assert_eq!(again.kilobots().decision.program, s.kilobots().decision.program);
    assert!(s.to_toml().contains("STRAIGHT_MEAN_TICKS = 60"));
}

#[test]
fn bad_programs_are_input_errors_naming_the_problem() {
    let dir = std::env::temp_dir().join(format!("kilobee-c-scenarios-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let broken = dir.join("broken.c");
    std::fs::write(&broken, "#include <kilolib.h>\nint main(void) { return undefined_name; }\n").unwrap();
    let e = load(&scenario_text(&broken, "")).unwrap_err();
    assert!(matches!(e, ScenarioError::Program { .. }) && e.to_string().contains("undefined_name"), "{e}");
    let typo = dir.join("typo.c");
    std::fs::write(&typo, "#include <kilolib.h>\nstatic void loop(void) { set_colour(1); }\nint main(void) { kilo_start(0, loop); return 0; }\n").unwrap();
    let e = load(&scenario_text(&typo, "")).unwrap_err().to_string();
    assert!(e.contains("set_colour") && e.contains("docs/emulator.md"), "{e}");
    // Globals are each robot's own (as on the robots): the program loads,
    // and the build's warnings come back as notes, once.
    let globals = dir.join("globals.c");
    std::fs::write(&globals, "#include <kilolib.h>\nuint8_t count;\nstatic void loop(void) { int unused; count++; }\nint main(void) { kilo_start(0, loop); return 0; }\n").unwrap();
    let (s, notes) = kilobee_run::program::load_with_notes(parse(&scenario_text(&globals, "")).unwrap()).unwrap();
    assert!(s.program().is_some());
    assert!(notes.iter().any(|n| n.contains("unused variable") && n.contains("globals.c")), "{notes:?}");
    let footprint = s.program().unwrap().footprint();
    assert!(
        notes.iter().any(|n| n
            .ends_with(&format!("{footprint} B of memory per robot (its copy of the program's globals and statics)"))),
        "{notes:?}"
    );
    let e = parse(&scenario_text(&walk_c(), "").replace("controller = \"c\"", "controller = \"bee\"")).unwrap_err();
    assert!(e.to_string().contains("decision.program") && e.to_string().contains("unset unless"), "{e}");
    let e = parse(&scenario_text(&walk_c(), "defines = { \"2BAD\" = 1 }")).unwrap_err();
    assert!(e.to_string().contains("decision.defines = 2BAD"), "{e}");
    let e = load(&scenario_text(&dir.join("missing.c"), "")).unwrap_err();
    assert!(e.to_string().contains("missing.c"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn bee(controller: &str, lambda: f64) -> kilobee_run::Run {
    let bee_c = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/bee.c").canonicalize().unwrap();
    let program = if controller == "c" {
        format!("program = \"{}\"\ndefines = {{ LAMBDA = {} }}", bee_c.display(), (lambda * 100.0).round())
    } else {
        String::new()
    };
    let text = format!(
        r#"
level = "kilobots"
seed = 21
replicates = 12
[model]
lambda = {lambda}
dance = "fixed"
sites = [ {{ quality = 7, discovery = 0.3 }}, {{ quality = 10, discovery = 0.3 }} ]
[swarm]
n = 35
initial = [5, 15, 15]
[time]
steps = 150
transient = 50
[decision]
controller = "{controller}"
{program}
"#
    );
    let s = load(&text).unwrap();
    kilobee_run::run::run(&s, kilobee_run::Wants::default(), &|| {}).unwrap()
}

/// Mean and standard error over replicates of the distinct robots detected
/// per uncommitted robot and window.
fn detected(run: &kilobee_run::Run) -> (f64, f64) {
    let m = kilobee_model::stats::Moments::of(run.replicates.iter().map(|r| r.stats.detected.mean));
    (m.mean, m.sem().unwrap())
}

#[test]
fn the_c_bee_and_the_rust_bee_reach_the_same_stationary_state() {
    // The same rule, two programs: the C one rounds f_j down to whole percent
    // (p_j lower by at most lambda / 100 per decision) and closes windows up to
    // one tick (3 loops) early. Stationary f_1, f_2 and Q, and the distinct
    // robots detected per window, agree within 4 combined standard errors (12
    // replicates each, from the spread of the replicates' averages).
    for lambda in [0.0, 0.6, 0.9] {
        let (c_run, rust_run) = (bee("c", lambda), bee("bee", lambda));
        let ((dc, sc), (dr, sr)) = (detected(&c_run), detected(&rust_run));
        assert!((dc - dr).abs() < 4.0 * sc.hypot(sr), "lambda {lambda}: C detects {dc}, Rust {dr} (se {sc}, {sr})");
        eprintln!("lambda {lambda}: detected C {dc:.3} +- {sc:.3}, Rust {dr:.3} +- {sr:.3}");
        let (c, rust) = (c_run.summary, rust_run.summary);
        for j in 1..=2 {
            let se = c.stationary.sem.as_ref().unwrap()[j].hypot(rust.stationary.sem.as_ref().unwrap()[j]);
            let diff = c.stationary.mean[j] - rust.stationary.mean[j];
            assert!(
                diff.abs() < 4.0 * se,
                "lambda {lambda} f_{j}: C {} vs Rust {} (se {se})",
                c.stationary.mean[j],
                rust.stationary.mean[j]
            );
        }
        let se = c.consensus.sem.unwrap().hypot(rust.consensus.sem.unwrap());
        assert!((c.consensus.mean - rust.consensus.mean).abs() < 4.0 * se, "lambda {lambda} Q");
        eprintln!(
            "lambda {lambda}: C f {:.4?} sem {:.4?}, Rust f {:.4?} sem {:.4?}",
            c.stationary.mean, c.stationary.sem, rust.stationary.mean, rust.stationary.sem
        );
    }
}

#[test]
fn a_sweep_builds_and_loads_its_program_once() {
    // 50 points over the IR and the seed, one program: one build.
    let text = scenario_text(&walk_c(), "defines = { STRAIGHT_MEAN_TICKS = 60 }")
        + "[sweep]\n\"ir.range\" = { from = 5, to = 54, step = 1 }\n";
    let mut sweep = kilobee_run::sweep::Sweep::from_toml(&text, "c.toml", &Overrides::default()).unwrap();
    assert_eq!(sweep.points.len(), 50);
    assert!(sweep.points.iter().all(|p| p.scenario.program().is_none()));
    assert_eq!(sweep.load_programs().unwrap().0, 1);
    let first = sweep.points[0].scenario.program().unwrap();
    assert!(sweep.points.iter().all(|p| std::sync::Arc::ptr_eq(p.scenario.program().unwrap(), first)));
    // A second define value is a second program.
    let two = text.replace("[sweep]\n", "[sweep]\n\"decision.defines.STRAIGHT_MEAN_TICKS\" = [60, 90]\n");
    let mut sweep = kilobee_run::sweep::Sweep::from_toml(&two, "c.toml", &Overrides::default()).unwrap();
    assert_eq!((sweep.points.len(), sweep.load_programs().unwrap().0), (100, 2));
}
