//! Sweeps: identical results for any thread count, resumed and uninterrupted
//! runs, and merged shards and the unsharded run.

use std::path::{Path, PathBuf};

use kilobee_run::sweep::{Shard, Sweep, merge, run};
use kilobee_run::{Overrides, Scenario};

/// The example swarm, short, over three axes.
fn scenario() -> String {
    scenario_with(&[])
}

/// [`scenario`] with `more` edits of its base.
fn scenario_with(more: &[(&str, toml::Value)]) -> String {
    let edits = [
        ("seed", 11.into()),
        ("replicates", 3.into()),
        ("model.dance", "fixed".into()),
        ("time.steps", 80.into()),
        ("time.transient", 20.into()),
        ("network.r_int", 8.0.into()),
    ];
    let base = Scenario::example().edit(edits.into_iter().chain(more.iter().cloned())).unwrap().to_toml();
    base + r#"
[sweep]
"model.lambda" = [0.0, 0.45, 0.9]
"level" = ["well-mixed", "quenched", "mean-field"]
"model.sites.0.discovery" = { from = 0.2, to = 0.3, step = 0.1 }
"#
}

/// A fresh directory path `name` inside `root` (not created: a sweep makes it).
fn scratch(root: &tempfile::TempDir, name: &str) -> PathBuf {
    root.path().join(name)
}

fn tables(dir: &Path) -> Vec<Vec<u8>> {
    ["results.csv", "points.csv", "results.parquet", "points.parquet"]
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .collect()
}

fn sweep() -> Sweep {
    Sweep::from_toml(&scenario(), "sweep.toml", &Overrides::default()).unwrap()
}

fn run_with_threads(dir: &Path, threads: usize, shard: Shard) {
    let s = sweep();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| run(&s, dir, shard, &|| {}).unwrap());
}

#[test]
fn thread_count_resume_and_shards_do_not_change_results() {
    let root = tempfile::tempdir().unwrap();
    let s = sweep();
    assert_eq!(s.points.len(), 3 * 3 * 2);
    let one = scratch(&root, "one");
    run_with_threads(&one, 1, Shard::ALL);
    let reference = tables(&one);
    let text = String::from_utf8(reference[0].clone()).unwrap();
    // Mean field runs one trajectory per point, the others three replicates.
    assert_eq!(text.lines().count(), 1 + 6 * 3 * 2 + 6);
    assert!(text.starts_with("point,replicate,model.lambda,level,model.sites.0.discovery,f_0_mean"));

    let three = scratch(&root, "three");
    run_with_threads(&three, 3, Shard::ALL);
    assert!(tables(&three) == reference, "results differ between 1 and 3 threads");

    // Kill simulated: remove some finished tasks and the tables, then resume.
    for entry in std::fs::read_dir(three.join("tasks")).unwrap().step_by(3) {
        std::fs::remove_file(entry.unwrap().path()).unwrap();
    }
    std::fs::remove_file(three.join("results.csv")).unwrap();
    let progress = {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        pool.install(|| run(&s, &three, Shard::ALL, &|| {}).unwrap())
    };
    assert!(progress.ran > 0 && progress.done_before > 0 && progress.complete);
    assert!(tables(&three) == reference, "a resumed sweep differs from the uninterrupted one");

    let shards: Vec<PathBuf> = (1..=3).map(|k| scratch(&root, &format!("shard{k}"))).collect();
    for (k, dir) in shards.iter().enumerate() {
        let p = {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
            pool.install(|| run(&s, dir, Shard { index: k + 1, count: 3 }, &|| {}).unwrap())
        };
        assert!(!p.complete);
    }
    let merged = scratch(&root, "merged");
    merge(&s, &merged, &shards, "").unwrap();
    assert!(tables(&merged) == reference, "merged shards differ from the unsharded sweep");
    // A missing shard is reported, not papered over.
    let partial = scratch(&root, "partial");
    assert!(merge(&s, &partial, &shards[..2], "").unwrap_err().to_string().contains("none of the shard directories"));
}

