//! Configurations per second and the one-pass percolation sweep (issue 3 targets).

use divan::{Bencher, black_box};
use kilobee_network::{candidate_edges, sweep};
use kilobee_random::stream;
use kilobee_space::Arena;

fn main() {
    divan::main();
}

const SIZES: [u64; 4] = [35, 492, 10_000, 1_000_000];

fn arena(n: u64) -> Arena {
    Arena::with_density(n, 0.028, 3.3).unwrap()
}

#[divan::bench(args = SIZES, sample_count = 10)]
fn placement(bencher: Bencher, n: u64) {
    let a = arena(n);
    let mut rep = 0;
    bencher.bench_local(|| {
        rep += 1;
        black_box(a.place(n, &mut stream::rng(1, rep, stream::PLACEMENT)).unwrap())
    });
}

/// Candidate edges up to 12 cm, sorted sweep over r_int = 2..12 cm in 0.05 steps.
#[divan::bench(args = SIZES, sample_count = 10)]
fn sweep_to_12cm(bencher: Bencher, n: u64) {
    let points = arena(n).place(n, &mut stream::rng(1, 0, stream::PLACEMENT)).unwrap();
    let radii: Vec<f64> = (0..=200).map(|i| 2.0 + i as f64 * 0.05).collect();
    bencher.bench_local(|| {
        let edges = candidate_edges(&points, 12.0);
        black_box(sweep(points.len(), &edges, &radii))
    });
}
