//! Kinematics: straight motion and pivoting on a rear leg, one complex
//! multiply-add per robot and loop on its heading (no trigonometry, no branch
//! on the motion), with each robot's move cached until its controller changes
//! the motion.

use crate::bodies::Bodies;
use crate::collision::Anchors;
use crate::controller::Motion;

/// One loop of a robot's motion as complex numbers acting on its heading
/// `h`: the centre moves by `(kx + i ky) h` and the heading becomes
/// `(c + i s) h`. Straight: `k` is the step and the rotation 1; stopped: `k`
/// is 0. A right turn is the complex conjugate of the left one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Move {
    /// Centre displacement along the heading, cm per loop.
    pub kx: f64,
    /// Centre displacement to the left of the heading, cm per loop.
    pub ky: f64,
    /// Cosine of the heading's rotation per loop.
    pub c: f64,
    /// Sine of the heading's rotation per loop (> 0 turns left).
    pub s: f64,
}

impl Move {
    pub(crate) const STOP: Move = Move { kx: 0.0, ky: 0.0, c: 1.0, s: 0.0 };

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

/// The kinematics' cache: the motion last applied to each robot (by slot)
/// and its move, recomputed only when the controller changes the motion.
#[derive(Debug, Clone)]
pub struct Kinematics {
    applied: Vec<Motion>,
    moves: Vec<Move>,
}

impl Kinematics {
    /// The cache of `n` stopped robots.
    pub fn new(n: usize) -> Self {
        Kinematics { applied: vec![Motion::Stop; n], moves: vec![Move::STOP; n] }
    }

    /// Follows a storage reorder: `order[k]` is the old slot of new slot `k`.
    pub fn permute(&mut self, order: &[u32]) {
        self.applied = crate::bodies::permuted(&self.applied, order);
        self.moves = crate::bodies::permuted(&self.moves, order);
    }

    /// Moves every robot of `b` by its motion for one loop and keeps it inside
    /// the wall radius `wall`; returns whether a robot went far enough from
    /// its anchor to make the contact lists stale.
    ///
    /// Every robot goes through the same arithmetic, stopped or not (its
    /// move is then exactly zero): no branch on the motion to mispredict in a
    /// mixed swarm.
    ///
    /// # Complexity
    ///
    /// O(N).
    pub(crate) fn apply(&mut self, b: &mut Bodies, wall: f64, anchors: &Anchors) -> bool {
        let mut stale = false;
        let n = b.pos.len();
        // Equal lengths, stated once, spare the bounds checks in the loop.
        assert!(b.head.len() == n && b.step.len() == n && b.turn.len() == n && anchors.len() == n);
        assert!(b.motion.len() == n && self.applied.len() == n && self.moves.len() == n);
        for i in 0..n {
            let motion = b.motion[i];
            if motion != self.applied[i] {
                self.applied[i] = motion;
                self.moves[i] = match motion {
                    Motion::Stop => Move::STOP,
                    Motion::Straight => Move::straight(b.step[i]),
                    Motion::Left => b.turn[i],
                    Motion::Right => b.turn[i].mirrored(),
                };
            }
            let m = self.moves[i];
            let [hx, hy] = b.head[i];
            b.pos[i][0] += m.kx * hx - m.ky * hy;
            b.pos[i][1] += m.kx * hy + m.ky * hx;
            b.head[i] = [m.c * hx - m.s * hy, m.s * hx + m.c * hy];
            b.confine(i, wall);
            stale |= anchors.far(i, b.pos[i]);
        }
        stale
    }
}
