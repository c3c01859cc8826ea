//! Profiling driver for `robots/bee.c` hosted in C, the counterpart of
//! kilobee-kilobots' `profile` example:
//! `cargo run --release -p kilobee-kilolib --example profile_c -- N LOOPS [WARMUP]`.
use kilobee_kilobots::{params::Params, swarm};
use kilobee_kilolib::compile::{Source, build};
use kilobee_kilolib::program::{CRobot, Program};
use kilobee_model::Swarm;
use kilobee_space::Arena;

fn main() {
    let args: Vec<u64> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    let (n, loops) = (args.first().copied().unwrap_or(35), args.get(1).copied().unwrap_or(200_000));
    let warmup = args.get(2).copied().unwrap_or(1600);
    let bee_c = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/bee.c");
    let program = Program::load(&build(&Source { files: vec![bee_c], defines: vec![] }).unwrap().library).unwrap();
    eprintln!("footprint {} B per robot, {} words swapped {:?}", program.footprint(), program.swapped(), program.spans);
    let d = n * 3 / 7;
    let swarm = Swarm::new(n, vec![n - 2 * d, d, d], 2).unwrap();
    let arena = Arena::with_density(n, 0.028, 3.3).unwrap();
    let params = Params::default();
    let initial = swarm::initial_states(&swarm, false, 1, 0);
    let mut e = swarm::programs(n, &arena, None, &params, 1, 0, |i| {
        CRobot::new(program.clone(), params.robot.loop_s, [0, 0, 1, 2, 0]).with_initial_state(initial[i as usize])
    })
    .unwrap();
    for _ in 0..warmup {
        e.step();
    }
    let t = std::time::Instant::now();
    for _ in 0..loops {
        e.step();
    }
    println!("{:.2e} robot-loops/s", (n * loops) as f64 / t.elapsed().as_secs_f64());
}
