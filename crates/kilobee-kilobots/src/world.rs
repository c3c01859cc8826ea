//! The physical world: robot bodies in a walled circular arena (data), and the
//! physics pipeline that moves them and resolves contacts (algorithms).
//!
//! Headings are kept as unit vectors and turned by a per-robot rotation, so a
//! loop needs no trigonometry. Contacts use neighbour lists cached with a skin
//! (Verlet lists): pairs closer than `d + skin` are listed once, and the lists
//! are rebuilt only after robots may have moved `skin / 2` in total.

use kilobee_space::{CellList, Csr, Point};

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
}

impl Bodies {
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
    /// Candidate IR neighbours (closer than range + skin at the last rebuild).
    ir: Csr,
    /// Largest distance any robot may have moved since the last rebuild.
    drift: f64,
    max_step: f64,
    rebuilds: u64,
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
            ir: Csr::from_edges(n, &[]),
            drift: f64::INFINITY,
            max_step,
            rebuilds: 0,
            moved: 0.0,
        };
        world.refresh_lists();
        world
    }

    /// Rebuilds the neighbour lists when robots may have moved half the skin.
    fn refresh_lists(&mut self) {
        if 2.0 * self.drift <= self.skin {
            return;
        }
        let pts = self.bodies.positions();
        self.pairs.clear();
        let reach = self.diameter + self.skin;
        let ir_reach = self.ir_range + self.skin;
        let mut ir_edges = Vec::new();
        let pairs = &mut self.pairs;
        CellList::pairs_within(&pts, reach.max(ir_reach), |i, j, d| {
            if d < reach {
                pairs.push((i as u32, j as u32));
            }
            if d < ir_reach {
                ir_edges.push((i as u32, j as u32));
            }
        });
        self.ir = Csr::from_edges(pts.len(), &ir_edges);
        // Renormalise headings against slow rounding drift of the rotations.
        for (hx, hy) in self.bodies.hx.iter_mut().zip(self.bodies.hy.iter_mut()) {
            let norm = hx.hypot(*hy);
            *hx /= norm;
            *hy /= norm;
        }
        self.drift = 0.0;
        self.rebuilds += 1;
    }

    /// Times the neighbour lists were rebuilt.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// Robots that may be within IR range of `i` (check the distance).
    pub fn ir_candidates(&self, i: usize) -> &[u32] {
        self.ir.neighbours(i)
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
        self.drift += self.max_step + pushed;
        self.moved += self.max_step + pushed;
    }

    /// Bound on the distance any robot has moved since the start (cm).
    pub fn moved(&self) -> f64 {
        self.moved
    }

    fn kinematics(&mut self) {
        let b = &mut self.bodies;
        let [px, py] = self.pivot;
        for i in 0..b.x.len() {
            let (hx, hy) = (b.hx[i], b.hy[i]);
            match b.motion[i] {
                Motion::Stop => {}
                Motion::Straight => {
                    b.x[i] += b.step[i] * hx;
                    b.y[i] += b.step[i] * hy;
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
                }
            }
        }
    }

    /// Relaxation: push overlapping pairs apart (half each along the line of
    /// centres) and robots back inside the wall, until no overlap exceeds the
    /// tolerance. Returns the largest distance a robot was pushed.
    fn resolve_contacts(&mut self) -> f64 {
        let d = self.diameter;
        let d2 = d * d;
        let mut pushed_total = 0.0;
        for pass in 0..self.max_passes {
            let mut worst: f64 = 0.0;
            let mut pushed: f64 = 0.0;
            let b = &mut self.bodies;
            for &(i, j) in &self.pairs {
                let (i, j) = (i as usize, j as usize);
                let dx = b.x[j] - b.x[i];
                let dy = b.y[j] - b.y[i];
                let r2 = dx * dx + dy * dy;
                if r2 >= d2 {
                    continue;
                }
                let r = r2.sqrt();
                let overlap = d - r;
                worst = worst.max(overlap);
                // Coincident centres: separate along x.
                let (ux, uy) = if r > 1e-12 { (dx / r, dy / r) } else { (1.0, 0.0) };
                let half = 0.5 * overlap;
                b.x[i] -= half * ux;
                b.y[i] -= half * uy;
                b.x[j] += half * ux;
                b.y[j] += half * uy;
                pushed = pushed.max(half);
            }
            pushed = pushed.max(self.enforce_wall());
            pushed_total += pushed;
            let _ = pass;
            if worst <= self.tolerance {
                break;
            }
        }
        pushed_total
    }

    /// Projects centres back to the wall radius; returns the largest correction.
    fn enforce_wall(&mut self) -> f64 {
        let w = self.wall;
        let w2 = w * w;
        let b = &mut self.bodies;
        let mut worst: f64 = 0.0;
        for i in 0..b.x.len() {
            let r2 = b.x[i] * b.x[i] + b.y[i] * b.y[i];
            if r2 > w2 {
                let r = r2.sqrt();
                worst = worst.max(r - w);
                b.x[i] *= w / r;
                b.y[i] *= w / r;
            }
        }
        worst
    }

    /// Largest overlap between any two robots now (brute force through the
    /// cell list), for checks.
    pub fn max_overlap(&self) -> f64 {
        let mut worst: f64 = 0.0;
        CellList::pairs_within(&self.bodies.positions(), self.diameter, |_, _, r| worst = worst.max(self.diameter - r));
        worst
    }
}
