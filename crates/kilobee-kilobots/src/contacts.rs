//! Time-integrated contact networks: robots i and j are linked in a window of
//! `delta_t` loops if their centre distance was below `r_int` at any loop of
//! it. Recorded as edge lists with the minimum distance reached (up to
//! `r_max`), so a percolation sweep over `r_int` needs one pass.
//!
//! The window of `delta_t` loops is the last `delta_t` loops of each decision
//! window, ending at its boundary: loops `B - delta_t + 1 ..= B` for the boundary
//! `B = (w + 1) * window` of window w (`delta_t = 0`: the snapshot at `B`).

use std::collections::HashMap;

use kilobee_space::CellList;

use crate::world::World;

/// One time-integrated network: `(i, j, minimum distance)` by robot ids,
/// `i < j`, sorted.
pub type Network = Vec<(u32, u32, f64)>;

/// Records the networks of every decision window for several `delta_t`.
#[derive(Debug, Clone)]
pub struct ContactRecorder {
    window: u64,
    delta_t: Vec<u64>,
    r_max: f64,
    skin: f64,
    /// Cached pairs as slots (to read positions) ...
    pairs: Vec<(u32, u32)>,
    /// ... and as robot ids, `(smaller, larger)` (to report them).
    ids: Vec<(u32, u32)>,
    /// Per delta_t, per cached pair: minimum squared distance this window.
    mins: Vec<Vec<f64>>,
    /// Scratch: squared distance of each cached pair now.
    dist2: Vec<f64>,
    /// Minima of pairs from lists replaced during this window, by robot ids.
    merged: Vec<HashMap<(u32, u32), f64>>,
    /// Positions (by slot) at the last rebuild.
    anchor: Vec<[f64; 2]>,
    /// The world's storage generation the slots refer to.
    generation: u64,
}

impl ContactRecorder {
    /// # Panics
    ///
    /// When a `delta_t` exceeds the window.
    pub fn new(window: u64, delta_t: &[u64], r_max: f64, skin: f64) -> Self {
        assert!(delta_t.iter().all(|&d| d <= window), "delta_t longer than the window");
        ContactRecorder {
            window,
            delta_t: delta_t.to_vec(),
            r_max,
            skin,
            pairs: Vec::new(),
            ids: Vec::new(),
            mins: vec![Vec::new(); delta_t.len()],
            dist2: Vec::new(),
            merged: vec![HashMap::new(); delta_t.len()],
            anchor: Vec::new(),
            generation: u64::MAX,
        }
    }

    fn flush(&mut self) {
        for (k, mins) in self.mins.iter_mut().enumerate() {
            let r2 = self.r_max * self.r_max;
            for (p, m) in self.ids.iter().zip(mins.iter_mut()) {
                if *m < r2 {
                    let d = m.sqrt();
                    let e = self.merged[k].entry(*p).or_insert(f64::INFINITY);
                    *e = e.min(d);
                }
                *m = f64::INFINITY;
            }
        }
    }

    fn rebuild(&mut self, world: &World) {
        self.flush();
        let pairs = &mut self.pairs;
        pairs.clear();
        CellList::pairs_within(world.bodies().positions(), self.r_max + self.skin, |i, j, _| {
            pairs.push((i as u32, j as u32))
        });
        let id = world.bodies().ids();
        self.ids = self
            .pairs
            .iter()
            .map(|&(i, j)| {
                let (a, b) = (id[i as usize], id[j as usize]);
                (a.min(b), a.max(b))
            })
            .collect();
        self.generation = world.generation();
        for m in &mut self.mins {
            m.clear();
            m.resize(self.pairs.len(), f64::INFINITY);
        }
        self.anchor.clear();
        self.anchor.extend_from_slice(world.bodies().positions());
    }

    /// Whether a robot moved more than half the skin since the last rebuild.
    fn moved_half_skin(&self, world: &World) -> bool {
        let limit = 0.25 * self.skin * self.skin;
        let pos = world.bodies().positions();
        pos.len() != self.anchor.len()
            || pos.iter().zip(&self.anchor).any(|(p, a)| (p[0] - a[0]).powi(2) + (p[1] - a[1]).powi(2) > limit)
    }

    /// Observes the world after loop `ticks`; at a window boundary returns the
    /// ended window's index and its network for each `delta_t` (in the order given).
    pub fn observe(&mut self, ticks: u64, world: &World) -> Option<(u64, Vec<Network>)> {
        if ticks == 0 {
            // Loop 0 ends no window: window w covers loops w W + 1 ..= (w + 1) W.
            return None;
        }
        let to_boundary = (self.window - ticks % self.window) % self.window;
        let active = |d: u64| to_boundary < d || to_boundary == 0;
        if self.delta_t.iter().any(|&d| active(d)) {
            // Rebuild when robots may have left the cached reach, or when the
            // world renumbered its storage (cached slots are then stale).
            if self.generation != world.generation() || self.moved_half_skin(world) {
                self.rebuild(world);
            }
            // Squared distances: the square root waits for the minimum.
            let p = world.bodies().positions();
            self.dist2.clear();
            self.dist2.extend(self.pairs.iter().map(|&(i, j)| {
                let (a, b) = (p[i as usize], p[j as usize]);
                (b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1])
            }));
            for (k, &d) in self.delta_t.iter().enumerate() {
                if active(d) {
                    for (m, &d2) in self.mins[k].iter_mut().zip(&self.dist2) {
                        *m = m.min(d2);
                    }
                }
            }
        }
        if to_boundary != 0 {
            return None;
        }
        self.flush();
        let networks = self
            .merged
            .iter_mut()
            .map(|m| {
                let mut net: Network = m.drain().map(|((i, j), d)| (i, j, d)).collect();
                net.sort_by_key(|a| (a.0, a.1));
                net
            })
            .collect();
        Some((ticks / self.window - 1, networks))
    }
}
