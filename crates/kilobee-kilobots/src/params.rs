//! Parameters of the emulator, in the units of the scenario file (cm, seconds,
//! degrees) with their defaults (docs/parameters.md), and their conversion to
//! controller loops.

use kilobee_model::ParamError;
use serde::{Deserialize, Serialize};

/// The robot body and its motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotParams {
    /// Controller loop duration in seconds. Default 0.0103 (800 loops = 8.24 s).
    pub loop_s: f64,
    /// Forward speed, cm/s. Default 0.9.
    pub speed: f64,
    /// Relative standard deviation of each robot's speed factor (drawn once,
    /// clamped to [0.5, 1.5]). Default 0.1; 0 makes all robots equal.
    pub speed_spread: f64,
    /// Turning rate while pivoting, degrees/s. Default 45.
    pub turn_rate: f64,
    /// Relative standard deviation of each robot's turning rate. Default 0.1.
    pub turn_spread: f64,
    /// The rear leg a robot pivots on, cm in its body frame (x forward, y to
    /// the left of the turn); mirrored for the other turn. Default [-0.8, 1.2]:
    /// the centre swings on a circle of radius 1.44 cm. [0, 0] turns on the spot.
    pub pivot: [f64; 2],
    /// `ir.model = "robot"` only: relative standard deviation of each
    /// robot's clock rate (drawn once, clamped to [0.9, 1.1]); its loop, its
    /// broadcast timer and its `kilo_ticks` all run on it. Default 0.01 (an
    /// ATmega328P's RC oscillator after calibration).
    pub clock_spread: f64,
    /// `ir.model = "robot"` only: the serial port's rate, bits/s (10 bits
    /// a byte); what a program prints in a loop lengthens that loop. Default
    /// 38400 (kilolib's `debug.h`). 0 makes printing free.
    pub serial_baud: f64,
}

impl Default for RobotParams {
    fn default() -> Self {
        RobotParams {
            loop_s: 0.0103,
            speed: 0.9,
            speed_spread: 0.1,
            turn_rate: 45.0,
            turn_spread: 0.1,
            pivot: [-0.8, 1.2],
            clock_spread: 0.01,
            serial_baud: 38400.0,
        }
    }
}

/// Which infrared channel the swarm talks over (docs/channel.md).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IrModel {
    /// Kilombo's channel: broadcasts every `period` at a fixed phase, one
    /// `success` for every pair in `range`, the true distance plus Gaussian
    /// noise. Every robot steps together on one clock. The default: results
    /// of earlier scenario files stay as they were, and it is the model
    /// kilobee was checked against Kilombo with.
    #[default]
    Ideal,
    /// The robots' channel: per-robot clocks, jittered broadcasts,
    /// per-robot transmitter power and receiver sensitivity with a smooth
    /// fall-off, distance estimates from a signal strength through each
    /// receiver's calibration, loops lengthened by serial printing; fitted
    /// to real Kilobots' logs.
    Robot,
}

