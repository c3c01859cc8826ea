//! Motor duty cycles as motion: a robot's calibration values and the
//! monotone model that turns `set_motors(left, right)` into a [`Motion`].
//!
//! A Kilobot's vibration motors move it only above a stall duty, and its
//! EEPROM holds the duties that make it go straight (`kilo_straight_left`,
//! `kilo_straight_right`) or pivot (`kilo_turn_left`, `kilo_turn_right`) at
//! its nominal speed. The model:
//!
//! - a motor at duty `d` pushes `(d - STALL) / (c - STALL)` relative to a
//!   calibrated duty `c`, 0 at or below [`STALL`], at most [`MAX_PUSH`];
//! - both motors pushing: forward at the smaller push (relative to the
//!   straight calibrations) times the robot's straight step, and the
//!   difference of the pushes as a turn towards the weaker side (a curve), in
//!   units of the robot's pivot turn;
//! - one motor pushing: a pivot turn at its push relative to its turn
//!   calibration (the left motor alone turns left, counter-clockwise, as
//!   kilolib's `set_motors(kilo_turn_left, 0)`);
//! - none: stopped.
//!
//! At exactly the calibrated duties the motion is the plain
//! [`Motion::Straight`], [`Motion::Left`] or [`Motion::Right`], otherwise a
//! [`Motion::Drive`] (forward up to 2.0 steps, turn up to 1.27 pivot turns,
//! in hundredths).

use kilobee_kilobots::controller::Motion;
use rand::RngExt;

/// The duty at and below which a motor does not move the robot.
pub const STALL: u8 = 30;

/// The largest push of one motor, relative to its calibrated duty.
pub const MAX_PUSH: f64 = 2.0;

/// The range each calibration value is drawn from, uniformly: mean 70,
/// standard deviation 3.2.
pub const CALIBRATION: std::ops::RangeInclusive<u8> = 65..=75;

/// A robot's calibrated duties, as its EEPROM holds them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Calibration {
    /// `kilo_straight_left`.
    pub straight_left: u8,
    /// `kilo_straight_right`.
    pub straight_right: u8,
    /// `kilo_turn_left`.
    pub turn_left: u8,
    /// `kilo_turn_right`.
    pub turn_right: u8,
}

impl Calibration {
    /// Every value 70.
    pub const NOMINAL: Calibration =
        Calibration { straight_left: 70, straight_right: 70, turn_left: 70, turn_right: 70 };

    /// Four values drawn from `rng`, each uniform in [`CALIBRATION`], in the
    /// order straight left, straight right, turn left, turn right.
    pub fn draw<R: RngExt + ?Sized>(rng: &mut R) -> Self {
        let mut value = || rng.random_range(CALIBRATION);
        Calibration { straight_left: value(), straight_right: value(), turn_left: value(), turn_right: value() }
    }

    /// The four values in one word, straight left in the low byte (as
    /// `kilobee_boot` in `c/host.c` takes them).
    pub fn packed(&self) -> u32 {
        u32::from_le_bytes([self.straight_left, self.straight_right, self.turn_left, self.turn_right])
    }

    /// The motion of duties `left` and `right` (see the module's model).
    ///
    /// # Complexity
    ///
    /// O(1), a few floating-point operations; called only when the duties
    /// change.
    pub fn motion(&self, left: u8, right: u8) -> Motion {
        if (left, right) == (self.straight_left, self.straight_right) {
            return Motion::Straight;
        }
        if right <= STALL {
            if left == self.turn_left {
                return Motion::Left;
            }
            if left <= STALL {
                return Motion::Stop;
            }
            return drive(0.0, push(left, self.turn_left));
        }
        if left <= STALL {
            if right == self.turn_right {
                return Motion::Right;
            }
            return drive(0.0, -push(right, self.turn_right));
        }
        let (l, r) = (push(left, self.straight_left), push(right, self.straight_right));
        drive(l.min(r), l - r)
    }
}

