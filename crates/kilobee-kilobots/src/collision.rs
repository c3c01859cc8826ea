//! The contact solver: overlaps resolved by relaxation over neighbour lists
//! cached with a skin (Verlet lists), and the caches it keeps.
//!
//! Pairs closer than `d + skin` are listed once, with each robot's partners
//! beside them (CSR), and the lists are rebuilt only after a robot has moved
//! 0.4 of the skin from its anchor (its position at the last rebuild). The
//! same cell list, built at each rebuild, gives the IR medium its candidate
//! receivers.

use kilobee_space::CellList;

use crate::bodies::Bodies;
use crate::params::Params;

const NONE: u32 = u32::MAX;

/// Positions at the last rebuild of the lists, and whether some robot has
/// since gone far enough from its own to make them stale.
#[derive(Debug, Clone)]
pub(crate) struct Anchors {
    pos: Vec<[f64; 2]>,
    /// Squared distance from the anchor beyond which the lists are stale.
    limit: f64,
    stale: bool,
}

impl Anchors {
    /// Whether the robot in slot `k`, now at `p`, is far enough from its
    /// anchor to make the lists stale.
    #[inline]
    pub(crate) fn far(&self, k: usize, p: [f64; 2]) -> bool {
        let (dx, dy) = (p[0] - self.pos[k][0], p[1] - self.pos[k][1]);
        dx * dx + dy * dy > self.limit
    }

    pub(crate) fn len(&self) -> usize {
        self.pos.len()
    }
}

/// Scratch of the contact relaxation: who was pushed in which pass.
#[derive(Debug, Clone, Default)]
struct Passes {
    /// The pass in which each robot was last pushed.
    stamp: Vec<u32>,
    pass: u32,
    /// Robots pushed in the previous and the current pass, in push order.
    previous: Vec<u32>,
    current: Vec<u32>,
}

impl Passes {
    fn resize(&mut self, n: usize) {
        if self.stamp.len() != n {
            self.stamp = vec![NONE; n];
            self.previous = Vec::with_capacity(n);
            self.current = Vec::with_capacity(n);
        }
    }

    #[inline]
    fn mark(&mut self, i: usize) {
        if self.stamp[i] != self.pass {
            self.stamp[i] = self.pass;
            self.current.push(i as u32);
        }
    }

    fn begin(&mut self) {
        std::mem::swap(&mut self.previous, &mut self.current);
        self.current.clear();
        self.pass = self.pass.wrapping_add(1);
        if self.pass == NONE {
            self.pass = 0;
        }
    }
}

/// Contact geometry of one relaxation.
#[derive(Debug, Clone, Copy)]
struct Contact {
    wall: f64,
    /// Pairs closer than this (squared) overlap by more than the slack.
    limit2: f64,
    /// Centre distance a pushed pair is left at: contact plus the slack, so
    /// that a walker pressing on a resting robot is pushed back every other
    /// loop rather than every loop.
    rest: f64,
}

/// Separates `(i, j)` if they overlap by more than the slack (half each along
/// the line of centres, the wall pushing back at once); returns whether it did.
#[inline(always)]
fn resolve_pair(b: &mut Bodies, a: &mut Anchors, p: &mut Passes, c: Contact, i: usize, j: usize) -> bool {
    let dx = b.pos[j][0] - b.pos[i][0];
    let dy = b.pos[j][1] - b.pos[i][1];
    let r2 = dx * dx + dy * dy;
    // No square root for pairs resting in contact.
    if r2 >= c.limit2 {
        return false;
    }
    push_apart(b, a, p, c, (i, j), (r2, dx, dy));
    true
}

#[inline(never)]
fn push_apart(
    b: &mut Bodies,
    a: &mut Anchors,
    p: &mut Passes,
    c: Contact,
    (i, j): (usize, usize),
    (r2, dx, dy): (f64, f64, f64),
) {
    let dist = r2.sqrt();
    // Coincident centres: separate along x.
    let (ux, uy) = if dist > 1e-12 {
        let inv = 1.0 / dist;
        (dx * inv, dy * inv)
    } else {
        (1.0, 0.0)
    };
    let half = 0.5 * (c.rest - dist);
    b.pos[i][0] -= half * ux;
    b.pos[i][1] -= half * uy;
    b.pos[j][0] += half * ux;
    b.pos[j][1] += half * uy;
    b.confine(i, c.wall);
    b.confine(j, c.wall);
    a.stale |= a.far(i, b.pos[i]) | a.far(j, b.pos[j]);
    p.mark(i);
    p.mark(j);
}

/// The contact solver of one swarm: its parameters, the cached neighbour
/// lists (by slot) and its counters.
#[derive(Debug, Clone)]
pub struct Collisions {
    diameter: f64,
    tolerance: f64,
    max_passes: u32,
    skin: f64,
    /// Extra reach of the IR list beyond contacts.
    ir_range: f64,
    /// Candidate contact pairs (closer than d + skin at the last rebuild).
    pairs: Vec<(u32, u32)>,
    /// The same pairs per robot: the partners of robot i are
    /// `partners[first[i]..first[i + 1]]`.
    first: Vec<u32>,
    partners: Vec<u32>,
    scratch: Passes,
    /// Positions at the last rebuild binned in cells of side at least
    /// d + skin: the contact pairs come from the 3 x 3 cells around each
    /// robot, IR receivers from the cells within range + skin of a sender.
    cells: CellList,
    anchors: Anchors,
    rebuilds: u64,
    passes: u64,
}

