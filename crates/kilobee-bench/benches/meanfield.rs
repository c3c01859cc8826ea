//! Mean-field solves per second.

use divan::{Bencher, black_box};
use kilobee_meanfield::{crossover, stationary};
use kilobee_model::{Dance, Model, Site};

fn main() {
    divan::main();
}

/// 1000 stationary solves over a lambda sweep (study model, symmetric).
#[divan::bench(args = [2, 5, 10])]
fn stationary_1000(bencher: Bencher, k: usize) {
    let sites: Vec<Site> = (0..k).map(|i| Site::new(7.0 + 3.0 * i as f64 / (k - 1) as f64, 0.6 / k as f64)).collect();
    let models: Vec<Model> =
        (0..1000).map(|i| Model::new(sites.clone(), i as f64 / 1000.0, Dance::Geometric).unwrap()).collect();
    bencher.counter(divan::counter::ItemsCount::new(1000usize)).bench(|| {
        for m in &models {
            black_box(stationary(black_box(m)));
        }
    });
}

#[divan::bench]
fn crossover_study(bencher: Bencher) {
    let m = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.0, Dance::Geometric).unwrap();
    bencher.bench(|| black_box(crossover(black_box(&m))));
}
