//! Robot-loops per second of the bee controller, in Rust and as `robots/bee.c`
//! hosted in C, R grown to keep n = 0.028 / cm^2.

use divan::{Bencher, black_box};
use kilobee_kilobots::controller::Controller;
use kilobee_kilobots::emulator::Emulator;
use kilobee_kilobots::params::Params;
use kilobee_kilobots::swarm;
use kilobee_model::{Dance, Model, Site, Swarm};
use kilobee_space::Arena;

fn main() {
    divan::main();
}

/// The study's swarm scaled to N robots at n = 0.028 / cm^2, in the study's
/// proportions (1/7 uncommitted, 3/7 per site).
fn study_swarm(n: u64) -> (Swarm, Arena) {
    let d = n * 3 / 7;
    (Swarm::new(n, vec![n - 2 * d, d, d], 2).unwrap(), Arena::with_density(n, 0.028, 3.3).unwrap())
}

/// Times 800 loops (one decision window) of `e` after a warm-up past the
/// synchronised start, counted in robot-loops.
fn bench_windows<C: Controller>(bencher: Bencher, n: u64, mut e: Emulator<C>) {
    for _ in 0..1600 {
        e.step();
    }
    bencher.counter(divan::counter::ItemsCount::new((n * 800) as usize)).bench_local(|| {
        for _ in 0..800 {
            e.step();
        }
        black_box(e.ticks())
    });
}

/// The Rust bee controller.
#[divan::bench(args = [35, 492, 5000, 100_000], sample_count = 5)]
fn bee_window(bencher: Bencher, n: u64) {
    let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Fixed).unwrap();
    let (swarm, arena) = study_swarm(n);
    bench_windows(bencher, n, swarm::bees(&model, &swarm, &arena, None, &Params::default(), 1, 0).unwrap());
}

/// The same rule as `robots/bee.c` (the C program, built and loaded once).
#[divan::bench(args = [35, 5000], sample_count = 5)]
fn c_bee_window(bencher: Bencher, n: u64) {
    use kilobee_kilolib::compile::{Source, build};
    use kilobee_kilolib::program::{CRobot, Program};
    let bee_c = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/bee.c");
    let program = Program::load(&build(&Source { files: vec![bee_c], defines: vec![] }).unwrap().library).unwrap();
    let (swarm, arena) = study_swarm(n);
    let params = Params::default();
    let initial = swarm::initial_states(&swarm, false, 1, 0);
    let e = swarm::programs(n, &arena, None, &params, 1, 0, |i| {
        CRobot::new(program.clone(), params.robot.loop_s, [0, 0, 1, 2, 0, 0, 0, 0])
            .with_initial_state(initial[i as usize])
    })
    .unwrap();
    bench_windows(bencher, n, e);
}
