//! Profiling driver for `robots/bee.c` hosted in C, the counterpart of
//! kilobee-kilobots' `profile` example:
//! `cargo run --release -p kilobee-kilolib --example profile_c -- N LOOPS [WARMUP]`.
//!
//! With `compare` after the numbers, it also runs the Rust bee on the same
//! swarm and alternates decision windows of the two, reporting the fastest
//! window of each and their ratio (alternating makes the ratio robust to a
//! machine shared with other work). With `rust` instead, it runs only the
//! Rust bee (the baseline of an instruction count under callgrind).
use std::time::Instant;

use kilobee_kilobots::controller::Controller;
use kilobee_kilobots::emulator::Emulator;
use kilobee_kilobots::{params::Params, swarm};
use kilobee_kilolib::compile::{Source, build};
use kilobee_kilolib::program::{CRobot, Program};
use kilobee_model::{Dance, Model, Site, Swarm};
use kilobee_space::Arena;

/// Seconds for `loops` loops of `e`.
fn time<C: Controller>(e: &mut Emulator<C>, loops: u64) -> f64 {
    let t = Instant::now();
    for _ in 0..loops {
        e.step();
    }
    t.elapsed().as_secs_f64()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let compare = args.iter().any(|a| a == "compare");
    let rust_only = args.iter().any(|a| a == "rust");
    let numbers: Vec<u64> = args.iter().filter_map(|a| a.parse().ok()).collect();
    let (n, loops) = (numbers.first().copied().unwrap_or(35), numbers.get(1).copied().unwrap_or(200_000));
    let warmup = numbers.get(2).copied().unwrap_or(1600);
    let bee_c = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/bee.c");
    let program = Program::load(&build(&Source { files: vec![bee_c], defines: vec![] }).unwrap().library).unwrap();
    eprintln!("bee.c: {} B per robot image, {} B swapped", program.footprint(), 8 * program.swapped());
    let d = n * 3 / 7;
    let swarm = Swarm::new(n, vec![n - 2 * d, d, d], 2).unwrap();
    let arena = Arena::with_density(n, 0.028, 3.3).unwrap();
    let params = Params::default();
    let initial = swarm::initial_states(&swarm, false, 1, 0);
    let mut c = swarm::programs(n, &arena, None, &params, 1, 0, |i| {
        CRobot::new(program.clone(), params.robot.loop_s, [0, 0, 1, 2, 0, 0, 0, 0])
            .with_initial_state(initial[i as usize])
    })
    .unwrap();
    let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Fixed).unwrap();
    let mut rust = swarm::bees(&model, &swarm, &arena, None, &params, 1, 0).unwrap();
    if rust_only {
        time(&mut rust, warmup);
        println!("Rust bee: {:.2e} robot-loops/s", (n * loops) as f64 / time(&mut rust, loops));
        return;
    }
    time(&mut c, warmup);
    if !compare {
        println!("{:.2e} robot-loops/s", (n * loops) as f64 / time(&mut c, loops));
        return;
    }
    time(&mut rust, warmup);
    let (mut best_c, mut best_rust) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..loops.div_ceil(800) {
        best_rust = best_rust.min(time(&mut rust, 800));
        best_c = best_c.min(time(&mut c, 800));
    }
    let per = |s: f64| s / (800 * n) as f64 * 1e9;
    println!(
        "N = {n}: Rust bee {:.1} ns, C bee {:.1} ns per robot-loop (fastest window): {:.2}x",
        per(best_rust),
        per(best_c),
        best_c / best_rust
    );
}
