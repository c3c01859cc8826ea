//! The robot bodies of one swarm: data only (the set), kept apart from the
//! algorithms that move them ([`crate::kinematics`], [`crate::collision`]) and
//! their caches.
//!
//! Storage is by slot, a structure of arrays: slot `k` holds robot `id(k)`,
//! and slots are renumbered along a space-filling curve from time to time
//! ([`crate::world::World::permute`]); ids never change. Read a robot through
//! the accessors, by slot, or find its slot with [`Bodies::slot`].

use kilobee_space::Point;

use crate::controller::Motion;
use crate::kinematics::Move;

/// Robot bodies: structure of arrays, indexed by slot.
#[derive(Debug, Clone)]
pub struct Bodies {
    /// Centre `[x, y]`, cm from the arena centre (interleaved: one cache line
    /// holds both coordinates of a robot).
    pub(crate) pos: Vec<[f64; 2]>,
    /// Heading as a unit vector `[cos, sin]`.
    pub(crate) head: Vec<[f64; 2]>,
    /// Forward step per loop, cm (a per-robot constant).
    pub(crate) step: Vec<f64>,
    /// Per-loop motion of a robot turning left; a right turn is its mirror
    /// image (a per-robot constant).
    pub(crate) turn: Vec<Move>,
    /// The motion its controller set.
    pub(crate) motion: Vec<Motion>,
    /// The robot id in each slot.
    pub(crate) ids: Vec<u32>,
    /// The slot of each robot id (the inverse of `ids`).
    slots: Vec<u32>,
}

impl Bodies {
    /// Robots in slot = id order, stopped.
    ///
    /// # Panics
    ///
    /// When the lengths of `positions`, `headings`, `step` and `turn` differ.
    pub(crate) fn new(positions: &[Point], headings: &[f64], step: Vec<f64>, turn: Vec<Move>) -> Self {
        let n = positions.len();
        assert!(headings.len() == n && step.len() == n && turn.len() == n);
        Bodies {
            pos: positions.to_vec(),
            head: headings.iter().map(|h| [h.cos(), h.sin()]).collect(),
            step,
            turn,
            motion: vec![Motion::Stop; n],
            ids: (0..n as u32).collect(),
            slots: (0..n as u32).collect(),
        }
    }

    /// Moves the robot in old slot `order[k]` to slot `k`.
    pub(crate) fn permute(&mut self, order: &[u32]) {
        self.pos = permuted(&self.pos, order);
        self.head = permuted(&self.head, order);
        self.step = permuted(&self.step, order);
        self.turn = permuted(&self.turn, order);
        self.motion = permuted(&self.motion, order);
        self.ids = permuted(&self.ids, order);
        for (k, &id) in self.ids.iter().enumerate() {
            self.slots[id as usize] = k as u32;
        }
    }

    /// Projects robot `k` back inside the wall radius `w`.
    #[inline]
    pub(crate) fn confine(&mut self, k: usize, w: f64) {
        let r2 = self.pos[k][0] * self.pos[k][0] + self.pos[k][1] * self.pos[k][1];
        if r2 <= w * w {
            return;
        }
        let s = w / r2.sqrt();
        self.pos[k][0] *= s;
        self.pos[k][1] *= s;
    }

    /// Renormalises every heading against slow rounding drift of the
    /// rotations: one Newton step towards |h| = 1 (the drift is ~1e-16 per loop).
    pub(crate) fn renormalise_headings(&mut self) {
        for h in &mut self.head {
            let k = 1.5 - 0.5 * (h[0] * h[0] + h[1] * h[1]);
            h[0] *= k;
            h[1] *= k;
        }
    }

    /// Number of robots.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Whether the swarm has no robot.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Centre of the robot in slot `k`, cm from the arena centre.
    pub fn position(&self, k: usize) -> Point {
        self.pos[k]
    }

    /// Every centre, by slot.
    pub fn positions(&self) -> &[Point] {
        &self.pos
    }

    /// Heading of the robot in slot `k` in radians, in (-pi, pi].
    pub fn heading(&self, k: usize) -> f64 {
        self.head[k][1].atan2(self.head[k][0])
    }

    /// Heading of the robot in slot `k` as a unit vector `[cos, sin]`.
    pub fn direction(&self, k: usize) -> [f64; 2] {
        self.head[k]
    }

    /// The motion the controller in slot `k` set.
    pub fn motion(&self, k: usize) -> Motion {
        self.motion[k]
    }

    /// The robot id in slot `k`.
    pub fn id(&self, k: usize) -> u32 {
        self.ids[k]
    }

    /// Robot ids by slot.
    pub fn ids(&self) -> &[u32] {
        &self.ids
    }

    /// The slot of robot `id`.
    pub fn slot(&self, id: u32) -> usize {
        self.slots[id as usize] as usize
    }

    /// Slots by robot id: `slots()[id]` is the slot of robot `id`.
    pub fn slots(&self) -> &[u32] {
        &self.slots
    }
}

/// `v` reordered so that element `k` is `v[order[k]]`.
pub fn permuted<T: Clone>(v: &[T], order: &[u32]) -> Vec<T> {
    order.iter().map(|&k| v[k as usize].clone()).collect()
}
