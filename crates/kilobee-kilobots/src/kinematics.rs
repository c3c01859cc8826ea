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

    /// [`Motion::Drive`]: `forward` hundredths of `step`, then `turn`
    /// hundredths of the left turn `turn_move` (its angle scaled, about the
    /// same leg `pivot`; mirrored when negative).
    fn drive(step: f64, turn_move: Move, pivot: [f64; 2], forward: u8, turn: i8) -> Self {
        let k = step * f64::from(forward) / 100.0;
        let angle = turn_move.s.atan2(turn_move.c) * f64::from(turn.unsigned_abs()) / 100.0;
        let mut t = Move::left_turn(angle, pivot);
        if turn < 0 {
            t = t.mirrored();
        }
        // Straight along the heading, then the turn about the leg: the
        // displacements add in the heading's frame.
        Move { kx: k + t.kx, ..t }
    }
}

/// The kinematics' cache: the motion last applied to each robot (by slot)
/// and its move, recomputed only when the controller changes the motion.
#[derive(Debug, Clone)]
pub struct Kinematics {
    applied: Vec<Motion>,
    moves: Vec<Move>,
    /// The rear leg robots pivot on (body frame), for [`Motion::Drive`].
    pivot: [f64; 2],
}

impl Kinematics {
    /// The cache of `n` stopped robots that pivot on the leg at `pivot`.
    pub fn new(n: usize, pivot: [f64; 2]) -> Self {
        Kinematics { applied: vec![Motion::Stop; n], moves: vec![Move::STOP; n], pivot }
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
                    Motion::Drive { forward, turn } => Move::drive(b.step[i], b.turn[i], self.pivot, forward, turn),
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

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Move, b: Move) -> bool {
        [a.kx - b.kx, a.ky - b.ky, a.c - b.c, a.s - b.s].iter().all(|d| d.abs() < 1e-12)
    }

    #[test]
    fn drive_at_the_calibrated_values_is_the_plain_motion() {
        let pivot = [-0.8, 1.2];
        let turn = Move::left_turn(0.05, pivot);
        assert!(close(Move::drive(0.1, turn, pivot, 100, 0), Move::straight(0.1)));
        assert!(close(Move::drive(0.1, turn, pivot, 0, 100), turn));
        assert!(close(Move::drive(0.1, turn, pivot, 0, -100), turn.mirrored()));
        assert!(close(Move::drive(0.1, turn, pivot, 0, 0), Move::STOP));
        // Faster forward, and half a turn about the same leg.
        assert!(close(Move::drive(0.1, turn, pivot, 150, 0), Move::straight(0.15)));
        assert!(close(Move::drive(0.1, turn, pivot, 0, 50), Move::left_turn(0.025, pivot)));
        // A curve: the straight part, then the turn.
        let m = Move::drive(0.1, turn, pivot, 100, 20);
        let t = Move::left_turn(0.01, pivot);
        assert!(close(m, Move { kx: 0.1 + t.kx, ..t }));
    }
}
