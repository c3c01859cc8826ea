//! Cost of one step of each well-mixed engine against N.

use divan::{Bencher, black_box};
use kilobee_model::{Dance, Model, Site, Swarm};
use kilobee_random::stream;
use kilobee_swarm::Engine;
use kilobee_swarm::well_mixed::{Agents, Counts};

fn main() {
    divan::main();
}

fn model(dance: Dance) -> Model {
    Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, dance).unwrap()
}

/// Swarm started near its stationary state so every step has all transitions.
fn swarm(n: u64) -> Swarm {
    let d1 = n / 4;
    let d2 = n / 2;
    Swarm::new(n, vec![n - d1 - d2, d1, d2], 2).unwrap()
}

const SIZES: [u64; 4] = [35, 10_000, 1_000_000, 1_000_000_000];

#[divan::bench(args = SIZES)]
fn counts_step_geometric(bencher: Bencher, n: u64) {
    let mut e = Counts::new(&model(Dance::Geometric), &swarm(n));
    let mut rng = stream::rng(1, 0, 0);
    bencher.bench_local(|| e.step(black_box(&mut rng)));
}

#[divan::bench(args = SIZES)]
fn counts_step_fixed(bencher: Bencher, n: u64) {
    let mut e = Counts::new(&model(Dance::Fixed), &swarm(n));
    let mut rng = stream::rng(1, 0, 0);
    bencher.bench_local(|| e.step(black_box(&mut rng)));
}

/// Per-agent engine; the counter gives agent-updates per second.
#[divan::bench(args = [35, 10_000, 1_000_000], sample_count = 30)]
fn agents_step_geometric(bencher: Bencher, n: u64) {
    let mut e = Agents::new(&model(Dance::Geometric), &swarm(n)).unwrap();
    let mut rng = stream::rng(1, 0, 0);
    bencher.counter(divan::counter::ItemsCount::new(n as usize)).bench_local(|| e.step(black_box(&mut rng)));
}

#[divan::bench(args = [35, 10_000, 1_000_000], sample_count = 30)]
fn agents_step_fixed(bencher: Bencher, n: u64) {
    let mut e = Agents::new(&model(Dance::Fixed), &swarm(n)).unwrap();
    let mut rng = stream::rng(1, 0, 0);
    bencher.counter(divan::counter::ItemsCount::new(n as usize)).bench_local(|| e.step(black_box(&mut rng)));
}

/// One step of 10^9 agents (1 GB of state): the per-agent cost at the largest N.
#[divan::bench(sample_count = 3, sample_size = 1)]
fn agents_step_geometric_1e9(bencher: Bencher) {
    let mut e = Agents::new(&model(Dance::Geometric), &swarm(1_000_000_000)).unwrap();
    let mut rng = stream::rng(1, 0, 0);
    bencher.counter(divan::counter::ItemsCount::new(1_000_000_000usize)).bench_local(|| e.step(black_box(&mut rng)));
}
