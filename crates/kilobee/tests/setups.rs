//! The shipped set-ups of the real experiments run from the repository as a
//! user runs them: the study's beacon, relays and bees, and the calibration
//! experiment's counting robot among still ones.

#[allow(dead_code)]
mod common;

use std::path::{Path, PathBuf};

use common::{kilobee, s, scratch, stderr};

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(name)
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn the_study_setup_counts_the_bees_and_never_the_beacon_or_relays() {
    let out = scratch("setup").join("run");
    let args = ["--replicates", "2", "--set", "time.steps=8", "--set", "time.transient=2", "-q"];
    let o = kilobee(&[&["run", s(&scenario("study-setup.toml")), "--out", s(&out)][..], &args[..]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = json(&out.join("summary.json"));
    assert_eq!((summary["n"].as_u64(), summary["robots"].as_u64()), (Some(35), Some(38)));
    // Every window's fractions are of the 35 bees: whole multiples of 1/35.
    let ts = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    for row in ts.lines().skip(1) {
        let f: Vec<f64> = row.split(',').skip(2).map(|x| x.parse().unwrap()).collect();
        let counts: Vec<f64> = f.iter().map(|x| x * 35.0).collect();
        assert!(counts.iter().all(|c| (c - c.round()).abs() < 1e-9), "{row}");
        assert_eq!(counts.iter().sum::<f64>().round(), 35.0, "{row}");
    }
    // The beacon is robot 0, the relays 1 and 2: never among the detections.
    let det = std::fs::read_to_string(out.join("detections.csv")).unwrap();
    assert!(det.lines().skip(1).all(|l| l.split(',').nth(2).unwrap().parse::<u32>().unwrap() >= 3), "{det}");
}

#[test]
fn the_calibration_counter_hears_all_29_still_robots_every_window() {
    let out = scratch("calibration").join("run");
    let args = ["--replicates", "1", "--set", "time.steps=4", "--set", "time.transient=1", "-q"];
    let o = kilobee(&[&["run", s(&scenario("calibration.toml")), "--out", s(&out)][..], &args[..]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8(o.stdout).unwrap();
    assert!(stdout.contains("camera counts (no model)") && stdout.contains("30 of 31 robots counted"), "{stdout}");
    // The counter (robot 0) prints one line per window; with 17 broadcasts
    // of every still robot per window at success 0.5, each is heard.
    let serial = std::fs::read_to_string(out.join("serial.csv")).unwrap();
    let lines: Vec<&str> = serial.lines().skip(1).collect();
    assert!(lines.len() >= 3, "{serial}");
    for l in &lines {
        let f: Vec<&str> = l.splitn(4, ',').collect();
        assert_eq!(f[2], "0", "only the counter prints: {l}");
        assert!(f[3].contains(" heard 29 robots "), "{l}");
    }
    // The still robots show no LED; the counter shows white (12 or more heard) once it has counted.
    let ts = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let last = ts.lines().last().unwrap();
    assert_eq!(last, "0,4,29,0,0,0,1,0,0,0");
}