/// A motor's push at `duty` relative to its calibrated duty.
fn push(duty: u8, calibrated: u8) -> f64 {
    if duty <= STALL {
        return 0.0;
    }
    let span = f64::from(calibrated.max(STALL + 1) - STALL);
    (f64::from(duty - STALL) / span).min(MAX_PUSH)
}

/// `forward` straight steps and `turn` pivot turns, in hundredths; the plain
/// motions where the rounding lands on them.
fn drive(forward: f64, turn: f64) -> Motion {
    let forward = (forward * 100.0).round() as u8;
    let turn = (turn * 100.0).round().clamp(-127.0, 127.0) as i8;
    match (forward, turn) {
        (0, 0) => Motion::Stop,
        (100, 0) => Motion::Straight,
        (0, 100) => Motion::Left,
        (0, -100) => Motion::Right,
        (forward, turn) => Motion::Drive { forward, turn },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const C: Calibration = Calibration { straight_left: 72, straight_right: 68, turn_left: 66, turn_right: 74 };

    #[test]
    fn the_calibrated_duties_are_the_plain_motions() {
        assert_eq!(C.motion(72, 68), Motion::Straight);
        assert_eq!(C.motion(66, 0), Motion::Left);
        assert_eq!(C.motion(0, 74), Motion::Right);
        assert_eq!(C.motion(0, 0), Motion::Stop);
        // Another robot's calibration is not this one's straight.
        assert!(matches!(C.motion(70, 70), Motion::Drive { .. }));
    }

    #[test]
    fn below_the_stall_duty_a_motor_does_nothing() {
        assert_eq!(C.motion(STALL, STALL), Motion::Stop);
        assert_eq!(C.motion(20, 10), Motion::Stop);
        // A stalled right motor leaves the left one's pivot.
        assert_eq!(C.motion(66, STALL), Motion::Left);
    }

    #[test]
    fn more_duty_moves_faster_up_to_the_cap() {
        // (100 - 30) / (72 - 30) = 1.667 and (90 - 30) / (68 - 30) = 1.579.
        assert_eq!(C.motion(100, 90), Motion::Drive { forward: 158, turn: 9 });
        assert_eq!(C.motion(255, 255), Motion::Drive { forward: 200, turn: 0 });
        // Slower than calibrated, still straight on.
        assert_eq!(C.motion(51, 49), Motion::Drive { forward: 50, turn: 0 });
        // Turns: (99 - 30) / (66 - 30) = 1.92 capped at 1.27 pivot turns.
        assert_eq!(C.motion(48, 0), Motion::Drive { forward: 0, turn: 50 });
        assert_eq!(C.motion(0, 52), Motion::Drive { forward: 0, turn: -50 });
        assert_eq!(C.motion(99, 0), Motion::Drive { forward: 0, turn: 127 });
        // A stronger left motor curves left, as the left motor alone turns left.
        let Motion::Drive { forward, turn } = C.motion(90, 60) else { panic!() };
        assert!(forward == 79 && turn > 0, "{forward} {turn}");
    }

    #[test]
    fn the_model_is_monotone_in_each_duty() {
        let forward = |m: Motion| match m {
            Motion::Stop | Motion::Left | Motion::Right => 0,
            Motion::Straight => 100,
            Motion::Drive { forward, .. } => forward,
        };
        for right in (40..=255).step_by(5) {
            let mut last = 0;
            for left in 0..=255u8 {
                let f = forward(C.motion(left, right));
                assert!(f >= last, "({left}, {right})");
                last = f;
            }
        }
    }

    #[test]
    fn drawn_calibrations_stay_in_range_and_pack_in_order() {
        let mut rng = kilobee_random::stream::rng(1, 0, 7);
        for _ in 0..100 {
            let c = Calibration::draw(&mut rng);
            for v in c.packed().to_le_bytes() {
                assert!(CALIBRATION.contains(&v));
            }
        }
        assert_eq!(C.packed(), u32::from_le_bytes([72, 68, 66, 74]));
    }
}
