//! Helpers shared by the command's end-to-end tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the kilobee binary with `args`.
pub fn kilobee(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kilobee")).args(args).output().expect("kilobee runs")
}

/// A path for one test's files inside a temporary directory that is
/// removed when the value drops.
pub struct Scratch {
    _root: tempfile::TempDir,
    path: PathBuf,
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.path
    }
}

/// `name`, not yet created (for commands that must make it themselves).
pub fn fresh(name: &str) -> Scratch {
    let root = tempfile::Builder::new().prefix("kilobee-test-").tempdir().unwrap();
    Scratch { path: root.path().join(name), _root: root }
}

/// `name`, created empty.
pub fn scratch(name: &str) -> Scratch {
    let s = fresh(name);
    std::fs::create_dir_all(&s.path).unwrap();
    s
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
