//! What a checkpoint says it holds against what it allocates: a counting
//! allocator around the system's, the Rust bee and bee.c, N = 35 and 300.

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use kilobee_debug::robot;
use kilobee_run::{Overrides, Scenario};

struct Counting;

static ALLOCATED: AtomicUsize = AtomicUsize::new(0);

// SAFETY: the system allocator's calls, passed through unchanged; only a
// counter is added.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATED.fetch_add(layout.size(), Ordering::Relaxed);
        // SAFETY: as the caller promises.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as the caller promises.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn scenario(n: u64, c: bool) -> Scenario {
    let decision = if c {
        let bee = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/bee.c");
        format!("controller = \"c\"\nprogram = \"{}\"\nmax_distance = 7.0", bee.canonicalize().unwrap().display())
    } else {
        "controller = \"bee\"".to_string()
    };
    let d = n * 3 / 7;
    let text = format!(
        "level = \"kilobots\"\n[model]\nlambda = 0.6\nsites = [ {{ quality = 7, discovery = 0.3 }}, {{ quality = 10, discovery = 0.3 }} ]\n\
         [swarm]\nn = {n}\ninitial = [{}, {d}, {d}]\n[arena]\ndensity = 0.028\n[decision]\n{decision}\n",
        n - 2 * d
    );
    kilobee_run::program::load(Scenario::from_toml(&text, "bytes.toml", &Overrides::default()).unwrap()).unwrap()
}

#[test]
fn a_checkpoints_bytes_are_within_a_quarter_of_what_it_allocates() {
    for (n, c) in [(35, false), (35, true), (300, false), (300, true)] {
        let mut e = robot::swarm(&scenario(n, c), 0).unwrap();
        e.log_deliveries(true);
        for _ in 0..1200 {
            e.step();
        }
        let before = ALLOCATED.load(Ordering::Relaxed);
        let saved = e.checkpoint();
        let allocated = ALLOCATED.load(Ordering::Relaxed) - before + size_of_val(&saved);
        let ratio = saved.bytes() as f64 / allocated as f64;
        assert!((0.75..=1.25).contains(&ratio), "N = {n}, C {c}: {} bytes said, {allocated} allocated", saved.bytes());
    }
}
