//! `--set`, sweep axes no robot reads, misspelt defines and program paths
//! that do not resolve, end to end.

use std::path::{Path, PathBuf};

#[allow(dead_code)]
mod common;
use common::{kilobee, s, scenario, scratch, stderr};

fn robots() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots").canonicalize().unwrap()
}

/// kilobots-c.toml, shortened to `steps` windows and `replicates`, its
/// program named by an absolute path (so the copy runs from anywhere), with
/// bee.c's parameters as plain defines (none tied to `[model]`).
fn kilobots_c(steps: u64, replicates: u64) -> String {
    let plain = "defines = { LAMBDA = 60, PI_1 = 30, PI_2 = 30, DANCE_1 = 7, DANCE_2 = 10 }";
    let text = scenario("kilobots-c.toml");
    let defines = text.lines().find(|l| l.starts_with("defines = ")).expect("kilobots-c.toml has defines");
    text.replace(defines, plain)
        .replace("replicates = 50", &format!("replicates = {replicates}"))
        .replace("steps = 200", &format!("steps = {steps}"))
        .replace("transient = 50", "transient = 2")
        .replace("\"../robots/bee.c\"", &format!("\"{}\"", robots().join("bee.c").display()))
}

/// The one line of `error: ...` on stderr, with the exit code.
fn failure(args: &[&str]) -> (Option<i32>, String) {
    let o = kilobee(args);
    let e = stderr(&o);
    let errors: Vec<&str> = e.lines().filter(|l| l.starts_with("error: ")).collect();
    assert_eq!(errors.len(), 1, "one error line: {e}");
    (o.status.code(), errors[0].to_string())
}

#[test]
fn a_misspelt_define_exits_2_naming_it() {
    let dir = scratch("lamda");
    let file = dir.join("c.toml");
    std::fs::write(&file, kilobots_c(3, 1).replace("LAMBDA = 60", "LAMDA = 60")).unwrap();
    let (code, e) = failure(&["run", s(&file), "--out", s(&dir.join("out")), "-q"]);
    assert_eq!(code, Some(2), "{e}");
    assert!(e.contains("decision.defines.LAMDA: LAMDA appears in none of the program's files"), "{e}");
}

