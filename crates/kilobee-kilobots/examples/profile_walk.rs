//! Profiling driver for the walk controller: `... --example profile_walk -- N LOOPS [WARMUP]`.
use kilobee_kilobots::{params::Params, swarm};
use kilobee_space::Arena;

fn main() {
    let args: Vec<u64> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    let (n, loops) = (args.first().copied().unwrap_or(35), args.get(1).copied().unwrap_or(200_000));
    let warmup = args.get(2).copied().unwrap_or(1600);
    let arena = Arena::with_density(n, 0.028, 3.3).unwrap();
    let mut e = swarm::walkers(n, &arena, None, &Params::default(), 1, 0).unwrap();
    for _ in 0..warmup {
        e.step();
    }
    let t = std::time::Instant::now();
    for _ in 0..loops {
        e.step();
    }
    println!("{:.2e} robot-loops/s", (n * loops) as f64 / t.elapsed().as_secs_f64());
}