impl Collisions {
    /// A solver for robots of `diameter` cm, with stale lists.
    pub fn new(diameter: f64, params: &Params) -> Self {
        Collisions {
            diameter,
            tolerance: params.collision.tolerance,
            max_passes: params.collision.max_passes,
            skin: params.collision.skin,
            ir_range: params.ir.range,
            pairs: Vec::new(),
            first: Vec::new(),
            partners: Vec::new(),
            scratch: Passes::default(),
            cells: CellList::new(&[], 1.0),
            anchors: Anchors {
                pos: Vec::new(),
                // Rebuild at 0.4 skin rather than 0.5: the next loop's motion
                // and pushes must not carry a pair from outside the lists into
                // contact.
                limit: (0.4 * params.collision.skin).powi(2),
                stale: true,
            },
            rebuilds: 0,
            passes: 0,
        }
    }

    pub(crate) fn anchors(&self) -> &Anchors {
        &self.anchors
    }

    /// Bytes its lists hold on the heap (a checkpoint's share of it); the
    /// cell list, whose lengths are private to it, counted as its three
    /// per-robot arrays and one start per robot.
    pub(crate) fn heap_bytes(&self) -> usize {
        let n = self.anchors.pos.len();
        let u32s = self.first.len() + self.partners.len() + self.scratch.stamp.len() + 2 * n + 4 * n;
        8 * self.pairs.len() + 4 * u32s + 16 * n
    }

    /// The lists must be rebuilt before the next relaxation (a robot went
    /// far from its anchor, or the slots were renumbered).
    pub(crate) fn invalidate(&mut self) {
        self.anchors.stale = true;
    }

    /// Rebuilds the neighbour lists from `b` if they are stale; returns
    /// whether it did.
    ///
    /// # Complexity
    ///
    /// O(N + pairs) when it rebuilds, O(1) otherwise.
    pub(crate) fn refresh(&mut self, b: &Bodies) -> bool {
        if !self.anchors.stale {
            return false;
        }
        let pts = &b.pos;
        let n = pts.len();
        self.pairs.clear();
        let reach = self.diameter + self.skin;
        self.cells.rebuild(pts, reach);
        self.cells.pairs_into(pts, reach, &mut self.pairs);
        // Per-robot partners (counting sort of both ends), in pair order.
        self.first.clear();
        self.first.resize(n + 1, 0);
        for &(i, j) in &self.pairs {
            self.first[i as usize + 1] += 1;
            self.first[j as usize + 1] += 1;
        }
        for i in 0..n {
            self.first[i + 1] += self.first[i];
        }
        self.partners.clear();
        self.partners.resize(2 * self.pairs.len(), 0);
        let fill = &mut self.scratch.stamp;
        fill.clear();
        fill.extend_from_slice(&self.first[..n]);
        for &(i, j) in &self.pairs {
            self.partners[fill[i as usize] as usize] = j;
            fill[i as usize] += 1;
            self.partners[fill[j as usize] as usize] = i;
            fill[j as usize] += 1;
        }
        fill.clear();
        fill.resize(n, NONE);
        self.anchors.pos.clone_from(pts);
        self.anchors.stale = false;
        self.rebuilds += 1;
        true
    }

    /// Relaxation (Gauss–Seidel) of the overlaps in `b`, centres kept within
    /// `wall` of the arena centre: one pass over every cached pair, then
    /// passes over the partners of the robots pushed in the pass before,
    /// until a pass pushes nothing. That pass proves every cached pair is
    /// within the slack (half the tolerance) of contact: each was checked
    /// after its robots last moved.
    ///
    /// # Complexity
    ///
    /// O(pairs) for the first pass, then O(partners of the pushed robots)
    /// per pass, at most `max_passes` passes.
    pub(crate) fn resolve(&mut self, b: &mut Bodies, wall: f64, moved_far: bool) {
        self.anchors.stale |= moved_far;
        let slack = 0.5 * self.tolerance;
        let c =
            Contact { wall, limit2: (self.diameter - slack) * (self.diameter - slack), rest: self.diameter + slack };
        let a = &mut self.anchors;
        let p = &mut self.scratch;
        p.resize(b.len());
        p.begin();
        for &(i, j) in &self.pairs {
            resolve_pair(b, a, p, c, i as usize, j as usize);
        }
        let mut passes = 1;
        while !p.current.is_empty() && passes < self.max_passes {
            p.begin();
            let robots = std::mem::take(&mut p.previous);
            for &i in &robots {
                let i = i as usize;
                for &j in &self.partners[self.first[i] as usize..self.first[i + 1] as usize] {
                    resolve_pair(b, a, p, c, i, j as usize);
                }
            }
            p.previous = robots;
            passes += 1;
        }
        self.passes += passes as u64;
    }

    /// Relaxation passes run so far.
    pub fn passes(&self) -> u64 {
        self.passes
    }

    /// Times the neighbour lists were rebuilt.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// Calls `f(j)` for every slot that may be within IR range of slot `i`
    /// (a superset: check the distance).
    pub fn for_each_ir_candidate(&self, i: usize, f: impl FnMut(usize)) {
        self.cells.for_each_candidate_within(i, self.ir_range + self.skin, f);
    }
}
