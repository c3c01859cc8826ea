//! What a robot program sees: its id, the loop counter, its own random stream,
//! its motors and LED, and messages with a distance estimate — never positions
//! (kilolib's `setup`, `loop`, `message_tx`, `message_rx`).

use kilobee_random::stream::StreamRng;

/// The calibrated motor settings of a Kilobot: both motors, one, or none.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Motion {
    /// Both motors off: the robot stands still (the default).
    #[default]
    Stop,
    /// Both motors on: forward at the robot's speed.
    Straight,
    /// Counter-clockwise, pivoting on the left rear leg: kilolib's turn left
    /// (`set_motors(kilo_turn_left, 0)`).
    Left,
    /// Clockwise, pivoting on the right rear leg: kilolib's turn right
    /// (`set_motors(0, kilo_turn_right)`).
    Right,
    /// Motors at duty cycles other than the calibrated ones (a C program's
    /// `set_motors`), already turned into motion by the program's host:
    /// `forward` in hundredths of the robot's straight step per loop (up to
    /// 2.55 steps), `turn` in hundredths of its turn per loop (> 0 counter-clockwise,
    /// pivoting on the left rear leg as [`Motion::Left`]; < 0 its mirror
    /// image). The forward part is applied first, then the turn.
    Drive {
        /// Forward speed, hundredths of the straight step.
        forward: u8,
        /// Turn, hundredths of the pivot turn (> 0 counter-clockwise).
        turn: i8,
    },
}

/// LED colour: one type, with its names and the colour of a decision state,
/// for the emulator, the files and the video counting ([`kilobee_format::led`]).
pub use kilobee_format::Led;

/// A Kilobot message, as kilolib's `message_t`: 9 payload bytes, a type and
/// a checksum. The medium carries all three unchanged; a C program's host
/// drops what the robot's firmware would (a wrong `crc`, a system type).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Message {
    /// The payload (`message_t.data`).
    pub data: [u8; 9],
    /// The type (`message_t.type`): 0 (`NORMAL`) for programs; from 0x80 on
    /// the firmware's system commands.
    pub kind: u8,
    /// The checksum (`message_t.crc`): [`Message::checksum`] of the data and
    /// type for an intact message.
    pub crc: u16,
}

impl Message {
    /// A `NORMAL` message carrying `data`, with its checksum.
    pub fn new(data: [u8; 9]) -> Self {
        let mut m = Message { data, kind: 0, crc: 0 };
        m.crc = m.checksum();
        m
    }

    /// kilolib's `message_crc`: CRC-CCITT (reflected polynomial 0x8408,
    /// initial value 0xffff, as avr-libc's `_crc_ccitt_update`) of the 9
    /// data bytes, then the type.
    pub fn checksum(&self) -> u16 {
        let mut crc: u16 = 0xffff;
        for &byte in self.data.iter().chain([&self.kind]) {
            let mut d = byte ^ (crc & 0xff) as u8;
            d ^= d << 4;
            crc = ((u16::from(d) << 8) | (crc >> 8)) ^ u16::from(d >> 4) ^ (u16::from(d) << 3);
        }
        crc
    }

    /// Whether the checksum matches the data and type.
    pub fn is_intact(&self) -> bool {
        self.crc == self.checksum()
    }
}

/// kilolib's `distance_measurement_t`: the receiver's two ADC readings of
/// a message's leading byte, high and low amplifier gain.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DistanceMeasurement {
    /// Reading at high gain (saturates close by).
    pub high_gain: i16,
    /// Reading at low gain.
    pub low_gain: i16,
}

/// A receiver's distance calibration, kilolib's `kilo_irhigh` and
/// `kilo_irlow`: its high- and low-gain readings at 14 distances 5 mm apart
/// (`estimate_distance` interpolates them).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct IrCalibration {
    /// `kilo_irhigh`.
    pub high: [u16; 14],
    /// `kilo_irlow`.
    pub low: [u16; 14],
}

/// What a receiver gets with a message.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Reception {
    /// The receiver's estimate of the distance to the sender, cm: what
    /// `estimate_distance` gives for [`Reception::measurement`] under the
    /// robot model, the true distance plus noise under the ideal one.
    pub distance: f64,
    /// The raw readings the estimate came from (robot model only).
    pub measurement: Option<DistanceMeasurement>,
}

/// The robot as its program sees it.
pub struct Kilo<'a> {
    pub(crate) uid: u32,
    pub(crate) ticks: u64,
    pub(crate) rng: &'a mut StreamRng,
    pub(crate) motion: &'a mut Motion,
    pub(crate) led: &'a mut Led,
    /// The robot's own 30.5 Hz clock (robot model); under the ideal model
    /// hosts derive `kilo_ticks` from the loop count.
    pub(crate) clock: OwnClock,
    /// The receiver's distance calibration (robot model).
    pub(crate) calibration: Option<&'a IrCalibration>,
    /// Serial output of this loop: (lines, bytes), which lengthen it under
    /// the robot model.
    pub(crate) printed: &'a mut (u32, u32),
}

