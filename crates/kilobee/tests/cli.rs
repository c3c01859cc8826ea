//! The `kilobee` command end to end: outputs, formats, exit codes.

use std::path::{Path, PathBuf};
use std::process::Command;

// Each test binary uses a part of the shared helpers.
#[allow(dead_code)]
mod common;
use common::{fresh as scratch, kilobee, stderr};

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

#[test]
fn stationary_json_shape() {
    let o = kilobee(&[
        "mean-field",
        "stationary",
        "--quality",
        "7,10",
        "--discovery",
        "0.3,0.3",
        "--lambda",
        "0.6",
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let f: Vec<f64> = v["f"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert_eq!(f.len(), 3);
    assert!((f.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert!((v["consensus"].as_f64().unwrap() - (f[2] - 2.0 * f[1])).abs() < 1e-12);
    assert_eq!(v["stable"], serde_json::Value::Bool(true));
}

#[test]
fn crossover_json_shape() {
    let o = kilobee(&["mean-field", "crossover", "--quality", "7,10", "--discovery", "0.3,0.3", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let l = v["lambda_star"].as_f64().unwrap();
    assert!(l > 0.0 && l < 1.0);
    let o = kilobee(&["mean-field", "crossover", "--quality", "10,10", "--discovery", "0.3,0.3", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["lambda_star"].is_null());
    assert_eq!(v["regime"], "never-strong");
}

#[test]
fn run_writes_the_three_files() {
    let out = scratch("run");
    let scenario = scenarios().join("symmetric.toml");
    let o =
        kilobee(&["run", scenario.to_str().unwrap(), "--out", out.to_str().unwrap(), "--replicates", "6", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let ts = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(ts.starts_with("replicate,step,f_0,f_1,f_2\n0,0,"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in ["level", "seed", "replicates", "stationary", "consensus", "outcomes"] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(summary["replicates"], 6);
    assert_eq!(summary["stationary"]["mean"].as_array().unwrap().len(), 3);
    let resolved = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
    assert!(resolved.contains("replicates = 6") && resolved.contains("kilobee_version"));
    // The resolved scenario reproduces the run byte for byte, with other threads.
    let again = scratch("again");
    let o = kilobee(&[
        "run",
        out.join("scenario.toml").to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
        "--threads",
        "1",
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["timeseries.csv", "summary.json", "scenario.toml"] {
        assert_eq!(std::fs::read(out.join(f)).unwrap(), std::fs::read(again.join(f)).unwrap(), "{f}");
    }
    let names: Vec<String> =
        std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    assert_eq!(names.len(), 3, "{names:?}");
    std::fs::remove_dir_all(&out).unwrap();
    std::fs::remove_dir_all(&again).unwrap();
}

#[test]
fn mean_field_level_from_the_same_file() {
    let out = scratch("mf");
    let scenario = scenarios().join("asymmetric.toml");
    let o = kilobee(&["run", scenario.to_str().unwrap(), "--out", out.to_str().unwrap(), "--level", "mean-field"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["level"], "mean-field");
    assert_eq!(summary["replicates"], 1);
    std::fs::remove_dir_all(&out).unwrap();
}

fn assert_bad_input(args: &[&str], expect: &str) {
    let o = kilobee(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains(expect), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
}

#[test]
fn bad_input_exits_2_with_one_line_and_no_output() {
    let dir = scratch("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let good = std::fs::read_to_string(scenarios().join("symmetric.toml")).unwrap();
    let cases = [
        (write("lambda.toml", &good.replace("lambda = 0.6", "lambda = 1.5")), "model.lambda = 1.5: allowed [0, 1]"),
        (write("syntax.toml", &good.replace("lambda = 0.6", "lambda = 0.6 0.7")), ":"),
        (write("unknown.toml", &good.replace("[swarm]", "[swarm]\nspeed = 3")), "unknown field `speed`"),
        (write("initial.toml", &good.replace("[5, 15, 15]", "[5, 15]")), "swarm.initial"),
        // Tables given as arrays were once read by position.
        (write("robot.toml", &format!("robot = [1, 2]\n{good}")), "robot = [1, 2]: must be a table"),
        (write("date.toml", &good.replace("seed = ", "seed = 1979-05-27\n# ")), "seed = 1979-05-27: a date-time"),
        (
            write("huge.toml", &good.replace("[5, 15, 15]", &format!("[{}]", vec!["1"; 100_000].join(", ")))),
            "(300000 characters)",
        ),
    ];
    for (i, (file, expect)) in cases.iter().enumerate() {
        let out = dir.join(format!("out{i}"));
        assert_bad_input(&["run", file, "--out", out.to_str().unwrap()], expect);
        assert!(!out.exists(), "{file}: output left behind");
    }
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    assert_bad_input(&["run", &cases[0].0.replace("lambda", "missing"), "--out", out], "cannot read scenario");
    // Devices are refused, not read until memory runs out.
    assert_bad_input(&["run", "/dev/zero", "--out", out], "/dev/zero: a device, pipe or socket, not a regular file");
    assert_bad_input(&["analyse", "/dev/zero", "--n", "35"], "not a regular file");
    let quenched = std::fs::read_to_string(scenarios().join("quenched.toml")).unwrap();
    assert!(quenched.contains("[arena]\n"));
    let zero = write("zero.toml", &quenched.replace("[arena]\n", "[arena]\npositions = \"/dev/zero\"\n"));
    assert_bad_input(&["run", &zero, "--out", out], "arena.positions = /dev/zero: allowed a regular file");
    assert_bad_input(
        &["run", &scenarios().join("symmetric.toml").to_string_lossy(), "--out", out, "--threads", "100000"],
        "--threads = 100000: allowed 1 to",
    );
    assert_bad_input(
        &["run", &scenarios().join("symmetric.toml").to_string_lossy(), "--out", out, "--replicates", "0"],
        "replicates = 0",
    );
    assert_bad_input(
        &["mean-field", "stationary", "--quality", "7,10", "--discovery", "0.6,0.6", "--lambda", "0.5"],
        "--discovery",
    );
    assert_bad_input(
        &["mean-field", "stationary", "--quality", "7,0.5", "--discovery", "0.3,0.3", "--lambda", "0.5"],
        "--quality (site 2) = 0.5",
    );
    assert_bad_input(
        &["mean-field", "stationary", "--quality", "7,10", "--discovery", "0.3", "--lambda", "0.5"],
        "--discovery has 1 values",
    );
    assert_bad_input(
        &["mean-field", "stationary", "--quality", "7,10", "--discovery", "0.3,0.3", "--lambda", "2"],
        "--lambda = 2",
    );
    assert_bad_input(&["mean-field", "phase", "--quality", "7,10", "--s-max", "0.7"], "s = 0.7");
    assert_bad_input(
        &[
            "mean-field",
            "integrate",
            "--quality",
            "7,10",
            "--discovery",
            "0.3,0.3",
            "--lambda",
            "0.5",
            "--initial",
            "0.5,0.5,0.5",
        ],
        "--initial",
    );
    // Limits derived from two flags name the one that set them.
    let p = dir.join("p");
    let p = p.to_str().unwrap();
    assert_bad_input(&["percolation", "--r-max", "1e9", "--out", p], "--r-max = 1000000000: allowed at most 50002");
    assert_bad_input(&["percolation", "--bootstrap", "1000000000", "--out", p], "--bootstrap = 1000000000: allowed");
    let model = ["--quality", "7,10", "--discovery", "0.3,0.3", "--lambda", "0.5"];
    let integrate = [&["mean-field", "integrate"][..], &model[..], &["--t-end", "1e300"]].concat();
    assert_bad_input(&integrate, "--t-end = 1e300: allowed at most 100000000");
    assert_bad_input(&["mean-field", "phase", "--quality", "7,10", "--lambda-steps", "1000000000"], "--lambda-steps");
    assert!(!Path::new(p).exists());
    // clap's own usage errors also exit 2
    let o = kilobee(&["mean-field", "stationary", "--quality", "x"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!Path::new(out).exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn integrate_and_phase_write_csv_files() {
    let dir = scratch("csv");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("traj.csv");
    let o = kilobee(&[
        "mean-field",
        "integrate",
        "--quality",
        "7,10",
        "--discovery",
        "0.3,0.3",
        "--lambda",
        "0.6",
        "--t-end",
        "10",
        "--out",
        path.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.lines().next(), Some("t,f_0,f_1,f_2"));
    assert_eq!(text.lines().count(), 12);
    let path = dir.join("phase.csv");
    let o = kilobee(&[
        "mean-field",
        "phase",
        "--quality",
        "7,10",
        "--weights",
        "2,1",
        "--s-steps",
        "3",
        "--lambda-steps",
        "4",
        "--out",
        path.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.lines().next(), Some("s,lambda,pi_1,pi_2,f_0,f_1,f_2,consensus,stable"));
    assert_eq!(text.lines().count(), 13);
    let o = kilobee(&[
        "mean-field",
        "crossover-curve",
        "--quality",
        "7,10",
        "--qualities",
        "5,7",
        "--s-min",
        "0.1",
        "--s-max",
        "0.3",
        "--s-steps",
        "3",
    ]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert_eq!(text.lines().next(), Some("quality,s,pi_1,pi_2,lambda_star,regime"));
    assert_eq!(text.lines().count(), 7);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn quenched_level_runs_and_rejects_impossible_densities() {
    let out = scratch("quenched");
    let scenario = scenarios().join("quenched.toml");
    let o = kilobee(&["run", scenario.to_str().unwrap(), "--out", out.to_str().unwrap(), "--replicates", "4", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["level"], "quenched");
    let resolved = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
    assert!(resolved.contains("r_int = 6.5") && resolved.contains("radius = 20.0"), "{resolved}");
    std::fs::remove_dir_all(&out).unwrap();

    let dir = scratch("dense");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(&scenario)
        .unwrap()
        .replace("n = 35", "n = 500")
        .replace("initial = [5, 15, 15]", "initial = [500, 0, 0]");
    let file = dir.join("dense.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    assert_bad_input(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()], "swarm.n = 500");
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn percolation_outputs_and_thread_independence() {
    let one = scratch("perc1");
    let two = scratch("perc2");
    let args = |out: &Path, threads: &str| -> Vec<String> {
        [
            "percolation",
            "--n",
            "35",
            "--density",
            "0.028",
            "--configs",
            "300",
            "--r-step",
            "0.1",
            "--format",
            "json",
            "--threads",
            threads,
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([out.to_str().unwrap().to_string()])
        .collect()
    };
    let a: Vec<String> = args(&one, "1");
    let o = kilobee(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in ["r_star", "r_star_err", "eta_star"] {
        assert!(v[key].as_f64().is_some(), "{key}");
    }
    let b: Vec<String> = args(&two, "2");
    let o2 = kilobee(&b.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(o.stdout, o2.stdout);
    for f in ["percolation.csv", "cluster_sizes.csv", "degrees.csv", "threshold.json"] {
        assert_eq!(std::fs::read(one.join(f)).unwrap(), std::fs::read(two.join(f)).unwrap(), "{f}");
    }
    let table = std::fs::read_to_string(one.join("percolation.csv")).unwrap();
    assert!(table.starts_with(
        "r_int,eta,mean_size,mean_size_se,largest_fraction,largest_fraction_se,mean_degree,mean_degree_se\n"
    ));
    assert_eq!(table.lines().count(), 1 + 101);
    std::fs::remove_dir_all(&one).unwrap();
    std::fs::remove_dir_all(&two).unwrap();

    let scal = scratch("scaling");
    let o = kilobee(&[
        "percolation",
        "--scaling",
        "35,70,140",
        "--configs",
        "100",
        "--r-step",
        "0.1",
        "--format",
        "json",
        "--out",
        scal.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["exponent"].as_f64().is_some() && v["exponent_err"].as_f64().is_some());
    assert_eq!(v["points"].as_array().unwrap().len(), 3);
    assert!(scal.join("scaling.csv").exists() && scal.join("percolation_n140.csv").exists());
    std::fs::remove_dir_all(&scal).unwrap();

    let bad = scratch("perc-bad");
    let b = bad.to_str().unwrap();
    assert_bad_input(&["percolation", "--n", "5000", "--radius", "20", "--out", b], "cannot place 5000 discs");
    assert_bad_input(&["percolation", "--density=-1", "--out", b], "--density = -1");
    assert_bad_input(&["percolation", "--scaling", "35", "--out", b], "--scaling");
    assert_bad_input(&["percolation", "--r-min", "5", "--r-max", "4", "--out", b], "--r-min");
    assert!(!bad.exists());
}

#[test]
fn kilobots_level_writes_its_files() {
    let dir = scratch("kilobots");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(scenarios().join("kilobots.toml"))
        .unwrap()
        .replace("steps = 200", "steps = 4")
        .replace("transient = 50", "transient = 1")
        .replace("replicates = 50", "replicates = 2")
        .replace("trajectory_every = 0", "trajectory_every = 400")
        .replace("contacts_delta_t = []", "contacts_delta_t = [0, 400, 800]");
    let file = dir.join("kb.toml");
    std::fs::write(&file, &text).unwrap();
    let out = dir.join("out");
    let o = kilobee(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let read = |f: &str| std::fs::read_to_string(out.join(f)).unwrap();
    assert_eq!(read("timeseries.csv").lines().count(), 1 + 2 * 5);
    assert!(read("detections.csv").starts_with("replicate,window,robot,detected,site_1,site_2\n"));
    assert!(read("trajectory.csv").starts_with("replicate,loop,robot,x,y,heading,led\n0,0,0,"));
    assert!(read("contacts.csv").starts_with("replicate,window,delta_t,i,j,distance\n"));
    let summary: serde_json::Value = serde_json::from_str(&read("summary.json")).unwrap();
    assert_eq!(summary["level"], "kilobots");
    assert!(summary["detected"]["mean"].as_f64().unwrap() > 0.0);
    assert!(summary["detected"]["std"].as_f64().is_some());
    let names: Vec<String> =
        std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    assert_eq!(names.len(), 6, "{names:?}");

    // Percolation of the emulated robots' contact networks.
    let perc = dir.join("perc");
    let o = kilobee(&[
        "percolation",
        "--source",
        "kilobots",
        file.to_str().unwrap(),
        "--delta-t",
        "0,800",
        "--r-step",
        "0.1",
        "--bootstrap",
        "20",
        "--format",
        "json",
        "--out",
        perc.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let list = v.as_array().unwrap();
    assert_eq!(list.len(), 2);
    assert_eq!(list[1]["delta_t"], 800);
    assert!(list[0]["r_star"].as_f64().is_some() && list[0]["r_star_err"].as_f64().is_some());
    assert!(perc.join("percolation_dt800.csv").exists());

    let bad = text.replace("contacts_delta_t = [0, 400, 800]", "contacts_delta_t = [0, 900]");
    std::fs::write(&file, bad).unwrap();
    let out2 = dir.join("out2");
    assert_bad_input(
        &["run", file.to_str().unwrap(), "--out", out2.to_str().unwrap()],
        "record.contacts_delta_t = 900",
    );
    assert!(!out2.exists());
    let bad = text.replace("success = 0.5", "success = 2");
    std::fs::write(&file, bad).unwrap();
    assert_bad_input(&["run", file.to_str().unwrap(), "--out", out2.to_str().unwrap()], "ir.success = 2");
    let bad = text.replace("[walk]", "[walk]\nsped = 3");
    std::fs::write(&file, bad).unwrap();
    assert_bad_input(&["run", file.to_str().unwrap(), "--out", out2.to_str().unwrap()], "unknown field `sped`");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sweep_and_merge_from_the_command_line() {
    let dir = scratch("sweep");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(scenarios().join("symmetric.toml"))
        .unwrap()
        .replace("replicates = 100", "replicates = 2")
        .replace("steps = 300", "steps = 60")
        + "\n[sweep]\n\"model.lambda\" = [0.0, 0.6]\n\"swarm.n\" = [20, 35]\n";
    let text = text.replace("initial = [5, 15, 15]\n", "");
    let file = dir.join("sweep.toml");
    std::fs::write(&file, &text).unwrap();
    let (f, whole, s1, s2, merged) =
        (file.to_str().unwrap(), dir.join("whole"), dir.join("s1"), dir.join("s2"), dir.join("merged"));
    for (out, shard) in [(&whole, None), (&s1, Some("1/2")), (&s2, Some("2/2"))] {
        let mut args = vec!["sweep", f, "--out", out.to_str().unwrap(), "-q"];
        if let Some(s) = shard {
            args.extend(["--shard", s]);
        }
        let o = kilobee(&args);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let o = kilobee(&["merge", f, "--out", merged.to_str().unwrap(), s1.to_str().unwrap(), s2.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for t in ["results.csv", "points.csv"] {
        assert_eq!(std::fs::read(whole.join(t)).unwrap(), std::fs::read(merged.join(t)).unwrap(), "{t}");
    }
    let points = std::fs::read_to_string(whole.join("points.csv")).unwrap();
    assert_eq!(points.lines().count(), 1 + 4);
    assert!(points.starts_with("point,model.lambda,swarm.n,replicates,f_0_mean,f_0_std,f_0_sem"));
    assert_bad_input(&["sweep", f, "--out", whole.to_str().unwrap(), "--shard", "3/2"], "--shard = 3/2");
    std::fs::write(&file, text.replace("[0.0, 0.6]", "[0.0, 1.6]")).unwrap();
    assert_bad_input(&["sweep", f, "--out", dir.join("bad").to_str().unwrap()], "model.lambda = 1.6");

    // Rerun into the same directory after a site's quality changed: refused,
    // naming the field, and the old tables stay as they were.
    let files = |d: &Path| -> Vec<(String, Vec<u8>)> {
        let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.is_file())
            .map(|p| (p.display().to_string(), std::fs::read(&p).unwrap()))
            .collect();
        v.sort();
        v
    };
    let before = files(&whole);
    assert!(text.contains("quality = 10"));
    std::fs::write(&file, text.replace("quality = 10", "quality = 2")).unwrap();
    let o = kilobee(&["sweep", f, "--out", whole.to_str().unwrap(), "-q"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains(whole.to_str().unwrap()) && e.contains("model.sites.1.quality = 10.0 there, 2.0 now"), "{e}");
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    assert!(files(&whole) == before, "the refused sweep changed {}", whole.display());
    let o =
        kilobee(&["merge", f, "--out", dir.join("m2").to_str().unwrap(), s1.to_str().unwrap(), s2.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("model.sites.1.quality"), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_killed_sweep_resumes_byte_identically() {
    let dir = scratch("kill");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(scenarios().join("quenched.toml")).unwrap();
    let text = format!(
        "{text}\n[sweep]\n\"model.lambda\" = {{ from = 0.0, to = 0.9, step = 0.1 }}\n\"seed\" = [1, 2, 3, 4]\n"
    );
    let file = dir.join("sweep.toml");
    std::fs::write(&file, &text).unwrap();
    let f = file.to_str().unwrap();
    let (whole, killed) = (dir.join("whole"), dir.join("killed"));
    let o = kilobee(&["sweep", f, "--out", whole.to_str().unwrap(), "-q", "--threads", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let tasks = std::fs::read_dir(whole.join("tasks")).unwrap().count();
    // SIGKILL once a few tasks are on disk, well before the end.
    let mut child = Command::new(env!("CARGO_BIN_EXE_kilobee"))
        .args(["sweep", f, "--out", killed.to_str().unwrap(), "-q", "--threads", "1"])
        .spawn()
        .unwrap();
    let done = |d: &Path| {
        std::fs::read_dir(d.join("tasks")).map_or(0, |r| {
            r.filter(|e| e.as_ref().is_ok_and(|e| !e.file_name().to_string_lossy().starts_with('.'))).count()
        })
    };
    let start = std::time::Instant::now();
    while done(&killed) < 3 && start.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let after_kill = done(&killed);
    assert!(after_kill >= 3 && after_kill < tasks, "{after_kill} of {tasks} tasks at the kill");
    assert!(!killed.join("points.csv").exists());
    let o = kilobee(&["sweep", f, "--out", killed.to_str().unwrap(), "-q", "--threads", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("already done"));
    for t in ["results.csv", "points.csv", "results.parquet", "points.parquet", "sweep.json"] {
        assert!(std::fs::read(whole.join(t)).unwrap() == std::fs::read(killed.join(t)).unwrap(), "{t}");
    }
    // No temporary task file survives the resume.
    assert!(
        std::fs::read_dir(killed.join("tasks")).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .ends_with(".tmp"))
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn analyse_reads_real_robot_led_counts() {
    let dir = scratch("analyse");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("robots.csv");
    std::fs::write(&file, "window,red,green,blue\n0,5,15,15\n1,3,14,18\n2,6,9,20\n3,7,7,21\n").unwrap();
    let out = dir.join("out");
    let o =
        kilobee(&["analyse", file.to_str().unwrap(), "--n", "35", "--transient", "1", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["samples"], 3);
    let f2 = v["stationary"]["mean"][2].as_f64().unwrap();
    assert!((f2 - (18.0 + 20.0 + 21.0) / 105.0).abs() < 1e-12);
    assert!(v["jsd_f1_f2"].as_f64().unwrap() > 0.0);
    let hist = std::fs::read_to_string(out.join("histograms.csv")).unwrap();
    assert_eq!(hist.lines().count(), 1 + 36);
    std::fs::write(&file, "time,red\n0,1\n").unwrap();
    assert_bad_input(&["analyse", file.to_str().unwrap()], "allowed replicate,step");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn plot_makes_svg_and_png_from_a_sweep_table() {
    let dir = scratch("plot");
    std::fs::create_dir_all(&dir).unwrap();
    let table = dir.join("points.csv");
    std::fs::write(
        &table,
        "point,model.lambda,level,replicates,f_0_mean,f_0_std,f_0_sem,f_1_mean,f_1_std,f_1_sem,f_2_mean,f_2_std,f_2_sem\n\
         0,0.0,quenched,2,0.2,0.01,0.007,0.3,0.02,0.014,0.5,0.02,0.014\n\
         1,0.5,quenched,2,0.1,0.01,0.007,0.2,0.02,0.014,0.7,0.02,0.014\n",
    )
    .unwrap();
    let stem = dir.join("fig");
    let o = kilobee(&[
        "plot",
        table.to_str().unwrap(),
        "--x",
        "model.lambda",
        "--where",
        "level=quenched",
        "--out",
        stem.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(dir.join("fig.svg")).unwrap();
    assert!(svg.contains("model.lambda") && svg.contains("site 2"));
    assert!(std::fs::metadata(dir.join("fig.png")).unwrap().len() > 1000);
    assert_bad_input(
        &["plot", table.to_str().unwrap(), "--x", "swarm.n", "--out", stem.to_str().unwrap()],
        "no column `swarm.n`",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_c_program_that_does_not_compile_is_bad_input_and_writes_nothing() {
    let dir = scratch("c-program");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("bad.c"), "#include <kilolib.h>\nint main(void) { return not_declared; }\n").unwrap();
    let text = std::fs::read_to_string(scenarios().join("kilobots.toml"))
        .unwrap()
        .replace("controller = \"bee\"", "controller = \"c\"\nprogram = \"bad.c\"");
    assert!(text.contains("program = \"bad.c\""), "the shipped scenario names its controller");
    let file = dir.join("s.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let o = kilobee(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("not_declared") && stderr(&o).contains("decision.program"), "{}", stderr(&o));
    assert!(!out.exists());
    // The shipped walk runs from the command line.
    let walk = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/walk.c").canonicalize().unwrap();
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace("\"bad.c\"", &format!("\"{}\"", walk.display()))
        .replace("replicates = 50", "replicates = 2")
        .replace("steps = 200", "steps = 60");
    std::fs::write(&file, text).unwrap();
    let o = kilobee(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(out.join("scenario.toml")).unwrap().contains("walk.c"));
    // The shipped scenario running the shipped bee.c.
    let c = dir.join("c");
    let o = kilobee(&[
        "run",
        scenarios().join("kilobots-c.toml").to_str().unwrap(),
        "--replicates",
        "1",
        "--out",
        c.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(c.join("summary.json")).unwrap()).unwrap();
    assert!(summary["detected"]["count"].as_u64().unwrap() > 100, "{summary}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_closed_pipe_ends_the_output_quietly() {
    // `kilobee ... | head -1`: the reader goes away; no panic message.
    let out = scratch("pipe");
    let mut child = Command::new(env!("CARGO_BIN_EXE_kilobee"))
        .args(["run", scenarios().join("symmetric.toml").to_str().unwrap(), "-q", "--out", out.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    // The files were complete before the summary line.
    assert!(out.join("summary.json").exists());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn an_interrupted_run_removes_its_spools_and_a_later_run_what_a_killed_one_left() {
    let dir = scratch("interrupt");
    std::fs::create_dir_all(&dir).unwrap();
    // A long trajectory spills to `.trajectory.R.tmp` spools in --out.
    let text = std::fs::read_to_string(scenarios().join("kilobots.toml"))
        .unwrap()
        .replace("trajectory_every = 0", "trajectory_every = 1")
        .replace("replicates = 50", "replicates = 2");
    let file = dir.join("long.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let child = Command::new(env!("CARGO_BIN_EXE_kilobee"))
        .args(["run", file.to_str().unwrap(), "-q", "--out", out.to_str().unwrap()])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let spooling = || {
        std::fs::read_dir(&out).is_ok_and(|d| {
            d.flatten()
                .any(|e| e.file_name().to_string_lossy().starts_with(".trajectory.") && e.metadata().unwrap().len() > 0)
        })
    };
    let start = std::time::Instant::now();
    while !spooling() {
        assert!(start.elapsed().as_secs() < 120, "no spool appeared");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let kill = Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143), "{}", stderr(&o));
    assert!(stderr(&o).contains("interrupted (SIGTERM): removed"), "{}", stderr(&o));
    assert!(!out.exists(), "left behind: {:?}", std::fs::read_dir(&out).map(|d| d.count()));

    // What a SIGKILLed run leaves (it cannot clean up) goes with the next run.
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join(".trajectory.0.tmp"), "x,y\n").unwrap();
    std::fs::write(out.join(".timeseries.csv.tmp"), "").unwrap();
    let o =
        kilobee(&["run", scenarios().join("symmetric.toml").to_str().unwrap(), "-q", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let hidden: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(hidden.is_empty(), "{hidden:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_directory_holds_one_run_or_one_sweep() {
    let dir = scratch("one-run");
    let run_dir = dir.join("run");
    std::fs::create_dir_all(&run_dir).unwrap();
    // An earlier run's recordings, and a file of the user's.
    for name in ["contacts.csv", "trajectory.csv", "notes.txt"] {
        std::fs::write(run_dir.join(name), "old\n").unwrap();
    }
    let symmetric = scenarios().join("symmetric.toml");
    let o = kilobee(&["run", symmetric.to_str().unwrap(), "-q", "--out", run_dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut names: Vec<String> =
        std::fs::read_dir(&run_dir).unwrap().flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert_eq!(names, ["notes.txt", "scenario.toml", "summary.json", "timeseries.csv"]);

    let text = std::fs::read_to_string(&symmetric).unwrap().replace("replicates = 100", "replicates = 2")
        + "\n[sweep]\n\"model.lambda\" = [0.0, 0.6]\n";
    let file = dir.join("sweep.toml");
    std::fs::write(&file, text).unwrap();
    let f = file.to_str().unwrap();
    let o = kilobee(&["sweep", f, "-q", "--out", run_dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("it holds a run"), "{}", stderr(&o));
    let sweep_dir = dir.join("sweep");
    let o = kilobee(&["sweep", f, "-q", "--out", sweep_dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = kilobee(&["run", symmetric.to_str().unwrap(), "-q", "--out", sweep_dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("holds a sweep (sweep.json)"), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}
