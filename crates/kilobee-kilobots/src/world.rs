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
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Heading as a unit vector `(cos, sin)`.
    pub hx: Vec<f64>,
    pub hy: Vec<f64>,
    /// Forward step per loop, cm.
    pub step: Vec<f64>,
    /// Per-loop rotation of a turning robot, `(cos, sin)` of its angle.
    pub turn: Vec<(f64, f64)>,
    pub motion: Vec<Motion>,
    /// Positions at the last rebuild of the neighbour lists.
    anchor_x: Vec<f64>,
    anchor_y: Vec<f64>,
    /// Squared distance from the anchor beyond which the lists are stale.
    anchor_limit: f64,
    /// Some robot went beyond it since the last rebuild.
    stale: bool,
}

impl Bodies {
    /// Projects robot `i` back inside the wall radius `w`; returns the correction.
    #[inline]
    fn confine(&mut self, i: usize, w: f64) -> f64 {
        let r2 = self.x[i] * self.x[i] + self.y[i] * self.y[i];
        if r2 <= w * w {
            return 0.0;
        }
        let r = r2.sqrt();
        self.x[i] *= w / r;
        self.y[i] *= w / r;
        r - w
    }

    /// Records that robot `i` moved: checks it against its anchor.
    #[inline]
    fn moved(&mut self, i: usize) {
        let (dx, dy) = (self.x[i] - self.anchor_x[i], self.y[i] - self.anchor_y[i]);
        self.stale |= dx * dx + dy * dy > self.anchor_limit;
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    pub fn position(&self, i: usize) -> Point {
        [self.x[i], self.y[i]]
    }

    pub fn positions(&self) -> Vec<Point> {
        (0..self.len()).map(|i| self.position(i)).collect()
    }

    /// Heading in radians, in (-pi, pi].
    pub fn heading(&self, i: usize) -> f64 {
        self.hy[i].atan2(self.hx[i])
    }
}

/// Scratch of the contact relaxation: which robots moved in which pass, and
/// how far each was pushed since the last full pass.
#[derive(Debug, Clone, Default)]
struct Relaxation {
    near: Vec<(u32, u32)>,
    /// The pass in which each robot was last pushed.
    stamp: Vec<u32>,
    pass: u32,
    /// Push distance accumulated since the last full pass, and who has some.
    acc: Vec<f64>,
    touched: Vec<u32>,
    acc_max: f64,
}

impl Relaxation {
    fn push(&mut self, i: usize, by: f64) {
        if self.acc[i] == 0.0 {
            self.touched.push(i as u32);
        }
        self.acc[i] += by;
        self.acc_max = self.acc_max.max(self.acc[i]);
        self.stamp[i] = self.pass;
    }

