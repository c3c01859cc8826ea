//! Sessions against fresh runs: stepping, running to a loop and rewinding
//! give exactly the state a fresh session (and `kilobee run`) has at that
//! loop; breakpoints stop at the first loop a brute-force scan finds; a C
//! program's variables read by name.

use std::path::Path;

use kilobee_debug::{Breakpoint, Session};
use kilobee_kilobots::record::{Observer, Pose};
use kilobee_run::{Overrides, Scenario, Wants};

fn robots(name: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots").join(name);
    p.canonicalize().unwrap().display().to_string()
}

/// 24 robots of the Rust bee (or `program`, a C file in robots/), storage
/// reordered every 100 loops, poses every 50 loops.
fn scenario(program: Option<&str>) -> Scenario {
    let decision = match program {
        Some(p) => format!("controller = \"c\"\nprogram = \"{}\"\nmax_distance = 7.0", robots(p)),
        None => "controller = \"bee\"".to_string(),
    };
    let text = format!(
        r#"
level = "kilobots"
seed = 11
replicates = 2
[model]
lambda = 0.6
dance = "fixed"
sites = [ {{ quality = 3, discovery = 0.3 }}, {{ quality = 5, discovery = 0.3 }} ]
[swarm]
n = 24
initial = [8, 8, 8]
[time]
steps = 6
transient = 1
[arena]
radius = 14.0
[decision]
window = 200
{decision}
[collision]
reorder_every = 100
[record]
trajectory_every = 50
"#
    );
    let s = Scenario::from_toml(&text, "session.toml", &Overrides::default()).unwrap();
    kilobee_run::program::load(s).unwrap()
}

/// Digests of a fresh session at loops `0..=last`, one step at a time.
fn fresh_digests(s: &Scenario, replicate: u64, last: u64) -> Vec<u64> {
    let mut fresh = Session::new(s, replicate, 1_000_000).unwrap();
    let mut out = vec![fresh.digest()];
    for l in 1..=last {
        assert_eq!(fresh.step(1).unwrap().loop_index, l);
        out.push(fresh.digest());
    }
    out
}

fn rewinds_exactly(s: &Scenario) {
    let last = 1000;
    let truth = fresh_digests(s, 1, last);
    // Checkpoints every 128 loops: targets on, before and after them.
    let mut d = Session::new(s, 1, 128).unwrap();
    d.run_to(900).unwrap();
    assert_eq!(d.digest(), truth[900]);
    assert_eq!(d.info().checkpoints, 8, "loops 0, 128, .., 896");
    for target in [0, 1, 127, 128, 129, 500, 899, 256, 1000, 3, 999, 640] {
        d.goto(target).unwrap();
        assert_eq!(d.loop_index(), target);
        assert_eq!(d.digest(), truth[target as usize], "goto {target}");
    }
    // Back 100 loops, then 10 single steps forward.
    d.goto(700).unwrap();
    d.goto(600).unwrap();
    for (l, expect) in truth.iter().enumerate().skip(601).take(10) {
        d.step(1).unwrap();
        assert_eq!(d.digest(), *expect, "step to {l}");
    }
    // run_to back is exact too.
    d.run_to(42).unwrap();
    assert_eq!(d.digest(), truth[42]);
    assert!(d.checkpoint_bytes() > 0);
}

#[test]
fn the_rust_bee_rewinds_to_exactly_the_state_of_a_fresh_run() {
    rewinds_exactly(&scenario(None));
}

#[test]
fn bee_c_rewinds_to_exactly_the_state_of_a_fresh_run() {
    rewinds_exactly(&scenario(Some("bee.c")));
}

/// The poses a run records.
#[derive(Default)]
struct Poses(Vec<Pose>);

impl Observer for Poses {
    fn pose(&mut self, pose: &Pose) -> std::io::Result<()> {
        self.0.push(*pose);
        Ok(())
    }
}

fn matches_the_run(s: &Scenario, last_loop: u64) {
    let replicate = 1;
    let mut run = Poses::default();
    kilobee_run::run::replicate(s, replicate, Wants::ALL, &mut run).unwrap();
    let last = run.0.last().unwrap().loop_index;
    assert_eq!(last, last_loop);
    let mut d = Session::new(s, replicate, 300).unwrap();
    for frame in run.0.chunk_by(|a, b| a.loop_index == b.loop_index) {
        let l = frame[0].loop_index;
        d.run_to(l).unwrap();
        let f = d.frame();
        assert_eq!(f.robots.len(), frame.len());
        for (p, r) in frame.iter().zip(&f.robots) {
            assert_eq!((p.robot, p.x, p.y, p.heading, p.led.name()), (r.id, r.x, r.y, r.heading, r.led), "loop {l}");
        }
    }
    // And after a rewind.
    d.goto(150).unwrap();
    let f = d.frame();
    let at: Vec<&Pose> = run.0.iter().filter(|p| p.loop_index == 150).collect();
    for (p, r) in at.iter().zip(&f.robots) {
        assert_eq!((p.x, p.y, p.heading), (r.x, r.y, r.heading));
    }
}

#[test]
fn a_session_is_the_replicate_kilobee_run_records_at_every_recorded_loop() {
    matches_the_run(&scenario(None), 6 * 200);
    matches_the_run(&scenario(Some("bee.c")), 6 * 200);
}