/// The infrared medium.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IrParams {
    /// The channel model: `ideal` or `robot`. Default ideal.
    pub model: IrModel,
    /// Broadcast period, s: the ideal model's fixed interval (random phase
    /// per robot), the robot model's nominal interval on the robot's own
    /// clock. Default 0.48 (47 loops).
    pub period: f64,
    /// Physical range: centre distance below which a message can arrive, cm.
    /// Default 10 (a Kilobot's IR reaches about 10 cm; the controller's own
    /// filter is `decision.max_distance`). The robot model's fall-off is cut here.
    pub range: f64,
    /// Ideal model: probability that each receiver in range gets a message. Default 0.5.
    pub success: f64,
    /// Ideal model: standard deviation of the distance estimate, cm (Gaussian). Default 0.5.
    pub distance_noise: f64,
    /// Robot model: largest extra delay added to each broadcast interval, s (uniform):
    /// kilolib's transmit timer fires on 32.8 ms ticks, waits a tick while
    /// the robot receives and backs off part of a tick on a busy channel.
    /// Default 0.0328.
    pub jitter: f64,
    /// Robot model: probability of receiving a message from a sender close by, for a
    /// nominal receiver (the plateau of the fall-off). Default 0.8815 (fitted, docs/calibrate.md).
    pub peak: f64,
    /// Robot model: standard deviation, in logit, of each receiver's plateau
    /// (drawn once per robot): `logit(peak_j) = logit(peak) + peak_spread Z`.
    /// Receivers that differ close by, where the fall-off's gains cannot
    /// show. Default 0.808 (fitted: the receivers' spread of rates, most of
    /// it the 5-robot log's); 0 gives every receiver `peak`.
    pub peak_spread: f64,
    /// Robot model: distance at which a pair of nominal gains receives half as often as
    /// close by, cm. Default 24.25 (fitted: beyond the 10 cm range, so that
    /// the gains show only in the weakest pairs).
    pub reach: f64,
    /// Robot model: width of the fall-off in the log of the received signal: small is a
    /// sharp edge at `reach`, large a gradual one. Default 0.3.
    pub softness: f64,
    /// Robot model: standard deviation of the log of each robot's transmitter power
    /// (drawn once per robot). Default 0.2407 (fitted, with the distance estimates).
    pub tx_spread: f64,
    /// Robot model: standard deviation of the log of each robot's receiver sensitivity
    /// (drawn once per robot). Default 0.2792 (fitted, with the distance estimates).
    pub rx_spread: f64,
    /// Robot model: mean log error of the receivers' distance calibration: estimates are
    /// `exp(distance_bias)` times too long on average at 7 cm. Default 0.1419 (fitted).
    pub distance_bias: f64,
    /// Robot model: standard deviation of each receiver's log calibration error (drawn
    /// once per robot). Default 0.0654 (fitted).
    pub calibration_spread: f64,
    /// Robot model: standard deviation of the log signal strength of each message. Default 0.07323 (fitted).
    pub signal_noise: f64,
    /// Robot model: exponent of the received brightness's fall-off with
    /// distance, `d^-falloff`, against the calibration tables' nominal
    /// inverse square (equal at 7 cm): below 2 the estimates are compressed,
    /// long close by and short far off. Default 0.251 (fitted: an effective
    /// exponent, the logged estimates barely grow with distance); 2 is the
    /// inverse-square law of the first robot model, exactly.
    pub falloff: f64,
}

impl Default for IrParams {
    fn default() -> Self {
        IrParams {
            model: IrModel::Ideal,
            period: 0.48,
            range: 10.0,
            success: 0.5,
            distance_noise: 0.5,
            jitter: 0.0328,
            peak: 0.8815,
            reach: 24.25,
            softness: 0.3,
            tx_spread: 0.2407,
            rx_spread: 0.2792,
            distance_bias: 0.1419,
            calibration_spread: 0.0654,
            signal_noise: 0.07323,
            peak_spread: 0.808,
            falloff: 0.251,
        }
    }
}

/// The persistent random walk.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WalkParams {
    /// Mean of the exponential straight-run duration, s. Default 3.8.
    pub straight_mean: f64,
    /// Duration of a short turn, s. Default 2.8 (272 loops: about 126 degrees
    /// at the default turning rate).
    pub short_turn: f64,
    /// Duration of a long turn, s. Default 5.8 (563 loops: about 261 degrees
    /// at the default turning rate).
    pub long_turn: f64,
}

impl Default for WalkParams {
    fn default() -> Self {
        WalkParams { straight_mean: 3.8, short_turn: 2.8, long_turn: 5.8 }
    }
}

/// Which program the robots run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// The honeybee decision controller.
    #[default]
    Bee,
    /// The persistent random walk alone: every robot moves (network studies).
    Walk,
    /// A C program on the kilolib API (`decision.program`), run by
    /// `kilobee-kilolib`.
    C,
}

/// `decision.program`: one C file or a list of them (paths relative to the
/// scenario file).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ProgramFiles {
    /// No program (the default); any other value needs
    /// `decision.controller = "c"`.
    #[default]
    None,
    /// A single C file: `program = "bee.c"`.
    One(String),
    /// Several files of one program: `program = ["main.c", "util.c"]`.
    Many(Vec<String>),
}

