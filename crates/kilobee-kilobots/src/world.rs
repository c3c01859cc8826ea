//! The physical world: robot bodies in a walled circular arena (data), and the
//! physics pipeline that moves them and resolves contacts (algorithms).
//!
//! Headings are kept as unit vectors and a robot's motion as one complex
//! multiply-add per loop, so a loop needs no trigonometry and no branch on
//! the motion. Contacts use neighbour lists cached with a skin (Verlet
//! lists): pairs closer than `d + skin` are listed once, with each robot's
//! partners beside them, and the lists are rebuilt only after a robot has
//! moved 0.4 of the skin. The same cell list, built at each rebuild, gives
//! the IR medium its candidate receivers.

use kilobee_space::{CellList, Point};

use crate::controller::Motion;
use crate::params::Params;

/// Robot bodies: structure of arrays, indexed by robot id.
#[derive(Debug, Clone)]
pub struct Bodies {
    /// Centre `[x, y]`, cm from the arena centre (interleaved: one cache line
    /// holds both coordinates of a robot).
    pub pos: Vec<[f64; 2]>,
    /// Heading as a unit vector `[cos, sin]`.
    pub head: Vec<[f64; 2]>,
    /// Forward step per loop, cm.
    pub step: Vec<f64>,
    /// Per-loop motion of a robot turning left; a right turn is its mirror image.
    pub turn: Vec<Move>,
    pub motion: Vec<Motion>,
    /// The motion the kinematics last applied to each robot, and its move
    /// (recomputed only when the controller changes the motion).
    applied: Vec<Motion>,
    moves: Vec<Move>,
    /// The robot id in each slot: storage is reordered along a space-filling
    /// curve from time to time, ids never change.
    pub ids: Vec<u32>,
    /// Positions at the last rebuild of the neighbour lists.
    anchor: Vec<[f64; 2]>,
    /// Squared distance from the anchor beyond which the lists are stale.
    anchor_limit: f64,
    /// Some robot went beyond it since the last rebuild.
    stale: bool,
}

impl Bodies {
    /// Projects robot `i` back inside the wall radius `w`.
    #[inline]
    fn confine(&mut self, i: usize, w: f64) {
        let r2 = self.pos[i][0] * self.pos[i][0] + self.pos[i][1] * self.pos[i][1];
        if r2 <= w * w {
            return;
        }
        let k = w / r2.sqrt();
        self.pos[i][0] *= k;
        self.pos[i][1] *= k;
    }

    /// Whether robot `i` is far enough from its anchor to make the lists stale.
    #[inline]
    fn far(&self, i: usize) -> bool {
        let (dx, dy) = (self.pos[i][0] - self.anchor[i][0], self.pos[i][1] - self.anchor[i][1]);
        dx * dx + dy * dy > self.anchor_limit
    }

    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    pub fn position(&self, i: usize) -> Point {
        self.pos[i]
    }

    pub fn positions(&self) -> Vec<Point> {
        self.pos.clone()
    }

    /// Heading in radians, in (-pi, pi].
    pub fn heading(&self, i: usize) -> f64 {
        self.head[i][1].atan2(self.head[i][0])
    }
}

/// One loop of a robot's motion as complex numbers acting on its heading
/// `h`: the centre moves by `(kx + i ky) h` and the heading becomes
/// `(c + i s) h`. Straight: `k` is the step and the rotation 1; stopped: `k`
/// is 0. A right turn is the complex conjugate of the left one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Move {
    pub kx: f64,
    pub ky: f64,
    pub c: f64,
    pub s: f64,
}

impl Move {
    const STOP: Move = Move { kx: 0.0, ky: 0.0, c: 1.0, s: 0.0 };

    fn straight(step: f64) -> Self {
        Move { kx: step, ..Move::STOP }
    }