/// What `Kilo::clock_ticks` reads. The emulator hands the time and the
/// clock's rate rather than the ticks: most programs never ask, and the
/// conversion would cost every loop.
#[derive(Debug, Clone, Copy)]
pub(crate) enum OwnClock {
    /// The ideal model: no clock of its own.
    None,
    /// Given by a host (`Kilo::with_robot`).
    Ticks(u32),
    /// At swarm time `time` of a clock of `ticks_hz` ticks a swarm second.
    At { time: f64, ticks_hz: f64 },
}

impl<'a> Kilo<'a> {
    /// The view of one robot a host hands its program outside an emulator
    /// (a host's own tests): ideal-model clock, no calibration.
    pub fn new(
        uid: u32,
        ticks: u64,
        rng: &'a mut StreamRng,
        motion: &'a mut Motion,
        led: &'a mut Led,
        printed: &'a mut (u32, u32),
    ) -> Self {
        Kilo { uid, ticks, rng, motion, led, clock: OwnClock::None, calibration: None, printed }
    }

    /// This view with the robot model's own clock and calibration.
    pub fn with_robot(mut self, clock_ticks: u32, calibration: &'a IrCalibration) -> Self {
        self.clock = OwnClock::Ticks(clock_ticks);
        self.calibration = Some(calibration);
        self
    }

    /// The robot's id (`kilo_uid`; 32 bits here so that swarms above 65 536
    /// robots keep distinct ids).
    pub fn uid(&self) -> u32 {
        self.uid
    }

    /// Loops since the start, synchronised across robots (`kilo_ticks`, kept
    /// aligned by the beacon on real robots).
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// The robot's own random stream.
    pub fn rng(&mut self) -> &mut StreamRng {
        self.rng
    }

    /// Sets the motors for this loop and the following ones, until set again
    /// (`set_motors` with the calibrated values).
    pub fn set_motion(&mut self, motion: Motion) {
        *self.motion = motion;
    }

    /// Sets the LED colour (`set_color`), kept until set again.
    pub fn set_led(&mut self, led: Led) {
        *self.led = led;
    }

    /// `kilo_ticks` on the robot's own clock under the robot model (about
    /// 30.5 a second, 8 MHz / 1024 / 256); `None` under the ideal model.
    pub fn clock_ticks(&self) -> Option<u32> {
        match self.clock {
            OwnClock::None => None,
            OwnClock::Ticks(t) => Some(t),
            OwnClock::At { time, ticks_hz } => Some(crate::robot_model::ticks_at(time, ticks_hz)),
        }
    }

    /// This robot's distance calibration (`kilo_irhigh`, `kilo_irlow`)
    /// under the robot model.
    pub fn calibration(&self) -> Option<&IrCalibration> {
        self.calibration
    }

    /// Notes serial output of this loop: `lines` lines of `bytes` bytes in
    /// all (the robot model lengthens the loop by the time they take).
    pub fn printed(&mut self, lines: u32, bytes: u32) {
        self.printed.0 += lines;
        self.printed.1 += bytes;
    }
}

/// A robot program. The emulator calls, in its fixed order, `setup` once, then
/// every loop `tick`; after motion, `message_tx` when the robot's broadcast
/// timer fires and `message_rx` for every message received.
pub trait Controller: Send {
    /// Called once, before the first loop (kilolib's `setup`).
    fn setup(&mut self, kilo: &mut Kilo);

    /// One pass of the controller loop.
    fn tick(&mut self, kilo: &mut Kilo);

    /// The message to broadcast now, if any.
    fn message_tx(&mut self, kilo: &mut Kilo) -> Option<Message>;

    /// A message arrived, with the receiver's distance estimate.
    fn message_rx(&mut self, kilo: &mut Kilo, message: &Message, reception: &Reception);

    /// The state a camera would count for this robot (0 = uncommitted, j =
    /// site j), for the per-window fractions.
    fn observed_state(&self) -> u8;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// CRC-CCITT bit by bit (reflected polynomial 0x8408).
    fn reference(bytes: &[u8]) -> u16 {
        let mut crc: u16 = 0xffff;
        for &b in bytes {
            crc ^= u16::from(b);
            for _ in 0..8 {
                crc = if crc & 1 == 1 { (crc >> 1) ^ 0x8408 } else { crc >> 1 };
            }
        }
        crc
    }

    #[test]
    fn the_checksum_is_kilolibs_crc_of_data_and_type() {
        let mut m = Message::new([1, 2, 3, 4, 5, 6, 7, 8, 9]);
        assert_eq!(m.crc, reference(&[1, 2, 3, 4, 5, 6, 7, 8, 9, 0]));
        assert!(m.is_intact());
        m.kind = 0x80;
        assert!(!m.is_intact());
        assert_eq!(m.checksum(), reference(&[1, 2, 3, 4, 5, 6, 7, 8, 9, 0x80]));
        assert_eq!(Message::new([0; 9]).crc, reference(&[0; 10]));
    }
}