impl ProgramFiles {
    /// The files as a list, in the order given (empty for [`ProgramFiles::None`]).
    pub fn files(&self) -> Vec<String> {
        match self {
            ProgramFiles::None => Vec::new(),
            ProgramFiles::One(f) => vec![f.clone()],
            ProgramFiles::Many(v) => v.clone(),
        }
    }

    /// Whether no file is given.
    pub fn is_none(&self) -> bool {
        self.files().is_empty()
    }
}

/// `-D` value of a C define: a number, a boolean (1 or 0) or text.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Define {
    /// An integer, passed as written: `-DN=42`.
    Int(i64),
    /// A floating-point number, written so that it reads back exactly
    /// (`-DX=0.5`, `-DX=1.0`).
    Float(f64),
    /// A boolean, passed as 1 (true) or 0 (false).
    Bool(bool),
    /// Text, passed as is (a C string literal needs its own quotes).
    Text(String),
}

impl Define {
    /// The value as the compiler sees it.
    pub fn render(&self) -> String {
        match self {
            Define::Int(i) => i.to_string(),
            Define::Float(x) => format!("{x:?}"),
            Define::Bool(b) => u8::from(*b).to_string(),
            Define::Text(t) => t.clone(),
        }
    }
}

/// The state a camera counts for each LED colour of a C program (the
/// study's colours: red uncommitted, green site 1, blue site 2; an LED off or
/// white counts as uncommitted).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LedStates {
    /// State counted for a robot with its LED off. Default 0 (uncommitted).
    pub off: u8,
    /// State counted for a red LED. Default 0 (uncommitted).
    pub red: u8,
    /// State counted for a green LED. Default 1 (site 1).
    pub green: u8,
    /// State counted for a blue LED. Default 2 (site 2).
    pub blue: u8,
    /// State counted for a white LED. Default 0 (uncommitted).
    pub white: u8,
    /// State counted for a yellow LED (red and green on). Default: red's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub yellow: Option<u8>,
    /// State counted for a magenta LED (red and blue on). Default: red's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub magenta: Option<u8>,
    /// State counted for a cyan LED (green and blue on). Default: green's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cyan: Option<u8>,
}

impl LedStates {
    /// In the order off, red, green, blue, white.
    pub fn to_array(self) -> [u8; 5] {
        [self.off, self.red, self.green, self.blue, self.white]
    }

    /// The state of each camera colour class, in the order off, red, green,
    /// blue, white, yellow, magenta, cyan (`kilobee_format::led::COLOURS`);
    /// an unset mixed colour counts as the brighter channel a camera sees
    /// first at equal intensity (red before green before blue).
    pub fn to_colours(self) -> [u8; 8] {
        let [off, red, green, blue, white] = self.to_array();
        [
            off,
            red,
            green,
            blue,
            white,
            self.yellow.unwrap_or(red),
            self.magenta.unwrap_or(red),
            self.cyan.unwrap_or(green),
        ]
    }

    /// The colours' names with their states, in [`LedStates::to_colours`]'s order.
    pub fn named(self) -> [(&'static str, u8); 8] {
        const NAMES: [&str; 8] = ["off", "red", "green", "blue", "white", "yellow", "magenta", "cyan"];
        let states = self.to_colours();
        std::array::from_fn(|i| (NAMES[i], states[i]))
    }
}

impl Default for LedStates {
    fn default() -> Self {
        LedStates { off: 0, red: 0, green: 1, blue: 2, white: 0, yellow: None, magenta: None, cyan: None }
    }
}

/// The decision controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DecisionParams {
    /// Decision window, loops. Default 800.
    pub window: u64,
    /// Controller: bee, walk or c. Default bee.
    pub controller: ControllerKind,
    /// Messages with an estimated distance above this are ignored, cm. Default 7.
    pub max_distance: f64,
    /// The C program's files (controller = "c"). Default none.
    #[serde(skip_serializing_if = "ProgramFiles::is_none")]
    pub program: ProgramFiles,
    /// `-D` defines of the C program, by name. Default none.
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub defines: std::collections::BTreeMap<String, Define>,
    /// Camera state of each LED colour of a C program. Default red 0, green 1, blue 2.
    pub led_states: LedStates,
}

