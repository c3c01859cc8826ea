//! The robot channel model against the ideal one: robot-loops per second of
//! the Rust bee at the study's density (n = 0.028 / cm^2), N = 35 and 5000,
//! one decision window after a warm-up (target: robot at most 1.3x ideal).

use divan::{Bencher, black_box};
use kilobee_kilobots::emulator::Emulator;
use kilobee_kilobots::params::{IrModel, Params};
use kilobee_kilobots::swarm;
use kilobee_model::{Dance, Model, Site, Swarm};
use kilobee_space::Arena;

fn main() {
    divan::main();
}

fn bees(n: u64, model: IrModel) -> Emulator<kilobee_kilobots::bee::Bee> {
    let rule = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Fixed).unwrap();
    let d = n * 3 / 7;
    let s = Swarm::new(n, vec![n - 2 * d, d, d], 2).unwrap();
    let arena = Arena::with_density(n, 0.028, 3.3).unwrap();
    let mut params = Params::default();
    params.ir.model = model;
    if let Ok(p) = std::env::var("PEAK") {
        params.ir.peak = p.parse().unwrap();
    }
    swarm::bees(&rule, &s, &arena, None, &params, 1, 0).unwrap()
}

fn window(bencher: Bencher, n: u64, model: IrModel) {
    let mut e = bees(n, model);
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

/// `ir.model = "ideal"`.
#[divan::bench(args = [35, 5000], sample_count = 10)]
fn ideal(bencher: Bencher, n: u64) {
    window(bencher, n, IrModel::Ideal);
}

/// `ir.model = "robot"` with its defaults.
#[divan::bench(args = [35, 5000], sample_count = 10)]
fn robot(bencher: Bencher, n: u64) {
    window(bencher, n, IrModel::Robot);
}
