//! The robot model against docs/channel.md.

use kilobee_model::{Dance, Model, Site, Swarm};
use kilobee_space::Arena;

use crate::controller::{Controller, Kilo, Message, Motion, Reception};
use crate::params::{IrModel, Params};
use crate::swarm;

fn robot_params() -> Params {
    let mut p = Params::default();
    p.ir.model = IrModel::Robot;
    p
}

#[test]
fn a_robot_model_swarm_of_bees_runs_and_talks() {
    let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Fixed).unwrap();
    let s = Swarm::new(35, vec![5, 15, 15], 2).unwrap();
    let arena = Arena::new(20.0, 3.3).unwrap();
    let p = robot_params();
    let mut e = swarm::bees(&model, &s, &arena, None, &p, 3, 0).unwrap();
    let steps = 3000;
    for _ in 0..steps {
        e.step();
    }
    assert_eq!(e.ticks(), steps);
    let m = e.robot_model().unwrap();
    // Each robot's loops: the step's length on its own clock, steps * c_i, within one loop.
    let ids = e.bodies().ids().to_vec();
    for (k, loops) in m.loops().enumerate() {
        let c = m.draws()[ids[k] as usize].clock_rate;
        assert!((loops as f64 - steps as f64 * c).abs() <= 1.0, "robot {}: {loops} loops, c {c}", ids[k]);
    }
    // Dances went on: somebody is still committed.
    assert!(e.controllers().iter().any(|c| c.observed_state() != 0));
}

/// A still robot that broadcasts its id and keeps one message per loop (a
/// flag and the last sender), as real programs do; it counts loops, bytes
/// printed and the clock ticks it saw.
#[derive(Default, Clone)]
struct Listener {
    id: u32,
    flag: bool,
    last: u32,
    heard: Vec<u64>,
    received: u64,
    loops: u64,
    first_clock: Option<u32>,
    last_clock: u32,
    print: u32,
    estimates: Vec<(u32, u8)>,
}

impl Controller for Listener {
    fn setup(&mut self, kilo: &mut Kilo) {
        self.id = kilo.uid();
    }
    fn tick(&mut self, kilo: &mut Kilo) {
        kilo.set_motion(Motion::Stop);
        if self.flag {
            self.flag = false;
            let last = self.last as usize;
            if self.heard.len() <= last {
                self.heard.resize(last + 1, 0);
            }
            self.heard[last] += 1;
        }
        self.loops += 1;
        let t = kilo.clock_ticks().expect("the robot model's clock");
        self.first_clock.get_or_insert(t);
        self.last_clock = t;
        if self.print > 0 {
            kilo.printed(1, self.print);
        }
    }
    fn message_tx(&mut self, _: &mut Kilo) -> Option<Message> {
        let mut data = [0; 9];
        data[..4].copy_from_slice(&self.id.to_le_bytes());
        Some(Message::new(data))
    }
    fn message_rx(&mut self, kilo: &mut Kilo, message: &Message, reception: &Reception) {
        let from = u32::from_le_bytes([message.data[0], message.data[1], message.data[2], message.data[3]]);
        self.flag = true;
        self.last = from;
        self.received += 1;
        let raw = reception.measurement.expect("raw readings under the robot model");
        let mm = crate::channel::estimate_distance(kilo.calibration().unwrap(), &raw);
        assert_eq!(f64::from(mm) / 10.0, reception.distance);
        self.estimates.push((from, mm));
    }
    fn observed_state(&self) -> u8 {
        0
    }
}

#[test]
fn still_robots_hear_each_other_with_estimates_from_their_own_calibration() {
    let p = robot_params();
    let arena = Arena::new(20.0, 3.3).unwrap();
    let pts = [[0.0, 0.0], [5.0, 0.0], [0.0, 5.0]];
    let mut e = swarm::programs(3, &arena, Some(&pts), &p, 1, 0, |_| Listener::default()).unwrap();
    for _ in 0..5000 {
        e.step();
    }
    for c in e.controllers() {
        assert!(c.received > 50, "robot {}: {} messages", c.id, c.received);
    }
}

#[test]
#[ignore]
fn scratch_counts() {
    let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Fixed).unwrap();
    let n: u64 = std::env::var("N").unwrap().parse().unwrap();
    let d = n * 3 / 7;
    let s = Swarm::new(n, vec![n - 2 * d, d, d], 2).unwrap();
    let arena = Arena::with_density(n, 0.028, 3.3).unwrap();
    let m = if std::env::var("M").unwrap() == "robot" { IrModel::Robot } else { IrModel::Ideal };
    let mut p = Params::default();
    p.ir.model = m;
    if std::env::var("SILENT").is_ok() {
        p.ir.peak = 0.0;
        p.ir.success = 0.0;
    }
    let mut e = swarm::bees(&model, &s, &arena, None, &p, 1, 0).unwrap();
    for _ in 0..1600 {
        e.step();
    }
    let mut best = f64::INFINITY;
    let reps = 40_000_000 / (n * 800);
    for _ in 0..reps.max(3) {
        let t = std::time::Instant::now();
        for _ in 0..800 {
            e.step();
        }
        best = best.min(t.elapsed().as_secs_f64());
    }
    let unc = e.controllers().iter().filter(|c| c.observed_state() == 0).count();
    println!("{m:?} {n}: {:.1} ns per robot-loop, uncommitted {unc}", best / (800 * n) as f64 * 1e9);
}