impl Default for DecisionParams {
    fn default() -> Self {
        DecisionParams {
            window: 800,
            controller: ControllerKind::Bee,
            max_distance: 7.0,
            program: ProgramFiles::None,
            defines: Default::default(),
            led_states: LedStates::default(),
        }
    }
}

/// Collision handling.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CollisionParams {
    /// Largest overlap left between two robots after a loop, cm. Default 0.01
    /// (0.3% of a diameter); smaller costs more relaxation passes.
    pub tolerance: f64,
    /// Most relaxation passes per loop. Default 20.
    pub max_passes: u32,
    /// Extra reach of the cached neighbour lists, cm; they are rebuilt when a
    /// robot has moved 0.4 of it. Default 1: larger lists, fewer rebuilds.
    pub skin: f64,
    /// Every this many loops robots are renumbered internally along a
    /// space-filling curve, keeping neighbours close in memory (ids and
    /// results per robot are unaffected; the order of floating-point work is).
    /// Default 256 (a sort of N keys: negligible); 0 = never.
    pub reorder_every: u64,
}

impl Default for CollisionParams {
    fn default() -> Self {
        CollisionParams { tolerance: 0.01, max_passes: 20, skin: 1.0, reorder_every: 256 }
    }
}

/// Every emulator parameter, one field per table of the scenario file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Params {
    /// `[robot]`: loop duration, speed, turning and their spread.
    pub robot: RobotParams,
    /// `[ir]`: the infrared medium.
    pub ir: IrParams,
    /// `[walk]`: the persistent random walk.
    pub walk: WalkParams,
    /// `[decision]`: the controller and its decision window.
    pub decision: DecisionParams,
    /// `[collision]`: the contact solver.
    pub collision: CollisionParams,
}

fn positive(field: &str, x: f64) -> Result<(), ParamError> {
    if x.is_finite() && x > 0.0 { Ok(()) } else { Err(ParamError::new(field, x, "a finite number > 0")) }
}

fn non_negative(field: &str, x: f64) -> Result<(), ParamError> {
    if x.is_finite() && x >= 0.0 { Ok(()) } else { Err(ParamError::new(field, x, "a finite number >= 0")) }
}

fn at_most(field: &str, x: f64, max: f64, unit: &str) -> Result<(), ParamError> {
    if x <= max { Ok(()) } else { Err(ParamError::new(field, x, format!("at most {max} {unit}"))) }
}

/// Shortest and longest loop a robot may run, s: a Kilobot's is 10 ms.
pub const LOOP_S_RANGE: (f64, f64) = (1e-4, 10.0);

/// Longest walk duration (a straight run's mean, a turn), s: a day.
pub const MAX_WALK_S: f64 = 86_400.0;

/// Largest `ir.distance_noise` and `ir.range`, cm: 10 m, a hundred times a
/// Kilobot's reach.
pub const MAX_IR_CM: f64 = 1000.0;

