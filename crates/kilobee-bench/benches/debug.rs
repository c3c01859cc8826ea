//! `kilobee debug`'s costs at N = 35 and N = 1000 (the study's density,
//! 0.028 robots / cm^2), for the Rust bee and robots/bee.c: one loop
//! stepped in a session (checkpoints every K = 1000 loops included), a
//! rewind of 10,000 loops (a checkpoint restored, then the loops from it
//! re-simulated: 500, a typical case, or 999, the worst), and one checkpoint
//! (its bytes counted by divan's allocation profiler).
//!
//! ```sh
//! cargo bench -p kilobee-bench --bench debug
//! ```

use divan::{Bencher, black_box};
use kilobee_debug::Session;
use kilobee_debug::robot;
use kilobee_run::{Overrides, Scenario};

#[global_allocator]
static ALLOC: divan::AllocProfiler = divan::AllocProfiler::system();

fn main() {
    divan::main();
}

const SIZES: [u64; 2] = [35, 1000];

/// The study's swarm of `n` robots running `program` (the Rust bee, or
/// robots/bee.c), long enough for any number of iterations.
fn scenario(n: u64, c: bool) -> Scenario {
    let decision = if c {
        let bee = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/bee.c");
        format!("controller = \"c\"\nprogram = \"{}\"\nmax_distance = 7.0", bee.canonicalize().unwrap().display())
    } else {
        "controller = \"bee\"".to_string()
    };
    let d = n * 3 / 7;
    let text = format!(
        r#"
level = "kilobots"
seed = 1
[model]
lambda = 0.6
dance = "fixed"
sites = [ {{ quality = 7, discovery = 0.3 }}, {{ quality = 10, discovery = 0.3 }} ]
[swarm]
n = {n}
initial = [{}, {d}, {d}]
[time]
steps = 4000
transient = 1
[arena]
density = 0.028
[decision]
window = 800
{decision}
"#,
        n - 2 * d
    );
    kilobee_run::program::load(Scenario::from_toml(&text, "bench.toml", &Overrides::default()).unwrap()).unwrap()
}

fn session(n: u64, c: bool) -> Session {
    let mut s = Session::new(&scenario(n, c), 0, kilobee_debug::CHECKPOINT_EVERY).unwrap();
    s.goto(21_000).unwrap();
    let info = s.info();
    eprintln!(
        "N = {n} {}: {} checkpoints at loop {}, {} bytes, {} bytes each",
        if c { "bee.c" } else { "bee" },
        info.checkpoints,
        info.loop_index,
        info.checkpoint_bytes,
        info.checkpoint_bytes / info.checkpoints
    );
    s
}

fn step(bencher: Bencher, n: u64, c: bool) {
    let mut s = session(n, c);
    bencher.bench_local(|| black_box(s.step(1).unwrap().loop_index));
}

#[divan::bench(args = SIZES)]
fn step_one_loop_bee(bencher: Bencher, n: u64) {
    step(bencher, n, false);
}

#[divan::bench(args = SIZES)]
fn step_one_loop_bee_c(bencher: Bencher, n: u64) {
    step(bencher, n, true);
}

/// Each iteration goes back 10,000 loops to `base + replay` (the checkpoint
/// at `base`, then `replay` loops) and is put forward again untimed.
fn rewind(bencher: Bencher, n: u64, c: bool, replay: u64) {
    let mut s = session(n, c);
    let (from, to) = (20_000 + replay, 10_000 + replay);
    bencher.bench_local(|| {
        s.goto(to).unwrap();
        black_box(s.loop_index());
        // Forward again (timed as well: the same cost, a checkpoint ahead
        // restored and `replay` loops), so each iteration is two jumps.
        s.goto(from).unwrap();
    });
}

#[divan::bench(args = SIZES, sample_count = 10)]
fn rewind_10000_there_and_back_replay_500_bee(bencher: Bencher, n: u64) {
    rewind(bencher, n, false, 500);
}

#[divan::bench(args = SIZES, sample_count = 10)]
fn rewind_10000_there_and_back_replay_999_bee(bencher: Bencher, n: u64) {
    rewind(bencher, n, false, 999);
}

#[divan::bench(args = SIZES, sample_count = 10)]
fn rewind_10000_there_and_back_replay_500_bee_c(bencher: Bencher, n: u64) {
    rewind(bencher, n, true, 500);
}

#[divan::bench(args = SIZES, sample_count = 10)]
fn rewind_10000_there_and_back_replay_999_bee_c(bencher: Bencher, n: u64) {
    rewind(bencher, n, true, 999);
}

/// One checkpoint of the swarm: its time, and its bytes in the profiler's
/// "alloc" column.
fn checkpoint(bencher: Bencher, n: u64, c: bool) {
    let mut e = robot::swarm(&scenario(n, c), 0).unwrap();
    e.log_deliveries(true);
    for _ in 0..1000 {
        e.step();
    }
    bencher.bench_local(|| black_box(e.checkpoint()));
}

#[divan::bench(args = SIZES)]
fn checkpoint_bee(bencher: Bencher, n: u64) {
    checkpoint(bencher, n, false);
}

#[divan::bench(args = SIZES)]
fn checkpoint_bee_c(bencher: Bencher, n: u64) {
    checkpoint(bencher, n, true);
}
