//! Helpers shared by the command's end-to-end tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the kilobee binary with `args`.
pub fn kilobee(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kilobee")).args(args).output().expect("kilobee runs")
}

/// An empty scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("kilobee-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    std::fs::create_dir_all(&p).unwrap();
    p
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A shipped scenario file's text (`scenarios/NAME`).
pub fn scenario(name: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(name)).unwrap()
}

/// A two-window kilobots run recorded without a trajectory, in `dir/run`.
pub fn run_without_trajectory(dir: &Path) -> PathBuf {
    let text = scenario("kilobots.toml")
        .replace("replicates = 50", "replicates = 1")
        .replace("steps = 200", "steps = 2")
        .replace("transient = 50", "transient = 0");
    std::fs::write(dir.join("run.toml"), text).unwrap();
    let run = dir.join("run");
    let o = kilobee(&["run", s(&dir.join("run.toml")), "--out", s(&run), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    run
}
