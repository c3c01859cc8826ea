//! The physical world: robot bodies in a walled circular arena (data), and the
//! physics pipeline that moves them and resolves contacts (algorithms).
//!
//! Headings are kept as unit vectors and turned by a per-robot rotation, so a
//! loop needs no trigonometry. Contacts use neighbour lists cached with a skin
//! (Verlet lists): pairs closer than `d + skin` are listed once, and the lists
//! are rebuilt only after robots may have moved `skin / 2` in total.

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
    /// Per-loop rotation of a turning robot, `(cos, sin)` of its angle.
    pub turn: Vec<(f64, f64)>,
    pub motion: Vec<Motion>,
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
    /// Projects robot `i` back inside the wall radius `w`; returns the correction.
    #[inline]
    fn confine(&mut self, i: usize, w: f64) -> f64 {
        let r2 = self.pos[i][0] * self.pos[i][0] + self.pos[i][1] * self.pos[i][1];
        if r2 <= w * w {
            return 0.0;
        }
        let r = r2.sqrt();
        self.pos[i][0] *= w / r;
        self.pos[i][1] *= w / r;
        r - w
    }

    /// Records that robot `i` moved: checks it against its anchor.
    #[inline]
    fn moved(&mut self, i: usize) {
        let (dx, dy) = (self.pos[i][0] - self.anchor[i][0], self.pos[i][1] - self.anchor[i][1]);
        self.stale |= dx * dx + dy * dy > self.anchor_limit;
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

/// Scratch of the contact relaxation: the pairs near contact with a linked
/// list of them per robot, who was pushed in which pass, and how far each robot
/// was pushed since the last full pass.
#[derive(Debug, Clone, Default)]
struct Relaxation {
    /// Pairs within the margin of contact at the last full pass.
    near: Vec<(u32, u32)>,
    /// Per robot, the first entry of its near pairs (valid when `head_epoch`
    /// matches `epoch`); entry `e` is pair `e / 2`, and `next[e]` the robot's
    /// following entry.
    head: Vec<u32>,
    head_epoch: Vec<u32>,
    next: Vec<u32>,
    epoch: u32,
    /// The pass in which each robot was last pushed.
    stamp: Vec<u32>,
    pass: u32,
    /// Robots pushed in the previous and the current pass.
    previous: Vec<u32>,
    current: Vec<u32>,
    /// Push distance accumulated since the last full pass, and who has some.
    acc: Vec<f64>,
    touched: Vec<u32>,
    acc_max: f64,
}

impl Relaxation {
    fn resize(&mut self, n: usize) {
        if self.stamp.len() != n {
            self.stamp = vec![NONE; n];
            self.head = vec![NONE; n];
            self.head_epoch = vec![NONE; n];
            self.acc = vec![0.0; n];
        }
    }

    fn push(&mut self, i: usize, by: f64) {
        if self.acc[i] == 0.0 {
            self.touched.push(i as u32);
        }
        self.acc[i] += by;
        self.acc_max = self.acc_max.max(self.acc[i]);
        if self.stamp[i] != self.pass {
            self.stamp[i] = self.pass;
            self.current.push(i as u32);
        }
    }

    fn reset_acc(&mut self) {
        for &i in &self.touched {
            self.acc[i as usize] = 0.0;
        }
        self.touched.clear();
        self.acc_max = 0.0;
    }

    fn link(&mut self, robot: u32, entry: u32) {
        let r = robot as usize;
        let first = if self.head_epoch[r] == self.epoch { self.head[r] } else { NONE };
        self.head[r] = entry;
        self.head_epoch[r] = self.epoch;
        self.next.push(first);
    }

    fn begin_pass(&mut self) {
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
    d: f64,
    wall: f64,
    /// Pairs overlapping by at most this are left alone.
    slack: f64,
    /// Pairs within this of contact are near.
    margin: f64,
}

/// Separates `(i, j)` if they overlap by more than the slack (half each along
/// the line of centres, the wall pushing back at once); returns whether it did.
#[inline(always)]
fn resolve_pair(b: &mut Bodies, r: &mut Relaxation, c: Contact, ij: (usize, usize), sep: (f64, f64, f64)) -> bool {
    // Overlap <= slack  <=>  r^2 >= (d - slack)^2: no square root for pairs
    // resting in contact.
    if sep.0 >= (c.d - c.slack) * (c.d - c.slack) {
        return false;
    }
    push_apart(b, r, c, ij, sep);
    true
}

#[inline(never)]
fn push_apart(b: &mut Bodies, r: &mut Relaxation, c: Contact, (i, j): (usize, usize), (r2, dx, dy): (f64, f64, f64)) {
    let dist = r2.sqrt();
    let half = 0.5 * (c.d - dist);
    // Coincident centres: separate along x.
    let (ux, uy) = if dist > 1e-12 { (dx / dist, dy / dist) } else { (1.0, 0.0) };
    b.pos[i][0] -= half * ux;
    b.pos[i][1] -= half * uy;
    b.pos[j][0] += half * ux;
    b.pos[j][1] += half * uy;
    let back_i = b.confine(i, c.wall);
    let back_j = b.confine(j, c.wall);
    b.moved(i);
    b.moved(j);
    r.push(i, half + back_i);
    r.push(j, half + back_j);
}

#[inline]
fn separation(b: &Bodies, i: usize, j: usize) -> (f64, f64, f64) {
    let dx = b.pos[j][0] - b.pos[i][0];
    let dy = b.pos[j][1] - b.pos[i][1];
    (dx * dx + dy * dy, dx, dy)
}

/// A full Gauss–Seidel pass over every cached pair; collects the near pairs
/// and their per-robot lists. Returns whether anything moved.
fn relax_full(b: &mut Bodies, r: &mut Relaxation, pairs: &[(u32, u32)], c: Contact) -> bool {
    r.begin_pass();
    r.near.clear();
    r.next.clear();
    r.epoch = r.epoch.wrapping_add(1);
    let reach2 = (c.d + c.margin) * (c.d + c.margin);
    let mut moved = false;
    for &(i, j) in pairs {
        let (r2, dx, dy) = separation(b, i as usize, j as usize);
        if r2 >= reach2 {
            continue;
        }
        r.near.push((i, j));
        moved |= resolve_pair(b, r, c, (i as usize, j as usize), (r2, dx, dy));
    }
    // Per-robot lists only when partial passes will follow.
    if moved {
        for e in 0..r.near.len() {
            let (i, j) = r.near[e];
            r.link(i, 2 * e as u32);
            r.link(j, 2 * e as u32 + 1);
        }
    }
    moved
}

/// A partial pass: the near pairs of robots pushed in the previous pass.
fn relax_partial(b: &mut Bodies, r: &mut Relaxation, c: Contact) -> bool {
    r.begin_pass();
    let mut moved = false;
    let robots = std::mem::take(&mut r.previous);
    for &robot in &robots {
        let rb = robot as usize;
        let mut e = if r.head_epoch[rb] == r.epoch { r.head[rb] } else { NONE };
        while e != NONE {
            let (i, j) = r.near[(e / 2) as usize];
            let sep = separation(b, i as usize, j as usize);
            moved |= resolve_pair(b, r, c, (i as usize, j as usize), sep);
            e = r.next[e as usize];
        }
    }
    r.previous = robots;
    moved
}

/// The physics of one swarm: arena, bodies, cached neighbour lists.
#[derive(Debug, Clone)]
pub struct World {
    pub bodies: Bodies,
    /// Radius within which centres stay: arena radius minus half a diameter.
    pub wall: f64,
    pub diameter: f64,
    pivot: [f64; 2],
    tolerance: f64,
    max_passes: u32,
    skin: f64,
    /// Extra reach of the IR list beyond contacts.
    ir_range: f64,
    /// Candidate contact pairs (closer than d + skin at the last rebuild).
    pairs: Vec<(u32, u32)>,
    relaxation: Relaxation,
    /// Positions at the last rebuild binned in cells of side range + skin:
    /// the 3 x 3 cells around a sender hold every robot now within range.
    ir: CellList,
    /// The same in cells of side d + skin, for the contact pairs (kept to reuse its memory).
    contact_cells: CellList,
    max_step: f64,
    rebuilds: u64,
    generation: u64,
    passes: u64,
    /// Sum over loops of the largest distance any robot moved: a bound on how
    /// far any robot went, for caches kept outside the world.
    moved: f64,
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
            turn: turn_rate.iter().map(|w| ((w * dt).cos(), (w * dt).sin())).collect(),
            motion: vec![Motion::Stop; n],
            ids: (0..n as u32).collect(),
            anchor: Vec::new(),
            // Rebuild at 0.4 skin rather than 0.5: the next loop's motion and
            // pushes must not carry a pair from outside the lists into contact.
            anchor_limit: (0.4 * params.collision.skin).powi(2),
            stale: true,
        };
        let pivot_radius = params.robot.pivot[0].hypot(params.robot.pivot[1]);
        let max_step = bodies
            .step
            .iter()
            .copied()
            .chain(turn_rate.iter().map(|w| w * dt * pivot_radius.max(1e-9)))
            .fold(0.0, f64::max);
        let mut world = World {
            bodies,
            wall: arena_radius - 0.5 * diameter,
            diameter,
            pivot: params.robot.pivot,
            tolerance: params.collision.tolerance,
            max_passes: params.collision.max_passes,
            skin: params.collision.skin,
            ir_range: params.ir.range,
            pairs: Vec::new(),
            relaxation: Relaxation::default(),
            ir: CellList::new(&[], 1.0),
            contact_cells: CellList::new(&[], 1.0),
            max_step,
            rebuilds: 0,
            generation: 0,
            passes: 0,
            moved: 0.0,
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
        self.pairs.clear();
        let pairs = &mut self.pairs;
        let reach = self.diameter + self.skin;
        self.contact_cells.rebuild(pts, reach);
        self.contact_cells.pairs(pts, reach, |i, j, _| pairs.push((i as u32, j as u32)));
        self.ir.rebuild(pts, self.ir_range + self.skin);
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
        let mut order: Vec<u32> = (0..self.bodies.len() as u32).collect();
        order.sort_by_key(|&k| morton(self.bodies.pos[k as usize], r, 8.0));
        order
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
        b.ids = permuted(&b.ids, order);
        b.stale = true;
        self.relaxation = Relaxation::default();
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
        self.ir.for_each_candidate(i, f);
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
        let pushed = self.resolve_contacts();
        self.moved += self.max_step + pushed;
    }

    /// Bound on the distance any robot has moved since the start (cm).
    pub fn moved(&self) -> f64 {
        self.moved
    }

    fn kinematics(&mut self) {
        let wall = self.wall;
        let b = &mut self.bodies;
        let [px, py] = self.pivot;
        for i in 0..b.pos.len() {
            let (hx, hy) = (b.head[i][0], b.head[i][1]);
            match b.motion[i] {
                Motion::Stop => {}
                Motion::Straight => {
                    b.pos[i][0] += b.step[i] * hx;
                    b.pos[i][1] += b.step[i] * hy;
                    b.confine(i, wall);
                    b.moved(i);
                }
                turn => {
                    // Rotate the centre and the heading about the pivot leg.
                    let (c, s) = b.turn[i];
                    let (s, side) = if turn == Motion::Left { (s, py) } else { (-s, -py) };
                    // Pivot in world coordinates: body x along the heading, y to its left.
                    let ox = px * hx - side * hy;
                    let oy = px * hy + side * hx;
                    let (rx, ry) = (-ox, -oy);
                    b.pos[i][0] += ox + (c * rx - s * ry);
                    b.pos[i][1] += oy + (s * rx + c * ry);
                    b.head[i][0] = c * hx - s * hy;
                    b.head[i][1] = s * hx + c * hy;
                    b.confine(i, wall);
                    b.moved(i);
                }
            }
        }
    }

    /// Relaxation: push pairs overlapping by more than half the tolerance apart
    /// until a pass moves nothing; that pass proves every listed pair is within
    /// half the tolerance. Pairs farther than a margin (20 x tolerance) from
    /// contact are skipped until some robot has been pushed half the margin
    /// since the last full pass. Returns the largest accumulated push.
    fn resolve_contacts(&mut self) -> f64 {
        let c =
            Contact { d: self.diameter, wall: self.wall, slack: 0.5 * self.tolerance, margin: 20.0 * self.tolerance };
        let mut r = std::mem::take(&mut self.relaxation);
        r.resize(self.bodies.len());
        let mut pushed = 0.0f64;
        let mut full = true;
        for pass in 0..self.max_passes {
            let moved = if full {
                pushed = pushed.max(r.acc_max);
                r.reset_acc();
                relax_full(&mut self.bodies, &mut r, &self.pairs, c)
            } else {
                relax_partial(&mut self.bodies, &mut r, c)
            };
            if !moved {
                self.passes += pass as u64 + 1;
                break;
            }
            full = r.acc_max > 0.5 * (c.margin - c.slack);
        }
        pushed = pushed.max(r.acc_max);
        r.reset_acc();
        self.relaxation = r;
        pushed
    }

    /// Largest overlap between any two robots now (brute force through the
    /// cell list), for checks.
    pub fn max_overlap(&self) -> f64 {
        let mut worst: f64 = 0.0;
        CellList::pairs_within(&self.bodies.pos, self.diameter, |_, _, r| worst = worst.max(self.diameter - r));
        worst
    }
}