impl Params {
    /// Checks every field against its allowed range (docs/parameters.md):
    /// durations, speeds, turning rates, `collision.tolerance` and
    /// `collision.skin` finite and `> 0`; spreads, `ir.range`,
    /// `ir.distance_noise` and `decision.max_distance` finite and `>= 0`;
    /// `robot.pivot` within 3 cm of the centre; `ir.period` at most 10^6
    /// loops; `ir.success` in `[0, 1]`; `decision.window` in `[1, 10^8]`
    /// loops; `decision.program` set exactly when the controller is `c`;
    /// define names C identifiers; `collision.max_passes` in `[1, 1000]`.
    ///
    /// # Errors
    ///
    /// The first field out of range, named as in the scenario file.
    pub fn validate(&self) -> Result<(), ParamError> {
        let r = &self.robot;
        positive("robot.loop_s", r.loop_s)?;
        if !(LOOP_S_RANGE.0..=LOOP_S_RANGE.1).contains(&r.loop_s) {
            return Err(ParamError::new(
                "robot.loop_s",
                r.loop_s,
                format!("[{}, {}] s (a Kilobot's loop is about 0.01 s)", LOOP_S_RANGE.0, LOOP_S_RANGE.1),
            ));
        }
        positive("robot.speed", r.speed)?;
        non_negative("robot.speed_spread", r.speed_spread)?;
        positive("robot.turn_rate", r.turn_rate)?;
        non_negative("robot.turn_spread", r.turn_spread)?;
        if !(r.pivot.iter().all(|x| x.is_finite()) && r.pivot[0].hypot(r.pivot[1]) <= 3.0) {
            return Err(ParamError::new("robot.pivot", format!("{:?}", r.pivot), "a point within 3 cm of the centre"));
        }
        let ir = &self.ir;
        positive("ir.period", ir.period)?;
        if ir.period / r.loop_s > 1e6 {
            return Err(ParamError::new(
                "ir.period",
                ir.period,
                format!("at most 10^6 loops of robot.loop_s = {} s: {} s", r.loop_s, 1e6 * r.loop_s),
            ));
        }
        non_negative("ir.range", ir.range)?;
        at_most("ir.range", ir.range, MAX_IR_CM, "cm")?;
        if !(0.0..=1.0).contains(&ir.success) {
            return Err(ParamError::new("ir.success", ir.success, "[0, 1]"));
        }
        non_negative("ir.distance_noise", ir.distance_noise)?;
        at_most("ir.distance_noise", ir.distance_noise, MAX_IR_CM, "cm")?;
        let rb = ir;
        if ir.model == IrModel::Robot && ir.period < r.loop_s {
            return Err(ParamError::new(
                "ir.period",
                ir.period,
                format!("at least robot.loop_s ({} s) under ir.model = \"robot\"", r.loop_s),
            ));
        }
        if !(0.0..=1.0).contains(&(rb.jitter / ir.period)) || !rb.jitter.is_finite() {
            return Err(ParamError::new("ir.jitter", rb.jitter, "[0, ir.period] s"));
        }
        if !(0.0..=1.0).contains(&rb.peak) {
            return Err(ParamError::new("ir.peak", rb.peak, "[0, 1]"));
        }
        positive("ir.reach", rb.reach)?;
        if rb.reach > 1e4 {
            return Err(ParamError::new("ir.reach", rb.reach, "at most 10^4 cm"));
        }
        positive("ir.softness", rb.softness)?;
        for (field, x) in [
            ("ir.tx_spread", rb.tx_spread),
            ("ir.rx_spread", rb.rx_spread),
            ("ir.calibration_spread", rb.calibration_spread),
            ("ir.signal_noise", rb.signal_noise),
        ] {
            if !(x.is_finite() && (0.0..=3.0).contains(&x)) {
                return Err(ParamError::new(field, x, "[0, 3] (a standard deviation of a log)"));
            }
        }
        if !(rb.peak_spread.is_finite() && (0.0..=5.0).contains(&rb.peak_spread)) {
            return Err(ParamError::new("ir.peak_spread", rb.peak_spread, "[0, 5] (a standard deviation of a logit)"));
        }
        if !(rb.falloff.is_finite() && rb.falloff > 0.0 && rb.falloff <= 4.0) {
            return Err(ParamError::new("ir.falloff", rb.falloff, "(0, 4] (an exponent; 2 is the inverse square)"));
        }
        if !(rb.distance_bias.is_finite() && (-3.0..=3.0).contains(&rb.distance_bias)) {
            return Err(ParamError::new("ir.distance_bias", rb.distance_bias, "[-3, 3] (a log)"));
        }
        if !(r.clock_spread.is_finite() && (0.0..=0.1).contains(&r.clock_spread)) {
            return Err(ParamError::new("robot.clock_spread", r.clock_spread, "[0, 0.1]"));
        }
        non_negative("robot.serial_baud", r.serial_baud)?;
        let w = &self.walk;
        for (field, x) in [
            ("walk.straight_mean", w.straight_mean),
            ("walk.short_turn", w.short_turn),
            ("walk.long_turn", w.long_turn),
        ] {
            positive(field, x)?;
            at_most(field, x, MAX_WALK_S, "s (a day)")?;
        }
        let d = &self.decision;
        if !(1..=100_000_000).contains(&d.window) {
            return Err(ParamError::new("decision.window", d.window, "[1, 10^8] loops"));
        }
        non_negative("decision.max_distance", d.max_distance)?;
        let files = d.program.files();
        match d.controller {
            ControllerKind::C if files.is_empty() => {
                return Err(ParamError::new(
                    "decision.program",
                    "(unset)",
                    "a C file or a list of files with decision.controller = \"c\"",
                ));
            }
            ControllerKind::Bee | ControllerKind::Walk if !files.is_empty() => {
                return Err(ParamError::new(
                    "decision.program",
                    files.join(", "),
                    "unset unless decision.controller = \"c\"",
                ));
            }
            _ => {}
        }
        if let Some(name) = d.defines.keys().find(|k| {
            k.is_empty()
                || k.starts_with(|c: char| c.is_ascii_digit())
                || !k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        }) {
            return Err(ParamError::new("decision.defines", name, "C identifiers (letters, digits, _)"));
        }
        let c = &self.collision;
        positive("collision.tolerance", c.tolerance)?;
        if !(1..=1000).contains(&c.max_passes) {
            return Err(ParamError::new("collision.max_passes", c.max_passes, "[1, 1000]"));
        }
        positive("collision.skin", c.skin)?;
        Ok(())
    }

