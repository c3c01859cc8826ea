//! Profiling driver: `cargo run --release -p kilobee-kilobots --example profile -- N LOOPS [WARMUP]`
//! (the bee controller at n = 0.028 / cm^2; timing starts after WARMUP loops, default 1600).
use kilobee_kilobots::{params::Params, swarm};
use kilobee_model::{Dance, Model, Site, Swarm};
use kilobee_space::Arena;

fn main() {
    let args: Vec<u64> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    let (n, loops) = (args.first().copied().unwrap_or(35), args.get(1).copied().unwrap_or(200_000));
    let warmup = args.get(2).copied().unwrap_or(1600);
    let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Fixed).unwrap();
    let d = n * 3 / 7;
    let swarm = Swarm::new(n, vec![n - 2 * d, d, d], 2).unwrap();
    let arena = Arena::with_density(n, 0.028, 3.3).unwrap();
    let mut e = swarm::bees(&model, &swarm, &arena, None, &Params::default(), 1, 0).unwrap();
    for _ in 0..warmup {
        e.step();
    }
    let t = std::time::Instant::now();
    for _ in 0..loops {
        e.step();
    }
    let s = t.elapsed().as_secs_f64();
    let total = (loops + warmup) as f64;
    println!(
        "{:.2e} robot-loops/s, {} rebuilds, {:.2} relaxation passes per loop",
        (n * loops) as f64 / s,
        e.world.rebuilds(),
        e.world.passes() as f64 / total
    );
}
