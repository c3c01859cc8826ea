//! The physical world of one swarm, as a pipeline over data: the robot
//! bodies ([`crate::bodies`]), moved each loop by the kinematics
//! ([`crate::kinematics`]) and kept apart by the contact solver
//! ([`crate::collision`]) inside a walled circular arena. The data and each
//! algorithm's caches are separate structs; the world owns them and runs
//! them in order.

use kilobee_space::{CellList, Point};

use crate::bodies::Bodies;
use crate::collision::Collisions;
use crate::controller::Motion;
use crate::kinematics::{Kinematics, Move};
use crate::params::Params;

/// Z-order key of `p` on a grid of `cell` cm over `[-r, r]^2`.
pub fn morton(p: Point, r: f64, cell: f64) -> u64 {
    let spread = |v: f64| {
        let mut v = ((v + r) / cell).max(0.0) as u64 & 0xFFFF_FFFF;
        v = (v | (v << 16)) & 0x0000_FFFF_0000_FFFF;
        v = (v | (v << 8)) & 0x00FF_00FF_00FF_00FF;
        v = (v | (v << 4)) & 0x0F0F_0F0F_0F0F_0F0F;
        v = (v | (v << 2)) & 0x3333_3333_3333_3333;
        (v | (v << 1)) & 0x5555_5555_5555_5555
    };
    spread(p[0]) | (spread(p[1]) << 1)
}

/// The physics of one swarm: arena, bodies, the kinematics' and the contact
/// solver's caches.
#[derive(Debug, Clone)]
pub struct World {
    bodies: Bodies,
    kinematics: Kinematics,
    collisions: Collisions,
    /// Radius within which centres stay: arena radius minus half a diameter.
    wall: f64,
    diameter: f64,
    generation: u64,
}

impl World {
    /// The world of robots at `positions` (cm from the centre) with
    /// `headings` (radians), each with its own `speed` (cm/s) and `turn_rate`
    /// (radians/s), in an arena of `arena_radius` cm, with the loop, pivot
    /// and collision settings of `params`.
    ///
    /// # Panics
    ///
    /// When the lengths of `positions`, `headings`, `speed` and `turn_rate` differ.
    pub fn new(
        arena_radius: f64,
        diameter: f64,
        params: &Params,
        positions: &[Point],
        headings: &[f64],
        speed: &[f64],
        turn_rate: &[f64],
    ) -> Self {
        let dt = params.robot.loop_s;
        let step = speed.iter().map(|v| v * dt).collect();
        let turn = turn_rate.iter().map(|w| Move::left_turn(w * dt, params.robot.pivot)).collect();
        let bodies = Bodies::new(positions, headings, step, turn);
        let mut world = World {
            kinematics: Kinematics::new(bodies.len(), params.robot.pivot),
            bodies,
            collisions: Collisions::new(diameter, params),
            wall: arena_radius - 0.5 * diameter,
            diameter,
            generation: 0,
        };
        world.refresh_lists();
        world
    }

    /// The robot bodies, by slot.
    pub fn bodies(&self) -> &Bodies {
        &self.bodies
    }

    pub(crate) fn bodies_mut(&mut self) -> &mut Bodies {
        &mut self.bodies
    }

    /// The contact solver (its counters and IR candidates).
    pub fn collisions(&self) -> &Collisions {
        &self.collisions
    }

    /// Radius within which centres stay: arena radius minus half a diameter.
    pub fn wall(&self) -> f64 {
        self.wall
    }

    /// Robot (disc) diameter, cm.
    pub fn diameter(&self) -> f64 {
        self.diameter
    }

    /// Rebuilds the neighbour lists when a robot has moved 0.4 of the skin
    /// (or storage was renumbered).
    fn refresh_lists(&mut self) {
        if self.collisions.refresh(&self.bodies) {
            self.bodies.renormalise_headings();
        }
    }

    /// Bytes the world holds on the heap: bodies, the kinematics' cache and
    /// the contact solver's lists (what a checkpoint copies).
    pub(crate) fn heap_bytes(&self) -> usize {
        let b = &self.bodies;
        let n = b.len();
        let each = 16 + 16 + 8 + size_of::<Move>() + size_of::<Motion>() + 4 + 4;
        n * (each + size_of::<Motion>() + size_of::<Move>()) + self.collisions.heap_bytes()
    }

    /// Storage reorders so far; slot indices change with each.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// The slot order that sorts robots along a Z-order (Morton) curve of
    /// 8 cm cells: robots close in space end up close in memory.
    pub fn spatial_order(&self) -> Vec<u32> {
        let r = self.wall + self.diameter;
        // (key, slot) pairs: each key computed once, ties in slot order.
        let mut keyed: Vec<(u64, u32)> =
            self.bodies.pos.iter().enumerate().map(|(k, &p)| (morton(p, r, 8.0), k as u32)).collect();
        keyed.sort_unstable();
        keyed.into_iter().map(|(_, k)| k).collect()
    }

    /// Moves the robot in old slot `order[k]` to slot `k`; neighbour lists are
    /// rebuilt before the next loop.
    pub fn permute(&mut self, order: &[u32]) {
        self.bodies.permute(order);
        self.kinematics.permute(order);
        self.collisions.invalidate();
        self.generation += 1;
    }

    /// Relaxation passes run so far.
    pub fn passes(&self) -> u64 {
        self.collisions.passes()
    }

    /// Times the neighbour lists were rebuilt.
    pub fn rebuilds(&self) -> u64 {
        self.collisions.rebuilds()
    }

    /// Calls `f(j)` for every slot that may be within IR range of slot `i`
    /// (a superset: check the distance).
    pub fn for_each_ir_candidate(&self, i: usize, f: impl FnMut(usize)) {
        self.collisions.for_each_ir_candidate(i, f);
    }

    /// Moves every robot by its motion for one loop, then resolves contacts.
    ///
    /// # Complexity
    ///
    /// O(N + candidate pairs) per loop, plus an O(N + pairs) rebuild every
    /// ~skin / (2 max step) loops.
    pub fn step(&mut self) {
        self.refresh_lists();
        let moved_far = self.kinematics.apply(&mut self.bodies, self.wall, self.collisions.anchors());
        self.collisions.resolve(&mut self.bodies, self.wall, moved_far);
    }

    /// Largest overlap between any two robots now (brute force through the
    /// cell list), for checks.
    pub fn max_overlap(&self) -> f64 {
        let mut worst: f64 = 0.0;
        CellList::pairs_within(&self.bodies.pos, self.diameter, |_, _, r| worst = worst.max(self.diameter - r));
        worst
    }
}
