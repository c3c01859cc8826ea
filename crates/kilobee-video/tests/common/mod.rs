//! What the tests share: the robots of an emulated bee run, filmed.

use kilobee_kilobots::params::Params;
use kilobee_kilobots::record::{Collect, Plan, record};
use kilobee_kilobots::swarm;
use kilobee_model::{Dance, Model, Site, Swarm};
use kilobee_space::Arena;
use kilobee_video::render::Robot;

/// The robots at every window boundary of an emulated bee run, and the
/// emulator's own robots per state there.
pub fn emulate(n: u64, radius: f64, windows: u64, seed: u64) -> (Vec<Vec<Robot>>, Vec<Vec<u64>>) {
    let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Fixed).unwrap();
    let uncommitted = n / 7;
    let a = (n - uncommitted) / 2;
    let swarm = Swarm::new(n, vec![uncommitted, a, n - uncommitted - a], 2).unwrap();
    let params = Params::default();
    let mut e = swarm::bees(&model, &swarm, &Arena::new(radius, 3.3).unwrap(), None, &params, seed, 0).unwrap();
    let window = params.decision.window;
    let plan = Plan { trajectory_every: window, detections: false, ..Plan::windows(2, window, windows) };
    let mut seen = Collect::default();
    record(&mut e, &plan, &mut seen).unwrap();
    let mut frames: Vec<Vec<Robot>> = vec![Vec::new(); windows as usize + 1];
    for p in &seen.poses {
        frames[(p.loop_index / window) as usize].push(Robot {
            id: p.robot,
            x: p.x,
            y: p.y,
            heading: p.heading,
            led: p.led,
        });
    }
    (frames, seen.windows)
}