    /// Seconds to loops of `robot.loop_s`: `max(1, round(seconds / loop_s))`.
    pub fn loops(&self, seconds: f64) -> u64 {
        ((seconds / self.robot.loop_s).round() as u64).max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_convert_to_the_documented_loops() {
        let p = Params::default();
        assert!(p.validate().is_ok());
        assert_eq!(p.loops(p.ir.period), 47);
        assert_eq!(p.loops(p.walk.short_turn), 272);
        assert_eq!(p.loops(p.walk.long_turn), 563);
        assert!((p.decision.window as f64 * p.robot.loop_s - 8.24).abs() < 1e-9);
        let mut bad = p;
        bad.ir.success = 1.5;
        assert_eq!(bad.validate().unwrap_err().field, "ir.success");
    }

    #[test]
    fn extreme_values_are_refused_naming_the_field_that_is_out_of_range() {
        let refused = |edit: &dyn Fn(&mut Params)| {
            let mut p = Params::default();
            edit(&mut p);
            p.validate().unwrap_err().to_string()
        };
        // Once reported as ir.period being too many loops.
        let e = refused(&|p| p.robot.loop_s = 1e-300);
        assert!(e.starts_with("robot.loop_s = 1e-300: allowed [0.0001, 10] s"), "{e}");
        let e = refused(&|p| p.ir.period = 1e6);
        assert!(e.starts_with("ir.period = 1000000: allowed at most 10^6 loops of robot.loop_s = 0.0103 s"), "{e}");
        assert!(refused(&|p| p.walk.short_turn = 1e308).starts_with("walk.short_turn = 1e308: allowed at most 86400"));
        assert!(refused(&|p| p.ir.distance_noise = 1e9).starts_with("ir.distance_noise = 1000000000: allowed at most"));
        assert!(refused(&|p| p.ir.range = 1e5).starts_with("ir.range = 100000: allowed at most 1000 cm"));
    }

    #[test]
    fn the_plateau_spread_and_the_fall_off_are_checked_by_name() {
        for (spread, falloff, field) in [
            (-0.1, 2.0, "ir.peak_spread"),
            (f64::NAN, 2.0, "ir.peak_spread"),
            (5.5, 2.0, "ir.peak_spread"),
            (0.0, 0.0, "ir.falloff"),
            (0.0, 4.5, "ir.falloff"),
            (0.0, f64::INFINITY, "ir.falloff"),
        ] {
            let mut p = Params::default();
            (p.ir.peak_spread, p.ir.falloff) = (spread, falloff);
            let e = p.validate().unwrap_err();
            assert_eq!(e.field, field, "{spread} {falloff}");
        }
        let mut p = Params::default();
        (p.ir.peak_spread, p.ir.falloff) = (0.0, 2.0);
        assert!(p.validate().is_ok(), "the first robot model's values");
    }
}