    fn reset_acc(&mut self) {
        for &i in &self.touched {
            self.acc[i as usize] = 0.0;
        }
        self.touched.clear();
        self.acc_max = 0.0;
    }
}

/// One Gauss–Seidel pass: separates pairs that overlap by more than `slack`
/// (half each along the line of centres, the wall pushing back at once).
/// A full pass scans `pairs` and collects those within `margin` of contact
/// into the relaxation's near list; a partial pass scans only near pairs with
/// a robot pushed in the previous pass. Returns whether anything moved.
fn relax(
    b: &mut Bodies,
    r: &mut Relaxation,
    pairs: &[(u32, u32)],
    full: bool,
    d: f64,
    wall: f64,
    slack: f64,
    margin: f64,
) -> bool {
    // Overlap <= slack  <=>  r^2 >= (d - slack)^2: no square root for pairs
    // resting in contact.
    let inner2 = (d - slack) * (d - slack);
    let reach2 = (d + margin) * (d + margin);
    let previous = r.pass;
    r.pass = r.pass.wrapping_add(1);
    let mut moved = false;
    let taken = if full { Vec::new() } else { std::mem::take(&mut r.near) };
    if full {
        r.near.clear();
    }
    let list: &[(u32, u32)] = if full { pairs } else { &taken };
    for &(i, j) in list {
        let (iu, ju) = (i as usize, j as usize);
        if !full && r.stamp[iu] != previous && r.stamp[ju] != previous {
            continue;
        }
        let dx = b.x[ju] - b.x[iu];
        let dy = b.y[ju] - b.y[iu];
        let r2 = dx * dx + dy * dy;
        if full && r2 < reach2 {
            r.near.push((i, j));
        }
        if r2 >= inner2 {
            continue;
        }
        let dist = r2.sqrt();
        let overlap = d - dist;
        // Coincident centres: separate along x.
        let (ux, uy) = if dist > 1e-12 { (dx / dist, dy / dist) } else { (1.0, 0.0) };
        let half = 0.5 * overlap;
        b.x[iu] -= half * ux;
        b.y[iu] -= half * uy;
        b.x[ju] += half * ux;
        b.y[ju] += half * uy;
        let back_i = b.confine(iu, wall);
        let back_j = b.confine(ju, wall);
        b.moved(iu);
        b.moved(ju);
        r.push(iu, half + back_i);
        r.push(ju, half + back_j);
        moved = true;
    }
    if !full {
        r.near = taken;
    }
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
    max_step: f64,
    rebuilds: u64,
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
            x: positions.iter().map(|p| p[0]).collect(),
            y: positions.iter().map(|p| p[1]).collect(),
            hx: headings.iter().map(|h| h.cos()).collect(),
            hy: headings.iter().map(|h| h.sin()).collect(),
            step: speed.iter().map(|v| v * dt).collect(),
            turn: turn_rate.iter().map(|w| ((w * dt).cos(), (w * dt).sin())).collect(),
            motion: vec![Motion::Stop; n],
            anchor_x: Vec::new(),
            anchor_y: Vec::new(),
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
            diameter: diameter,
            pivot: params.robot.pivot,
            tolerance: params.collision.tolerance,
            max_passes: params.collision.max_passes,
            skin: params.collision.skin,
            ir_range: params.ir.range,
            pairs: Vec::new(),
            relaxation: Relaxation::default(),
            ir: CellList::new(&[], 1.0),
            max_step,
            rebuilds: 0,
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
        let pts = self.bodies.positions();
        self.pairs.clear();
        let pairs = &mut self.pairs;
        CellList::pairs_within(&pts, self.diameter + self.skin, |i, j, _| pairs.push((i as u32, j as u32)));
        self.ir = CellList::new(&pts, self.ir_range + self.skin);
        // Renormalise headings against slow rounding drift of the rotations.
        for (hx, hy) in self.bodies.hx.iter_mut().zip(self.bodies.hy.iter_mut()) {
            let norm = hx.hypot(*hy);
            *hx /= norm;
            *hy /= norm;
        }
        self.bodies.anchor_x.clone_from(&self.bodies.x);
        self.bodies.anchor_y.clone_from(&self.bodies.y);
        self.bodies.stale = false;
        self.rebuilds += 1;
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
        for i in 0..b.x.len() {
            let (hx, hy) = (b.hx[i], b.hy[i]);
            match b.motion[i] {
                Motion::Stop => {}
                Motion::Straight => {
                    b.x[i] += b.step[i] * hx;
                    b.y[i] += b.step[i] * hy;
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
                    b.x[i] += ox + (c * rx - s * ry);
                    b.y[i] += oy + (s * rx + c * ry);
                    b.hx[i] = c * hx - s * hy;
                    b.hy[i] = s * hx + c * hy;
                    b.confine(i, wall);
                    b.moved(i);
                }
            }
        }
    }

    /// Relaxation: push pairs overlapping by more than half the tolerance apart
    /// until a pass moves nothing; that pass proves every listed pair is within
    /// half the tolerance. Pairs farther than a margin (4 x tolerance) from
    /// contact are skipped until some robot has been pushed half the margin
    /// since the last full pass. Returns the largest accumulated push.
    fn resolve_contacts(&mut self) -> f64 {
        let margin = 4.0 * self.tolerance;
        let slack = 0.5 * self.tolerance;
        let n = self.bodies.len();
        let mut r = std::mem::take(&mut self.relaxation);
        if r.stamp.len() != n {
            r.stamp = vec![u32::MAX; n];
            r.acc = vec![0.0; n];
        }
        let mut pushed = 0.0f64;
        let mut full = true;
        for pass in 0..self.max_passes {
            if full {
                pushed = pushed.max(r.acc_max);
                r.reset_acc();
            }
            let moved = relax(&mut self.bodies, &mut r, &self.pairs, full, self.diameter, self.wall, slack, margin);
            if !moved {
                self.passes += pass as u64 + 1;
                break;
            }
            full = r.acc_max > 0.5 * (margin - slack);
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
        CellList::pairs_within(&self.bodies.positions(), self.diameter, |_, _, r| worst = worst.max(self.diameter - r));
        worst
    }
}