fn all_files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let bytes = std::fs::read(&p).unwrap();
                out.push((p, bytes));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn a_changed_scenario_never_reuses_old_results() {
    let root = tempfile::tempdir().unwrap();
    let dir = scratch(&root, "stale");
    let s = sweep();
    run(&s, &dir, Shard::ALL, &|| {}).unwrap();
    let before = all_files(&dir);
    let changed =
        Sweep::from_toml(&scenario_with(&[("model.sites.1.quality", 2.0.into())]), "sweep.toml", &Overrides::default())
            .unwrap();
    assert_ne!(changed.fingerprint(), s.fingerprint());
    let e = run(&changed, &dir, Shard::ALL, &|| {}).unwrap_err();
    let msg = e.to_string();
    assert!(e.is_input(), "{msg}");
    assert!(
        msg.contains(&dir.display().to_string()) && msg.contains("model.sites.1.quality = 10.0 there, 2.0 now"),
        "{msg}"
    );
    assert!(all_files(&dir) == before, "a refused sweep changed the directory");
    // A changed axis is named as such.
    let axis = Sweep::from_toml(
        &scenario().replace("[0.0, 0.45, 0.9]", "[0.0, 0.5, 0.9]"),
        "sweep.toml",
        &Overrides::default(),
    )
    .unwrap();
    let msg = run(&axis, &dir, Shard::ALL, &|| {}).unwrap_err().to_string();
    assert!(msg.contains("sweep axis 1: \"model.lambda\" = [0.0, 0.45, 0.9] there"), "{msg}");
    // The same scenario resumes (nothing left to run).
    let p = run(&s, &dir, Shard::ALL, &|| {}).unwrap();
    assert_eq!((p.ran, p.complete), (0, true));

    // merge refuses shards of another scenario, and writes nothing.
    let shard = scratch(&root, "stale-shard");
    run(&changed, &shard, Shard { index: 1, count: 2 }, &|| {}).unwrap();
    let merged = scratch(&root, "stale-merged");
    let msg = merge(&s, &merged, std::slice::from_ref(&shard), "").unwrap_err().to_string();
    assert!(msg.contains(&shard.display().to_string()) && msg.contains("model.sites.1.quality"), "{msg}");
    assert!(!merged.exists());
    // A task file of another sweep copied into a directory is found too.
    let t = std::fs::read_dir(shard.join("tasks")).unwrap().next().unwrap().unwrap().path();
    let target = dir.join("tasks").join(t.file_name().unwrap());
    std::fs::copy(&t, &target).unwrap();
    std::fs::remove_file(dir.join("points.csv")).unwrap();
    let msg = run(&s, &dir, Shard::ALL, &|| {}).unwrap_err().to_string();
    assert!(msg.contains("is a task of another sweep"), "{msg}");
}

#[test]
fn axes_follow_the_key_order_of_the_file_not_its_comments() {
    // A comment naming the second axis before the table once moved it first.
    let text = format!("# level is swept below, after model.lambda\n{}", scenario());
    let s = Sweep::from_toml(&text, "sweep.toml", &Overrides::default()).unwrap();
    let paths: Vec<&str> = s.axes.iter().map(|a| a.path.as_str()).collect();
    assert_eq!(paths, ["model.lambda", "level", "model.sites.0.discovery"]);
    assert_eq!(s.fingerprint(), sweep().fingerprint());
    // Written in another order, the axes (and so the points) follow it.
    let swapped = scenario().replace(
        "\"model.lambda\" = [0.0, 0.45, 0.9]\n\"level\" = [\"well-mixed\", \"quenched\", \"mean-field\"]\n",
        "\"level\" = [\"well-mixed\", \"quenched\", \"mean-field\"]\n\"model.lambda\" = [0.0, 0.45, 0.9]\n",
    );
    let s = Sweep::from_toml(&swapped, "sweep.toml", &Overrides::default()).unwrap();
    assert_eq!(s.axes[0].path, "level");
    assert_eq!(s.points[1].scenario.model().unwrap().lambda(), 0.0);
    assert_eq!(s.points[1].scenario.level().name(), "well-mixed");
}
