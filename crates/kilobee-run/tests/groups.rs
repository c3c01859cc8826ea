//! Scenarios with robot groups (`[[group]]`): a beacon the bees follow, walkers
//! among bees, robots the camera does not count, and the one-group path
//! against the swarm without groups.

use std::io;
use std::path::{Path, PathBuf};

use kilobee_kilobots::controller::Led;
use kilobee_run::files::{Sinks, write};
use kilobee_run::record::{Detection, Pose, Recorder};
use kilobee_run::{Overrides, Scenario, Wants};

fn robot(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots").join(name).canonicalize().unwrap()
}

/// Parsed, then its programs built and loaded.
fn load(text: &str) -> Scenario {
    let s = Scenario::from_toml(text, "groups.toml", &Overrides::default()).unwrap();
    kilobee_run::program::load(s).unwrap()
}

/// What one replicate recorded, each detection with the window boundary it
/// was recorded at.
#[derive(Default)]
struct Seen {
    fractions: Vec<Vec<f64>>,
    detections: Vec<(u64, u32, Detection)>,
    poses: Vec<Pose>,
    serial: Vec<(u32, u64, String)>,
}

impl Recorder for Seen {
    fn fractions(&mut self, _t: u64, f: &[f64]) -> io::Result<()> {
        self.fractions.push(f.to_vec());
        Ok(())
    }

    fn detection(&mut self, robot: u32, d: &Detection) -> io::Result<()> {
        let w = self.fractions.len() as u64 - 1;
        self.detections.push((w, robot, d.clone()));
        Ok(())
    }

    fn pose(&mut self, pose: &Pose) -> io::Result<()> {
        self.poses.push(*pose);
        Ok(())
    }

    fn serial(&mut self, robot: u32, loop_index: u64, line: &str) -> io::Result<()> {
        self.serial.push((robot, loop_index, line.to_string()));
        Ok(())
    }
}

fn seen(s: &Scenario, replicate: u64) -> Seen {
    let mut seen = Seen::default();
    kilobee_run::run::replicate(s, replicate, Wants::ALL, &mut seen).unwrap();
    seen
}

/// Every window's fractions are whole numbers of `n` robots.
fn counts_of(fractions: &[Vec<f64>], n: u64) -> Vec<Vec<u64>> {
    fractions
        .iter()
        .map(|f| {
            let counts: Vec<u64> = f.iter().map(|x| (x * n as f64).round() as u64).collect();
            for (x, c) in f.iter().zip(&counts) {
                assert!((x * n as f64 - *c as f64).abs() < 1e-9, "{f:?} is not a count of {n} robots");
            }
            assert_eq!(counts.iter().sum::<u64>(), n, "{f:?}");
            counts
        })
        .collect()
}

const MODEL: &str = r#"
level = "kilobots"
seed = 3
replicates = 2
[model]
lambda = 0.6
dance = "fixed"
sites = [ { quality = 3, discovery = 0.3 }, { quality = 4, discovery = 0.3 } ]
[time]
steps = 15
transient = 2
[arena]
radius = 12.0
bot_diameter = 3.3
[record]
trajectory_every = 800
"#;

/// A still beacon at the centre whose windows last twice the emulator's
/// (`WINDOW_CENTITICKS` doubled), and ten bees of `bee.c` built with BEACON
/// that seldom discover a site (so that most of them listen and report).
fn beacon_and_bees() -> String {
    let model = MODEL.replace("discovery = 0.3", "discovery = 0.02");
    format!(
        r#"{model}
[[group]]
name = "beacon"
controller = "c"
program = "{beacon}"
positions = [[0.0, 0.0]]
counted = false
defines = {{ WINDOW_CENTITICKS = 51088 }}

[[group]]
name = "bees"
count = 10
controller = "c"
program = "{bee}"
initial = [10, 0, 0]
defines = {{ BEACON = 1, PI_1 = "model.sites.0.discovery * 100", PI_2 = "model.sites.1.discovery * 100" }}
"#,
        beacon = robot("beacon.c").display(),
        bee = robot("bee.c").display(),
    )
}

#[test]
fn bees_follow_the_beacon_window_by_window_and_the_beacon_is_never_counted() {
    let s = load(&beacon_and_bees());
    assert_eq!((s.robots(), s.swarm().n()), (11, 10));
    for replicate in 0..2 {
        let seen = seen(&s, replicate);
        // 16 windows of the ten bees alone.
        assert_eq!(counts_of(&seen.fractions, 10).len(), 16);
        assert!(!seen.detections.is_empty());
        let mut reported = std::collections::BTreeSet::new();
        for (w, robot, d) in &seen.detections {
            assert!((1..=10).contains(robot), "robot {robot} is no bee");
            // The beacon's window b ends at loop 1600 (b + 1), a tick early at
            // most: a bee reports it at that boundary or before the next one.
            let b = d.window;
            assert!(*w == 2 * (b + 1) || *w == 2 * (b + 1) + 1, "robot {robot}: beacon window {b} seen at {w}");
            assert!(reported.insert((*robot, b)), "robot {robot} reported window {b} twice");
        }
        // Windows of the beacon, not of the bees' own clocks (these would reach
        // 14): its window 6 ends at loop 11200, its window 7 after the run.
        let last = seen.detections.iter().map(|d| d.2.window).max().unwrap();
        assert_eq!(last, 6);
        // Every bee listening through a beacon window reports it: most do here.
        assert!(reported.len() >= 40, "{} reports of 70", reported.len());
        // The beacon starts at the centre (dancing bees may push it later)
        // and never lights its LED.
        let beacon: Vec<&Pose> = seen.poses.iter().filter(|p| p.robot == 0).collect();
        assert_eq!(beacon.len(), 16);
        assert_eq!((beacon[0].x, beacon[0].y), (0.0, 0.0));
        assert!(beacon.iter().all(|p| p.led == Led::Off));
    }
}