#[test]
fn a_session_of_robot_groups_is_the_replicate_kilobee_run_records() {
    // The study's set-up: a beacon and two relays at fixed places, 35 bees
    // of bee.c among them; two windows, poses every 100 loops.
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/study-setup.toml");
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace("steps = 200", "steps = 2")
        .replace("transient = 50", "transient = 1")
        + "\n[record]\ntrajectory_every = 100\n";
    let s = Scenario::from_toml(&text, &file.display().to_string(), &Overrides::default()).unwrap();
    matches_the_run(&kilobee_run::program::load(s).unwrap(), 2 * 800);
}

/// The first loop after `from` at which `holds` is true of a fresh
/// session stepped one loop at a time, up to `last`.
fn brute_force(s: &Scenario, from: u64, last: u64, mut holds: impl FnMut(&mut Session) -> bool) -> Option<u64> {
    let mut fresh = Session::new(s, 0, 1_000_000).unwrap();
    fresh.goto(from).unwrap();
    while fresh.loop_index() < last {
        fresh.step(1).unwrap();
        if holds(&mut fresh) {
            return Some(fresh.loop_index());
        }
    }
    None
}

#[test]
fn breakpoints_stop_at_the_first_matching_loop() {
    let s = scenario(Some("bee.c"));
    let last = 1200;
    // Any robot's LED: the scan keeps the LEDs of the loop before.
    let leds = |f: &Session| f.frame().robots.iter().map(|r| r.led).collect::<Vec<_>>();
    let (expect_led, changed) = {
        let mut fresh = Session::new(&s, 0, 1_000_000).unwrap();
        fresh.goto(10).unwrap();
        let mut before = leds(&fresh);
        loop {
            fresh.step(1).unwrap();
            let now = leds(&fresh);
            if let Some(id) = (0..now.len()).find(|&i| now[i] != before[i]) {
                break (fresh.loop_index(), id as u32);
            }
            assert!(fresh.loop_index() < last, "an LED changes within 1200 loops");
            before = now;
        }
    };
    let received = |f: &mut Session| f.inspect(3).unwrap().received.iter().any(|r| r.from == 4);
    let expect_rx = brute_force(&s, 10, last, received).expect("robot 3 hears robot 4");
    let mut d = Session::new(&s, 0, 100).unwrap();
    d.goto(10).unwrap();
    d.add_breakpoint(Breakpoint::Led { robot: None }).unwrap();
    let stop = d.run_to(last).unwrap();
    assert_eq!(stop.loop_index, expect_led);
    assert_eq!(stop.hit.unwrap().robot, changed);
    // The same robot's own breakpoint stops there too.
    d.clear_breakpoints();
    d.goto(10).unwrap();
    d.add_breakpoint(Breakpoint::Led { robot: Some(changed) }).unwrap();
    assert_eq!(d.run_to(last).unwrap().loop_index, expect_led);
    d.clear_breakpoints();
    d.goto(10).unwrap();
    d.add_breakpoint(Breakpoint::Receives { robot: 3, from: 4 }).unwrap();
    let stop = d.run_to(last).unwrap();
    assert_eq!(stop.loop_index, expect_rx);
    // Running on stops at the next such loop, not the same one.
    let next = brute_force(&s, expect_rx, last, received);
    assert_eq!(Some(d.run_to(last).unwrap().loop_index), next.or(Some(last)));
    // mydata[0] is bee.c's site: robot 7 commits to (or leaves) site 1.
    d.clear_breakpoints();
    d.goto(0).unwrap();
    let site = |f: &mut Session| {
        let m = serde_json::to_value(f.inspect(7).unwrap().memory).unwrap();
        let g = m["globals"].as_array().unwrap().iter().find(|g| g["name"] == "mydata").unwrap().clone();
        g["hex"].as_str().unwrap()[..2].to_string()
    };
    let first = brute_force(&s, 0, last, |f| site(f) == "01");
    d.add_breakpoint(Breakpoint::Global { robot: 7, name: "mydata[0]".into(), value: 1 }).unwrap();
    let stop = d.run_to(last).unwrap();
    match first {
        Some(l) => assert_eq!(stop.loop_index, l),
        None => assert!(stop.hit.is_none() && stop.loop_index == last),
    }
}

#[test]
fn bad_values_name_the_field_and_the_range() {
    let s = scenario(None);
    let mut d = Session::new(&s, 0, 100).unwrap();
    assert_eq!(d.goto(1201).unwrap_err().to_string(), "loop = 1201: allowed 0..=1200 (the run's last loop)");
    assert!(d.inspect(24).unwrap_err().to_string().starts_with("robot = 24: allowed a robot id, 0..=23"));
    let e = d.add_breakpoint(Breakpoint::Serial { robot: None, pattern: "(".into() }).unwrap_err();
    assert!(e.to_string().starts_with("pattern = \"(\": allowed a regular expression"), "{e}");
    assert!(Session::new(&s, 2, 100).is_err());
    assert!(Session::new(&s, 0, 0).err().unwrap().to_string().starts_with("checkpoint_every = 0"));
    // Nothing moved.
    assert_eq!(d.loop_index(), 0);
}