    /// A left turn by `angle` (radians) about the leg at `pivot` (body frame,
    /// x forward, y to the left).
    pub fn left_turn(angle: f64, pivot: [f64; 2]) -> Self {
        let (c, s) = (angle.cos(), angle.sin());
        // The leg sits at p h (p = px + i py); turning about it moves the
        // centre by (1 - rotation) p h.
        let [px, py] = pivot;
        let (ax, ay) = (1.0 - c, -s);
        Move { kx: ax * px - ay * py, ky: ax * py + ay * px, c, s }
    }

    fn mirrored(self) -> Self {
        Move { ky: -self.ky, s: -self.s, ..self }
    }
}

const NONE: u32 = u32::MAX;

/// `v` reordered so that element `k` is `v[order[k]]`.
pub fn permuted<T: Clone>(v: &[T], order: &[u32]) -> Vec<T> {
    order.iter().map(|&k| v[k as usize].clone()).collect()
}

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
fn resolve_pair(b: &mut Bodies, p: &mut Passes, c: Contact, i: usize, j: usize) -> bool {
    let dx = b.pos[j][0] - b.pos[i][0];
    let dy = b.pos[j][1] - b.pos[i][1];
    let r2 = dx * dx + dy * dy;
    // No square root for pairs resting in contact.
    if r2 >= c.limit2 {
        return false;
    }
    push_apart(b, p, c, (i, j), (r2, dx, dy));
    true
}

#[inline(never)]
fn push_apart(b: &mut Bodies, p: &mut Passes, c: Contact, (i, j): (usize, usize), (r2, dx, dy): (f64, f64, f64)) {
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
    b.stale |= b.far(i) | b.far(j);
    p.mark(i);
    p.mark(j);
}

/// The physics of one swarm: arena, bodies, cached neighbour lists.
#[derive(Debug, Clone)]
pub struct World {
    pub bodies: Bodies,
    /// Radius within which centres stay: arena radius minus half a diameter.
    pub wall: f64,
    pub diameter: f64,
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
    rebuilds: u64,
    generation: u64,
    passes: u64,
}