#[test]
fn a_sweep_axis_no_robot_reads_exits_2_naming_the_define() {
    let dir = scratch("unread");
    let file = dir.join("c.toml");
    let axis = "[sweep]\n\"model.lambda\" = [0.0, 0.9]\n";
    std::fs::write(&file, kilobots_c(40, 2) + axis).unwrap();
    let (code, e) = failure(&["sweep", s(&file), "--out", s(&dir.join("out")), "-q"]);
    assert_eq!(code, Some(2), "{e}");
    assert!(e.contains("sweep axis \"model.lambda\": no robot reads it (robots run the C program "), "{e}");
    assert!(
        e.contains("sweep decision.defines.LAMBDA, or tie the define to it: LAMBDA = \"model.lambda * 100\""),
        "{e}"
    );
    assert!(!dir.join("out").join("tasks").exists(), "refused before running");
    // A key of the walk, which a C program does not use, is refused too.
    std::fs::write(&file, kilobots_c(40, 2) + "[sweep]\n\"walk.straight_mean\" = [2.0, 4.0]\n").unwrap();
    let (code, e) = failure(&["sweep", s(&file), "--out", s(&dir.join("walk")), "-q"]);
    assert_eq!((code, e.contains("sweep axis \"walk.straight_mean\": no robot reads it")), (Some(2), true), "{e}");
    // Tied, the sweep runs and its points differ.
    let tied = kilobots_c(40, 2).replace("LAMBDA = 60", "LAMBDA = \"model.lambda * 100\"") + axis;
    std::fs::write(&file, tied).unwrap();
    let o = kilobee(&["sweep", s(&file), "--out", s(&dir.join("tied")), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let points = std::fs::read_to_string(dir.join("tied").join("points.csv")).unwrap();
    let f2: Vec<f64> = points
        .lines()
        .skip(1)
        .map(|row| {
            let header: Vec<&str> = points.lines().next().unwrap().split(',').collect();
            let col = header.iter().position(|h| *h == "f_2_mean").unwrap();
            row.split(',').nth(col).unwrap().parse().unwrap()
        })
        .collect();
    assert_eq!(f2.len(), 2);
    assert!(f2[1] > f2[0] + 0.1, "lambda 0.9 recruits to the best site: f_2 {f2:?}");
}

/// The files a run writes, by name.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .map(|e| (e.file_name().to_string_lossy().into_owned(), std::fs::read(e.path()).unwrap()))
        .collect();
    files.sort();
    files
}

#[test]
fn set_gives_the_outputs_of_the_edited_file() {
    let dir = scratch("set");
    let text = scenario("kilobots.toml").replace("replicates = 50", "replicates = 2");
    std::fs::write(dir.join("k.toml"), &text).unwrap();
    let edited = text
        .replace("steps = 200", "steps = 3")
        .replace("transient = 50", "transient = 1")
        .replace("trajectory_every = 0", "trajectory_every = 80");
    assert_ne!(edited, text);
    std::fs::write(dir.join("edited.toml"), edited).unwrap();
    let by_hand = dir.join("by-hand");
    let o = kilobee(&["run", s(&dir.join("edited.toml")), "--out", s(&by_hand), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let set = dir.join("set");
    let args = ["--set", "time.steps=3", "--set", "record.trajectory_every=80", "--set", "time.transient=1"];
    let o = kilobee(&[&["run", s(&dir.join("k.toml")), "--out", s(&set), "-q"][..], &args].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let (a, b) = (outputs(&by_hand), outputs(&set));
    assert!(a.iter().any(|f| f.0 == "trajectory.csv"), "{:?}", a.iter().map(|f| &f.0).collect::<Vec<_>>());
    for ((name, x), (other, y)) in a.iter().zip(&b) {
        assert_eq!(name, other);
        assert!(x == y, "{name} differs between --set and the edited file");
    }
    assert_eq!(a.len(), b.len());
}

#[test]
fn bad_sets_exit_2_naming_the_key() {
    let dir = scratch("bad-set");
    let file = dir.join("s.toml");
    std::fs::write(&file, scenario("symmetric.toml")).unwrap();
    let out = dir.join("out");
    let cases = [
        ("trajectory_every", "--set trajectory_every: allowed KEY=VALUE"),
        ("model.lambda=2", "model.lambda = 2: allowed [0, 1]"),
        ("time.steps=many", "time.steps = \"many\": "),
        ("model.sites.9.quality=3", "model.sites.9.quality: index 9 of a list of 2"),
        ("swarm.colour=3", "swarm.colour = 3: "),
    ];
    for (set, expect) in cases {
        let (code, e) = failure(&["run", s(&file), "--out", s(&out), "-q", "--set", set]);
        assert_eq!(code, Some(2), "{set}: {e}");
        assert!(e.contains(expect), "{set}: {e}");
    }
    // A key no robot reads runs, with a note.
    std::fs::write(&file, kilobots_c(2, 1)).unwrap();
    let o = kilobee(&["run", s(&file), "--out", s(&out), "-q", "--set", "model.lambda=0.1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("note: --set model.lambda: no robot reads it"), "{}", stderr(&o));
}

#[test]
fn a_copied_scenario_names_the_program_path_that_does_not_resolve() {
    let dir = scratch("copied");
    let file = dir.join("kilobots-c.toml");
    std::fs::write(&file, scenario("kilobots-c.toml")).unwrap();
    let (code, e) = failure(&["run", s(&file), "--out", s(&dir.join("out")), "-q"]);
    assert_eq!(code, Some(2), "{e}");
    let expect = format!(
        "decision.program: ../robots/bee.c does not resolve relative to {} (no file {})",
        file.display(),
        dir.parent().unwrap().join("robots/bee.c").display()
    );
    assert!(e.ends_with(&expect), "{e}");
}

#[test]
fn a_run_directory_notices_its_program_changed_or_gone() {
    let dir = scratch("moved");
    let program = dir.join("robots");
    std::fs::create_dir_all(&program).unwrap();
    for f in std::fs::read_dir(robots()).unwrap().map(|e| e.unwrap().path()) {
        if f.extension().is_some_and(|x| x == "c" || x == "h") {
            std::fs::copy(&f, program.join(f.file_name().unwrap())).unwrap();
        }
    }
    let text = kilobots_c(2, 1).replace(&robots().join("bee.c").display().to_string(), "robots/bee.c");
    std::fs::write(dir.join("c.toml"), text).unwrap();
    let run = dir.join("run");
    let o = kilobee(&["run", s(&dir.join("c.toml")), "--out", s(&run), "-q", "--set", "record.trajectory_every=400"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let resolved = std::fs::read_to_string(run.join("scenario.toml")).unwrap();
    let bee = program.join("bee.c").canonicalize().unwrap();
    assert!(resolved.contains(&format!("[program_sha256]\n\"{}\" = \"", bee.display())), "{resolved}");
    // Edited: the rerun goes ahead and says so.
    let again = dir.join("again");
    let mut source = std::fs::read_to_string(&bee).unwrap();
    source.push_str("/* edited */\n");
    std::fs::write(&bee, source).unwrap();
    let o = kilobee(&["run", s(&run.join("scenario.toml")), "--out", s(&again), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let note = format!("note: {}: the program file changed since this scenario was written", bee.display());
    assert!(stderr(&o).contains(&note), "{}", stderr(&o));
    // Gone: the rerun stops before the compiler, naming the file.
    std::fs::remove_file(&bee).unwrap();
    let (code, e) = failure(&["run", s(&run.join("scenario.toml")), "--out", s(&again), "-q"]);
    assert_eq!(code, Some(2), "{e}");
    assert!(e.ends_with(&format!("decision.program: no file {} (moved or removed?)", bee.display())), "{e}");
    // The viewer needs no program: it reads the directory and says the file is gone.
    let o = kilobee(&["view", s(&run), "--out", s(&dir.join("view.html"))]);
    assert!(o.status.success(), "{}", stderr(&o));
    let note = format!("note: {}: {}: the program file is gone", run.join("scenario.toml").display(), bee.display());
    assert!(stderr(&o).contains(&note), "{}", stderr(&o));
}
