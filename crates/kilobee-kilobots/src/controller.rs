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
    /// Counter-clockwise: the right motor on, pivoting on the left rear leg.
    Left,
    /// Clockwise: the left motor on, pivoting on the right rear leg.
    Right,
}

/// LED colour: one type, with its names and the colour of a decision state,
/// for the emulator, the files and the video counting ([`kilobee_format::led`]).
pub use kilobee_format::Led;

/// A Kilobot message: at most 9 payload bytes, like kilolib's `message_t`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Message {
    /// The payload (kilolib's `message_t.data`; its `type` and `crc` are not
    /// modelled: every message arrives intact or not at all).
    pub data: [u8; 9],
}

/// The robot as its program sees it.
pub struct Kilo<'a> {
    pub(crate) uid: u32,
    pub(crate) ticks: u64,
    pub(crate) rng: &'a mut StreamRng,
    pub(crate) motion: &'a mut Motion,
    pub(crate) led: &'a mut Led,
}

impl Kilo<'_> {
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

    /// A message arrived, with the estimated distance to its sender in cm.
    fn message_rx(&mut self, kilo: &mut Kilo, message: &Message, distance: f64);

    /// The state a camera would count for this robot (0 = uncommitted, j =
    /// site j), for the per-window fractions.
    fn observed_state(&self) -> u8;
}