impl World {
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
        let n = positions.len();
        assert!(headings.len() == n && speed.len() == n && turn_rate.len() == n);
        let dt = params.robot.loop_s;
        let bodies = Bodies {
            pos: positions.to_vec(),
            head: headings.iter().map(|h| [h.cos(), h.sin()]).collect(),
            step: speed.iter().map(|v| v * dt).collect(),
            turn: turn_rate.iter().map(|w| Move::left_turn(w * dt, params.robot.pivot)).collect(),
            motion: vec![Motion::Stop; n],
            applied: vec![Motion::Stop; n],
            moves: vec![Move::STOP; n],
            ids: (0..n as u32).collect(),
            anchor: Vec::new(),
            // Rebuild at 0.4 skin rather than 0.5: the next loop's motion and
            // pushes must not carry a pair from outside the lists into contact.
            anchor_limit: (0.4 * params.collision.skin).powi(2),
            stale: true,
        };
        let mut world = World {
            bodies,
            wall: arena_radius - 0.5 * diameter,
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
            rebuilds: 0,
            generation: 0,
            passes: 0,
        };
        world.refresh_lists();
        world
    }

    /// Rebuilds the neighbour lists when a robot has moved 0.4 of the skin.
    fn refresh_lists(&mut self) {
        if !self.bodies.stale {
            return;
        }
        let pts = &self.bodies.pos;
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
        // Renormalise headings against slow rounding drift of the rotations:
        // one Newton step towards |h| = 1 (the drift is ~1e-16 per loop).
        for h in &mut self.bodies.head {
            let k = 1.5 - 0.5 * (h[0] * h[0] + h[1] * h[1]);
            h[0] *= k;
            h[1] *= k;
        }
        self.bodies.anchor.clone_from(&self.bodies.pos);
        self.bodies.stale = false;
        self.rebuilds += 1;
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
        let b = &mut self.bodies;
        b.pos = permuted(&b.pos, order);
        b.head = permuted(&b.head, order);
        b.step = permuted(&b.step, order);
        b.turn = permuted(&b.turn, order);
        b.motion = permuted(&b.motion, order);
        b.applied = permuted(&b.applied, order);
        b.moves = permuted(&b.moves, order);
        b.ids = permuted(&b.ids, order);
        b.stale = true;
        self.generation += 1;
    }

    /// Relaxation passes run so far.
    pub fn passes(&self) -> u64 {
        self.passes
    }

    /// Times the neighbour lists were rebuilt.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// Calls `f(j)` for every robot that may be within IR range of `i`
    /// (a superset: check the distance).
    pub fn for_each_ir_candidate(&self, i: usize, f: impl FnMut(usize)) {
        self.cells.for_each_candidate_within(i, self.ir_range + self.skin, f);
    }

    /// Moves every robot by its motion for one loop, then resolves contacts.
    ///
    /// # Complexity
    ///
    /// O(N + candidate pairs) per loop, plus an O(N + pairs) rebuild every
    /// ~skin / (2 max step) loops.
    pub fn step(&mut self) {
        self.refresh_lists();
        self.kinematics();
        self.resolve_contacts();
    }

    /// Every robot goes through the same arithmetic, stopped or not (its
    /// move is then exactly zero): no branch on the motion to mispredict in a
    /// mixed swarm.
    fn kinematics(&mut self) {
        let wall = self.wall;
        let b = &mut self.bodies;
        let mut stale = false;
        let n = b.pos.len();
        // Equal lengths, stated once, spare the bounds checks in the loop.
        assert!(b.head.len() == n && b.step.len() == n && b.turn.len() == n && b.anchor.len() == n);
        assert!(b.motion.len() == n && b.applied.len() == n && b.moves.len() == n);
        for i in 0..n {
            let motion = b.motion[i];
            if motion != b.applied[i] {
                b.applied[i] = motion;
                b.moves[i] = match motion {
                    Motion::Stop => Move::STOP,
                    Motion::Straight => Move::straight(b.step[i]),
                    Motion::Left => b.turn[i],
                    Motion::Right => b.turn[i].mirrored(),
                };
            }
            let m = b.moves[i];
            let [hx, hy] = b.head[i];
            b.pos[i][0] += m.kx * hx - m.ky * hy;
            b.pos[i][1] += m.kx * hy + m.ky * hx;
            b.head[i] = [m.c * hx - m.s * hy, m.s * hx + m.c * hy];
            b.confine(i, wall);
            stale |= b.far(i);
        }
        b.stale |= stale;
    }

    /// Relaxation (Gauss–Seidel): one pass over every cached pair, then
    /// passes over the partners of the robots pushed in the pass before,
    /// until a pass pushes nothing. That pass proves every cached pair is
    /// within the slack (half the tolerance) of contact: each was checked
    /// after its robots last moved.
    fn resolve_contacts(&mut self) {
        let slack = 0.5 * self.tolerance;
        let c = Contact {
            wall: self.wall,
            limit2: (self.diameter - slack) * (self.diameter - slack),
            rest: self.diameter + slack,
        };
        let b = &mut self.bodies;
        let p = &mut self.scratch;
        p.resize(b.len());
        p.begin();
        for &(i, j) in &self.pairs {
            resolve_pair(b, p, c, i as usize, j as usize);
        }
        let mut passes = 1;
        while !p.current.is_empty() && passes < self.max_passes {
            p.begin();
            let robots = std::mem::take(&mut p.previous);
            for &i in &robots {
                let i = i as usize;
                for &j in &self.partners[self.first[i] as usize..self.first[i + 1] as usize] {
                    resolve_pair(b, p, c, i, j as usize);
                }
            }
            p.previous = robots;
            passes += 1;
        }
        self.passes += passes as u64;
    }

    /// Largest overlap between any two robots now (brute force through the
    /// cell list), for checks.
    pub fn max_overlap(&self) -> f64 {
        let mut worst: f64 = 0.0;
        CellList::pairs_within(&self.bodies.pos, self.diameter, |_, _, r| worst = worst.max(self.diameter - r));
        worst
    }
}