#[test]
fn bees_without_the_beacon_keep_their_own_windows() {
    // The same swarm, the bees built without BEACON: their windows are the
    // emulator's, so the beacon's slower windows above are what they followed.
    let s = load(&beacon_and_bees().replace("BEACON = 1, ", ""));
    let seen = seen(&s, 0);
    assert!(seen.detections.iter().all(|(w, robot, d)| d.window + 1 == *w && *robot != 0));
    assert_eq!(seen.detections.iter().map(|d| d.2.window).max(), Some(14));
}

fn walkers_and_bees(counted: bool) -> String {
    format!(
        r#"{MODEL}
[[group]]
name = "walkers"
count = 5
controller = "walk"
counted = {counted}

[[group]]
name = "bees"
count = 20
controller = "bee"
initial = [4, 8, 8]
"#
    )
}

#[test]
fn walkers_among_bees_walk_white_and_are_counted_only_when_asked() {
    let s = load(&walkers_and_bees(false));
    assert_eq!((s.robots(), s.swarm().n()), (25, 20));
    let seen_ = seen(&s, 1);
    let counts = counts_of(&seen_.fractions, 20);
    assert_eq!(counts[0], [4, 8, 8]);
    assert!(seen_.detections.iter().all(|d| (5..25).contains(&d.1)));
    let walkers: Vec<&Pose> = seen_.poses.iter().filter(|p| p.robot < 5).collect();
    assert!(walkers.iter().all(|p| p.led == Led::White));
    // Walkers move: every one is somewhere else at the end.
    for id in 0..5 {
        let first = walkers.iter().find(|p| p.robot == id).unwrap();
        let last = walkers.iter().rfind(|p| p.robot == id).unwrap();
        assert!((first.x - last.x).hypot(first.y - last.y) > 0.5, "walker {id} stood still");
    }
    // Counted, the walkers add five uncommitted robots to every window and
    // nothing else changes.
    let counted = seen(&load(&walkers_and_bees(true)), 1);
    let with = counts_of(&counted.fractions, 25);
    for (a, b) in with.iter().zip(&counts) {
        assert_eq!(a[0], b[0] + 5);
        assert_eq!(a[1..], b[1..]);
    }
    assert_eq!(counted.poses, seen_.poses);
}

/// The files a run writes, as bytes.
fn outputs(s: &Scenario) -> [Vec<u8>; 3] {
    let (mut ts, mut det, mut traj) = (Vec::new(), Vec::new(), Vec::new());
    let mut sinks = Sinks::timeseries(&mut ts);
    sinks.detections = Some(&mut det);
    sinks.trajectory = Some(&mut traj);
    write(s, &mut sinks, &|| {}).unwrap();
    [ts, det, traj]
}

#[test]
fn one_group_runs_as_the_swarm_without_groups() {
    let bee = robot("bee.c").display().to_string();
    for (decision, group) in [
        ("controller = \"bee\"".to_string(), "controller = \"bee\"".to_string()),
        (
            format!("controller = \"c\"\nprogram = \"{bee}\""),
            format!("controller = \"c\"\nprogram = \"{bee}\"\ndefines = {{ DANCE_1 = 3, DANCE_2 = 4 }}"),
        ),
    ] {
        let defines = if decision.contains("\"c\"") { "defines = { DANCE_1 = 3, DANCE_2 = 4 }" } else { "" };
        let plain = format!("{MODEL}\n[swarm]\nn = 20\ninitial = [4, 8, 8]\n[decision]\n{decision}\n{defines}\n");
        let grouped = format!("{MODEL}\n[[group]]\ncount = 20\ninitial = [4, 8, 8]\n{group}\n");
        let (plain, grouped) = (load(&plain), load(&grouped));
        assert!(grouped.has_groups() && !plain.has_groups());
        let out = outputs(&plain);
        assert!(out.iter().all(|o| !o.is_empty()));
        assert!(out == outputs(&grouped), "{decision}: a single group differs from the plain swarm");
    }
}

#[test]
fn a_c_program_among_rust_bees_prints_through_its_group() {
    // counter.c, not counted, at the centre of twenty Rust bees: its serial
    // line of every window reaches the run, the bees print nothing.
    let text = format!(
        r#"{MODEL}
[[group]]
name = "counter"
controller = "c"
program = "{counter}"
positions = [[0.0, 0.0]]
counted = false

[[group]]
name = "bees"
count = 20
controller = "bee"
initial = [4, 8, 8]
"#,
        counter = robot("counter.c").display(),
    );
    let s = load(&text);
    let seen = seen(&s, 0);
    counts_of(&seen.fractions, 20);
    let windows: Vec<u64> = seen
        .serial
        .iter()
        .map(|(robot, l, line)| {
            assert_eq!(*robot, 0, "{line}");
            let w: u64 = line.strip_prefix("window ").and_then(|l| l.split(' ').next()).unwrap().parse().unwrap();
            // Printed as the window closes (up to a tick, 3 loops, early).
            assert!(((w + 1) * 800).abs_diff(*l) <= 3, "{line} at loop {l}");
            w
        })
        .collect();
    // Windows 0..=14 close within the run's 15 windows.
    assert_eq!(windows, (0..15).collect::<Vec<u64>>(), "{:?}", seen.serial);
    assert!(seen.detections.iter().all(|d| d.1 != 0));
}
