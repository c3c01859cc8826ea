//! Checkpoints of swarms of C robots: a restored swarm runs on exactly as it
//! did, each robot's memory block (image, host state, user data) put back
//! in place.

use std::path::Path;

use kilobee_kilobots::checkpoint::Checkpoint;
use kilobee_kilobots::emulator::Emulator;
use kilobee_kilobots::params::{IrModel, Params};
use kilobee_kilobots::swarm;
use kilobee_kilolib::compile::{Source, build};
use kilobee_kilolib::program::{CRobot, Program};
use kilobee_space::Arena;

fn bee_swarm(params: &Params) -> Emulator<CRobot> {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/bee.c");
    let program = Program::load(&build(&Source { files: vec![file], defines: vec![] }).unwrap().library).unwrap();
    let arena = Arena::new(15.0, 3.3).unwrap();
    let loop_s = params.robot.loop_s;
    // Robots start uncommitted or dancing for either site.
    swarm::programs(24, &arena, None, params, 9, 2, |i| {
        CRobot::new(program.clone(), loop_s, [0, 0, 1, 2, 0, 0, 0, 0]).with_initial_state((i % 3) as u8)
    })
    .unwrap()
}

/// The swarm's state by robot id, as text (equal text is equal bits): pose,
/// LED and every robot's saved state (its whole memory block, serial port
/// and host-side fields).
fn digest(e: &mut Emulator<CRobot>) -> String {
    let n = e.bodies().len() as u32;
    let mut out = format!("{}\n", e.ticks());
    for id in 0..n {
        let k = e.bodies().slot(id);
        let (p, h, led) = (e.bodies().position(k), e.bodies().heading(k), e.leds()[k]);
        let saved = e.controllers_mut()[k].save();
        out += &format!("{id} {p:?} {h:?} {led:?} {saved:?}\n");
    }
    out
}

fn rewinds_exactly(params: &Params) {
    let mut e = bee_swarm(params);
    for _ in 0..900 {
        e.step();
    }
    let saved = e.checkpoint();
    let mut first = Vec::new();
    for _ in 0..900 {
        e.step();
        if e.ticks().is_multiple_of(50) {
            first.push(digest(&mut e));
        }
    }
    let end = digest(&mut e);
    e.restore(&saved);
    let mut again = Vec::new();
    for _ in 0..900 {
        e.step();
        if e.ticks().is_multiple_of(50) {
            again.push(digest(&mut e));
        }
    }
    assert_eq!(again, first);
    assert_eq!(digest(&mut e), end);
    // The robots did something in between: commitments and LEDs changed.
    assert_ne!(first[0], end);
}

#[test]
fn a_restored_swarm_of_bee_c_runs_on_as_it_did() {
    let mut params = Params::default();
    // Several storage reorders between the checkpoint and the end.
    params.collision.reorder_every = 100;
    rewinds_exactly(&params);
    params.ir.model = IrModel::Robot;
    rewinds_exactly(&params);
}

#[test]
fn a_c_robot_saved_on_another_thread_reports_it() {
    let mut e = bee_swarm(&Params::default());
    e.step();
    let robot = std::thread::scope(|s| s.spawn(|| e.controllers_mut()[0].save()).join().unwrap());
    drop(robot);
    let mut fault = None;
    for c in e.controllers_mut() {
        use kilobee_kilobots::record::Recorded;
        fault = fault.or(c.fault());
    }
    let fault = fault.expect("the robot saved elsewhere reports it");
    assert!(fault.to_string().contains("thread"), "{fault}");
}
