//! C programs under the robot channel model (docs/channel.md), driven
//! through the views the emulator hands them (`Kilo::new(..).with_robot(..)`):
//! `kilo_ticks` on the robot's own clock, the calibration tables
//! `kilo_irhigh`/`kilo_irlow`, the raw readings of `distance_measurement_t`,
//! `estimate_distance` exactly as the Rust channel computes it, and the
//! serial output of every callback reported to the emulator.

use std::path::PathBuf;
use std::sync::Arc;

use kilobee_kilobots::channel;
use kilobee_kilobots::controller::{
    Controller, DistanceMeasurement, IrCalibration, Kilo, Led, Message, Motion, Reception,
};
use kilobee_kilolib::compile::{Source, build};
use kilobee_kilolib::program::{CRobot, Program};
use kilobee_random::stream::{self, StreamRng};

fn scratch(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kilobee-kilolib-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{name}.c"));
    std::fs::write(&file, text).unwrap();
    file
}

fn load(name: &str, text: &str, defines: &[(&str, &str)]) -> Arc<Program> {
    let defines = defines.iter().map(|&(k, v)| (k.to_string(), v.to_string())).collect();
    Program::load(&build(&Source { files: vec![scratch(name, text)], defines }).unwrap().library).unwrap()
}

/// What one robot's views borrow: its random stream, motion, LED and the
/// serial output noted in the last call.
struct Robot {
    c: CRobot,
    uid: u32,
    rng: StreamRng,
    motion: Motion,
    led: Led,
    printed: (u32, u32),
}

impl Robot {
    fn new(program: &Arc<Program>, uid: u32) -> Self {
        let c = CRobot::new(program.clone(), 0.0103, [0; 8]);
        let rng = stream::rng(1, 0, stream::ROBOT + u64::from(uid));
        Robot { c, uid, rng, motion: Motion::Stop, led: Led::Off, printed: (0, 0) }
    }

    /// Runs `f` with a view at loop `loops`: the robot model's (own clock
    /// `clock`, calibration `cal`) when given, else the ideal model's. The
    /// serial output the call reported is left in `printed`.
    fn with<T>(
        &mut self,
        loops: u64,
        robot: Option<(u32, &IrCalibration)>,
        f: impl FnOnce(&mut CRobot, &mut Kilo) -> T,
    ) -> T {
        self.printed = (0, 0);
        let kilo = Kilo::new(self.uid, loops, &mut self.rng, &mut self.motion, &mut self.led, &mut self.printed);
        let mut kilo = match robot {
            Some((clock, cal)) => kilo.with_robot(clock, cal),
            None => kilo,
        };
        f(&mut self.c, &mut kilo)
    }

    fn global(&self, name: &str) -> Vec<u8> {
        self.c.global(name).unwrap_or_else(|| panic!("no global {name}"))
    }

    fn u32(&self, name: &str) -> u32 {
        u32::from_le_bytes(self.global(name).try_into().unwrap())
    }

    fn i16(&self, name: &str) -> i16 {
        i16::from_le_bytes(self.global(name).try_into().unwrap())
    }
}

/// A receiver that keeps the raw readings and the estimate of the last
/// message; with NAME_TABLES it also names kilolib's calibration tables.
const RECEIVER: &str = r#"#include <kilolib.h>
#ifdef NAME_TABLES
extern uint16_t kilo_irhigh[14];
extern uint16_t kilo_irlow[14];
#endif
int16_t low, high;
uint8_t estimate;
static void rx(message_t *m, distance_measurement_t *d) {
    (void)m;
    low = d->low_gain;
    high = d->high_gain;
    estimate = estimate_distance(d);
#ifdef NAME_TABLES
    /* A use of both tables that stores nothing more. */
    if (kilo_irhigh[0] == 12345 && kilo_irlow[0] == 54321) set_color(RGB(1, 0, 0));
#endif
}
static void setup(void) {}
static void loop(void) {}
int main(void) { kilo_init(); kilo_message_rx = rx; kilo_start(setup, loop); return 0; }
"#;

/// Tables by hand with what the nominal curves never give, both reached by
/// readings below the last high-gain entry (kilolib then extrapolates the
/// last segment): a shallow last segment, whose extrapolation passes 255
/// and is truncated to a byte, and a flat one (kilolib would divide by
/// zero; 255, and 33 + 255 wraps). Their low-gain tables are exceeded by no
/// small reading (90).
fn hand_made() -> [IrCalibration; 2] {
    let low = [400, 380, 350, 330, 300, 250, 200, 150, 120, 100, 80, 60, 40, 20];
    [
        IrCalibration { high: [1000, 950, 900, 800, 700, 600, 500, 400, 300, 250, 200, 150, 101, 100], low },
        IrCalibration { high: [1000, 950, 900, 800, 700, 600, 500, 400, 300, 250, 200, 180, 150, 150], low },
    ]
}

/// The readings of the grid: every high gain 0..=1023 in steps of 7 with
/// low gains across both tables' ranges (below every entry, on entries,
/// above the first).
fn grid() -> impl Iterator<Item = DistanceMeasurement> {
    const LOWS: [i16; 11] = [0, 10, 29, 60, 100, 250, 300, 350, 390, 401, 1023];
    (0..=1023).step_by(7).flat_map(|high| LOWS.map(|low| DistanceMeasurement { high_gain: high, low_gain: low }))
}

/// Robots calibrated with channel::calibration(0.8, 1.0, 1.3) and the
/// hand-made tables, booted on one thread: each message goes to all five in turn, so
/// every call swaps the resident image. Every estimate must equal the Rust
/// channel's for that robot's table, bit for bit.
fn estimates_match_the_channel(program: &Arc<Program>) -> usize {
    let [shallow, flat] = hand_made();
    let cals = [channel::calibration(0.8), channel::calibration(1.0), channel::calibration(1.3), shallow, flat];
    let mut robots: Vec<Robot> = (0..5).map(|i| Robot::new(program, i)).collect();
    for (r, cal) in robots.iter_mut().zip(&cals) {
        r.with(0, Some((0, cal)), |c, k| c.setup(k));
    }
    let message = Message::new([0; 9]);
    let mut checked = 0;
    for m in grid() {
        for (r, cal) in robots.iter_mut().zip(&cals) {
            let reception = Reception { distance: 0.0, measurement: Some(m) };
            r.with(1, Some((31, cal)), |c, k| c.message_rx(k, &message, &reception));
            assert_eq!((r.i16("low"), r.i16("high")), (m.low_gain, m.high_gain), "raw readings of {m:?}");
            let expect = channel::estimate_distance(cal, &m);
            assert_eq!(r.global("estimate"), [expect], "robot {} with {cal:?}, readings {m:?}", r.uid);
            checked += 1;
        }
    }
    // The grid reaches the byte's truncation and the sum's wrap, computed by
    // hand for a high-gain reading of 0 (in the grid; below 700, so the high
    // gain alone): the shallow table extrapolates its last segment (slope
    // -2, intercept 100 + 13 = 113) to (0 - 113) * 10 / -2 = 565, stored in a
    // byte as 53, estimate 33 + 53 = 86; the flat one gives 255 and 33 + 255
    // wraps to 32.
    let zero = DistanceMeasurement { high_gain: 0, low_gain: 0 };
    assert_eq!((channel::estimate_distance(&cals[3], &zero), channel::estimate_distance(&cals[4], &zero)), (86, 32));
    checked
}

#[test]
fn estimate_distance_of_a_calibrated_robot_is_the_channels_over_a_grid_of_readings() {
    let program = load("receiver", RECEIVER, &[]);
    assert_eq!(estimates_match_the_channel(&program), 147 * 11 * 5);
}

#[test]
fn a_program_that_names_the_tables_has_them_in_its_image_and_estimates_from_them() {
    let plain = load("receiver", RECEIVER, &[]);
    let named = load("receiver", RECEIVER, &[("NAME_TABLES", "1")]);
    assert_eq!(estimates_match_the_channel(&named), 147 * 11 * 5);
    // Linked only when named: a program that does not name them swaps what
    // it swapped before; one that does, the two 28-byte tables more (in
    // whole 16-byte blocks).
    let extra = 8 * (named.swapped() - plain.swapped());
    assert!((56..=64).contains(&extra), "{extra} B more swapped");
    // Each robot's tables are its calibration, as kilo_init reads them from
    // the EEPROM; an uncalibrated robot's stay zero.
    let table = |t: &[u16; 14]| t.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>();
    let (a, b) = (channel::calibration(0.9), hand_made()[1]);
    let mut robots: Vec<Robot> = (0..3).map(|i| Robot::new(&named, i)).collect();
    robots[0].with(0, Some((0, &a)), |c, k| c.setup(k));
    robots[1].with(0, Some((0, &b)), |c, k| c.setup(k));
    robots[2].with(0, None, |c, k| c.setup(k));
    for _ in 0..2 {
        for r in &mut robots {
            r.with(1, None, |c, k| c.tick(k));
        }
    }
    assert_eq!((robots[0].global("kilo_irhigh"), robots[0].global("kilo_irlow")), (table(&a.high), table(&a.low)));
    assert_eq!((robots[1].global("kilo_irhigh"), robots[1].global("kilo_irlow")), (table(&b.high), table(&b.low)));
    assert_eq!(robots[2].global("kilo_irhigh"), vec![0; 28]);
    let mut plain_robot = Robot::new(&plain, 0);
    plain_robot.with(0, Some((0, &a)), |c, k| c.setup(k));
    assert_eq!(plain_robot.c.global("kilo_irhigh"), None);
}

#[test]
fn an_uncalibrated_robot_gets_the_distance_in_mm_in_both_readings_as_before() {
    let program = load("receiver", RECEIVER, &[]);
    let mut r = Robot::new(&program, 0);
    r.with(0, None, |c, k| c.setup(k));
    let message = Message::new([0; 9]);
    // (distance in cm, the readings: ceil of mm, the estimate: at most 255).
    for (d, mm, estimate) in [(4.31, 44, 44), (3.3, 33, 33), (0.0, 0, 0), (25.51, 256, 255), (4000.0, 40000, 0)] {
        let reception = Reception { distance: d, measurement: None };
        r.with(1, None, |c, k| c.message_rx(k, &message, &reception));
        let mm = mm as u16 as i16;
        assert_eq!((r.i16("low"), r.i16("high"), r.global("estimate")), (mm, mm, vec![estimate]), "{d} cm");
    }
}

/// Records kilo_ticks in every callback; a message's first byte asks the
/// next loop to delay that many tenths of a second.
const CLOCK: &str = r#"#include <kilolib.h>
uint32_t at_setup, at_loop, after_delay, at_rx;
static uint16_t pause_ms;
static void rx(message_t *m, distance_measurement_t *d) {
    (void)d;
    at_rx = kilo_ticks;
    pause_ms = (uint16_t)(m->data[0] * 100u);
}
static void setup(void) { at_setup = kilo_ticks; }
static void loop(void) {
    at_loop = kilo_ticks;
    if (pause_ms) delay(pause_ms);
    pause_ms = 0;
    after_delay = kilo_ticks;
}
int main(void) { kilo_init(); kilo_message_rx = rx; kilo_start(setup, loop); return 0; }
"#;

#[test]
fn kilo_ticks_follow_the_robots_own_clock_plus_what_delay_added() {
    let program = load("clock", CLOCK, &[]);
    let cal = channel::calibration(1.0);
    let mut r = Robot::new(&program, 3);
    r.with(0, Some((7, &cal)), |c, k| c.setup(k));
    assert_eq!(r.u32("at_setup"), 7);
    // The loop count (first argument) no longer matters: the clock does,
    // whatever it does (equal, jumping, far on), as a robot model gives it.
    let mut delayed = 0;
    for (loops, clock, pause) in
        [(1, 9, 0), (2, 9, 0), (3, 40, 10), (4, 41, 0), (4, 1_000_000, 5), (9, 4_000_000_000, 0)]
    {
        r.with(loops, Some((clock, &cal)), |c, k| c.tick(k));
        assert_eq!(r.u32("at_loop"), clock.wrapping_add(delayed), "loop {loops}");
        assert_eq!(r.u32("after_delay"), clock.wrapping_add(delayed), "loop {loops}");
        // A message asks the next loop to delay pause * 100 ms: 31 ticks a second.
        let reception = Reception { distance: 0.0, measurement: Some(channel::measurement(50.0)) };
        let m = Message::new([pause, 0, 0, 0, 0, 0, 0, 0, 0]);
        r.with(loops, Some((clock + 1, &cal)), |c, k| c.message_rx(k, &m, &reception));
        assert_eq!(r.u32("at_rx"), (clock + 1).wrapping_add(delayed));
        if pause > 0 {
            r.with(loops + 1, Some((clock + 2, &cal)), |c, k| c.tick(k));
            assert_eq!(r.u32("at_loop"), clock + 2 + delayed);
            delayed += u32::from(pause) * 100 * 31 / 1000;
            assert_eq!(r.u32("after_delay"), clock + 2 + delayed);
        }
    }
    assert_eq!(delayed, 31 + 15);
    // Under the ideal model (no clock) the ticks are those of the loop count
    // again: floor(loops * 0.0103 * 31), plus the delays.
    let mut ideal = Robot::new(&program, 4);
    ideal.with(0, None, |c, k| c.setup(k));
    for loops in [1, 2, 100, 1000, 31_337] {
        ideal.with(loops, None, |c, k| c.tick(k));
        let expect = (loops as f64 * 0.0103 * 31.0) as u32;
        assert_eq!(ideal.u32("at_loop"), expect, "loop {loops}");
    }
}

/// Prints a known text in every callback: loop `n` prints `n % 4` lines
/// "line <n>", then an unfinished "x=<n>;" (finished by the next loop's
/// first line); loop 5 prints a line of 300 bytes (the serial log keeps
/// 255); a message prints "rx" with puts and a sent message a 't' with
/// putchar.
const PRINTER: &str = r#"#include <kilolib.h>
#define DEBUG
#include <debug.h>
static uint16_t n;
static message_t msg;
static void rx(message_t *m, distance_measurement_t *d) { (void)m; (void)d; puts("rx"); }
static message_t *tx(void) { putchar('t'); return &msg; }
static void setup(void) { debug_init(); printf("setup\n"); msg.crc = message_crc(&msg); }
static void loop(void) {
    for (uint16_t i = 0; i < n % 4; i++) printf("line %u\n", n);
    if (n == 5) {
        for (uint16_t i = 0; i < 300; i++) putchar('a');
        putchar('\n');
    }
    printf("x=%u;", n);
    n++;
}
int main(void) {
    kilo_init();
    kilo_message_rx = rx;
    kilo_message_tx = tx;
    kilo_start(setup, loop);
    return 0;
}
"#;

#[test]
fn the_bytes_and_lines_each_callback_prints_are_reported_to_the_emulator() {
    let program = load("printer", PRINTER, &[]);
    let cal = channel::calibration(1.0);
    let mut r = Robot::new(&program, 0);
    r.with(0, Some((0, &cal)), |c, k| c.setup(k));
    assert_eq!(r.printed, (1, "setup\n".len() as u32));
    for n in 0..12u32 {
        r.with(u64::from(n) + 1, Some((n, &cal)), |c, k| c.tick(k));
        let mut text: String = (0..n % 4).map(|_| format!("line {n}\n")).collect();
        if n == 5 {
            text += &"a".repeat(300);
            text += "\n";
        }
        text += &format!("x={n};");
        let lines = text.matches('\n').count() as u32;
        assert_eq!(r.printed, (lines, text.len() as u32), "loop {n}: {text:?}");
    }
    let reception = Reception { distance: 0.0, measurement: Some(channel::measurement(40.0)) };
    r.with(13, Some((13, &cal)), |c, k| c.message_rx(k, &Message::new([0; 9]), &reception));
    assert_eq!(r.printed, (1, 3));
    let sent = r.with(13, Some((13, &cal)), |c, k| c.message_tx(k));
    assert!(sent.is_some());
    assert_eq!(r.printed, (0, 1));
    // Under the ideal model the same counts are reported (and ignored by
    // the emulator), and the serial log holds the lines as before.
    let mut ideal = Robot::new(&program, 1);
    ideal.with(0, None, |c, k| c.setup(k));
    ideal.with(1, None, |c, k| c.tick(k));
    assert_eq!(ideal.printed, (0, 4));
    ideal.with(2, None, |c, k| c.tick(k));
    assert_eq!(ideal.printed, (1, "line 1\nx=1;".len() as u32));
    let mut lines = Vec::new();
    kilobee_kilobots::record::Recorded::serial(&mut ideal.c, &mut lines);
    assert_eq!(lines, ["setup", "x=0;line 1"]);
}

/// Broadcasts its id every time its timer fires, counts what it sent and its
/// loops, keeps its last loop's kilo_ticks, and prints every message it
/// hears: "sender high_gain low_gain estimate".
const PAIR: &str = r#"#include <kilolib.h>
#define DEBUG
#include <debug.h>
static message_t msg;
uint32_t sent, loops, last_ticks;
static message_t *tx(void) { return &msg; }
static void tx_success(void) { sent++; }
static void rx(message_t *m, distance_measurement_t *d) {
    printf("%d %d %d %d\n", m->data[0], d->high_gain, d->low_gain, estimate_distance(d));
}
static void setup(void) {
    debug_init();
    msg.type = NORMAL;
    msg.data[0] = (uint8_t)kilo_uid;
    msg.crc = message_crc(&msg);
}
static void loop(void) {
    loops++;
    last_ticks = kilo_ticks;
}
int main(void) {
    kilo_init();
    kilo_message_rx = rx;
    kilo_message_tx = tx;
    kilo_message_tx_success = tx_success;
    kilo_start(setup, loop);
    return 0;
}
"#;

/// The distribution of the estimate of a receiver with table `cal` for a
/// signal `s0 exp(signal_noise Z)` (docs/channel.md), by the midpoint rule
/// over Z in [-8, 8] in steps of 1e-4 (each step between two of the
/// estimate's jumps moves at most 4e-5 of probability: well below the
/// tolerances below): probability by estimate.
fn estimate_pmf(cal: &IrCalibration, s0: f64, signal_noise: f64) -> [f64; 256] {
    let mut pmf = [0.0; 256];
    let h = 1e-4;
    for i in 0..160_000 {
        let z = -8.0 + (f64::from(i) + 0.5) * h;
        let w = h * (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
        let e = channel::estimate_distance(cal, &channel::measurement(s0 * (signal_noise * z).exp()));
        pmf[usize::from(e)] += w;
    }
    pmf
}

#[test]
fn still_pairs_of_c_robots_under_the_robot_model_estimate_as_the_channel_does() {
    use kilobee_kilobots::params::{IrModel, Params};
    use kilobee_kilobots::record::Recorded;
    use kilobee_kilobots::swarm;
    use kilobee_space::Arena;

    let program = load("pair", PAIR, &[]);
    let mut params = Params::default();
    params.ir.model = IrModel::Robot;
    // Three pairs 40 cm apart (out of each other's range), 4, 6 and 8 cm
    // between the robots of a pair; robot 2p and 2p + 1 are pair p.
    let gaps = [4.0, 6.0, 8.0];
    let points: Vec<[f64; 2]> = gaps
        .iter()
        .enumerate()
        .flat_map(|(p, g)| [[40.0 * p as f64 - 40.0 - g / 2.0, 0.0], [40.0 * p as f64 - 40.0 + g / 2.0, 0.0]])
        .collect();
    let arena = Arena::new(80.0, 3.3).unwrap();
    let loop_s = params.robot.loop_s;
    let mut e =
        swarm::programs(6, &arena, Some(&points), &params, 22, 0, |_| CRobot::new(program.clone(), loop_s, [0; 8]))
            .unwrap();
    let steps = 60_000u64;
    let mut lines: Vec<Vec<String>> = vec![Vec::new(); 6];
    let mut drain = |e: &mut kilobee_kilobots::emulator::Emulator<CRobot>| {
        for (id, l) in lines.iter_mut().enumerate() {
            let k = e.slots()[id] as usize;
            e.controllers_mut()[k].serial(l);
        }
    };
    for step in 0..steps {
        e.step();
        if step % 5000 == 4999 {
            drain(&mut e);
        }
    }
    drain(&mut e);
    let model = e.robot_model().unwrap();
    let draws = model.draws().to_vec();
    let loops_by_slot: Vec<u64> = model.loops().collect();
    let swarm_s = steps as f64 * loop_s;
    let ir = params.ir;
    for j in 0..6usize {
        let (i, d) = (j ^ 1, gaps[j / 2]);
        let k = e.slots()[j] as usize;
        let robot = &e.controllers()[k];
        let global = |name: &str| u32::from_le_bytes(robot.global(name).unwrap().try_into().unwrap());
        let (a, b) = (draws[i].tx_power, draws[j].rx_sensitivity);
        let cal = channel::calibration(draws[j].calibration_error);
        // Every message the receiver heard came from its partner, and its
        // estimate is the channel's of the raw readings it got, through its
        // own drawn calibration.
        let mut estimates = Vec::new();
        for line in &lines[j] {
            let f: Vec<i32> = line.split(' ').map(|x| x.parse().unwrap()).collect();
            let m = DistanceMeasurement { high_gain: f[1] as i16, low_gain: f[2] as i16 };
            assert_eq!(f[0] as usize, i, "robot {j}: {line}");
            assert_eq!(f[3], i32::from(channel::estimate_distance(&cal, &m)), "robot {j}: {line}");
            estimates.push(f[3] as usize);
        }
        // It heard each of its partner's broadcasts with p_ij(d): binomial,
        // within 4 standard errors.
        let sent = e.controllers()[e.slots()[i] as usize].global("sent").unwrap();
        let sent = f64::from(u32::from_le_bytes(sent.try_into().unwrap()));
        let p = channel::reception_probability(&ir, d, a, b, draws[j].peak);
        let n = estimates.len() as f64;
        let se = (sent * p * (1.0 - p)).sqrt();
        assert!((n - sent * p).abs() <= 4.0 * se, "robot {j}: heard {n} of {sent}, p {p:.3}, se {se:.1}");
        // The estimates are distributed as the channel's model for the
        // pair's gains and the receiver's calibration: the mean within 4
        // standard errors (the model's standard deviation / sqrt(n)), the
        // largest gap between the empirical and model distribution functions
        // within 1.95 / sqrt(n) (Kolmogorov's 0.1% level, conservative for a
        // discrete distribution).
        let pmf = estimate_pmf(&cal, channel::signal(&ir, d, a, b, 0.0), ir.signal_noise);
        let mean: f64 = pmf.iter().enumerate().map(|(v, q)| v as f64 * q).sum();
        let var: f64 = pmf.iter().enumerate().map(|(v, q)| (v as f64 - mean).powi(2) * q).sum();
        let sample = estimates.iter().sum::<usize>() as f64 / n;
        let se = (var / n).sqrt();
        assert!((sample - mean).abs() <= 4.0 * se, "robot {j}: mean {sample:.2} mm, model {mean:.2} ± {se:.2}");
        let mut counts = [0usize; 256];
        for &v in &estimates {
            counts[v] += 1;
        }
        let (mut empirical, mut model_cdf, mut gap) = (0.0, 0.0, 0.0f64);
        for v in 0..256 {
            empirical += counts[v] as f64 / n;
            model_cdf += pmf[v];
            gap = gap.max((empirical - model_cdf).abs());
        }
        assert!(gap <= 1.95 / n.sqrt(), "robot {j}: distribution functions {gap:.3} apart over {n} messages");
        // Its loops ran on its own clock, each lengthened by what it printed
        // (a byte is 10 bits at robot.serial_baud): the loops started cover
        // the swarm's time, to within one loop and the few lines printed
        // after the last loop ended; its last loop saw kilo_ticks of its own
        // clock at that loop's start.
        let c = draws[j].clock_rate;
        let loops = global("loops");
        assert_eq!(u64::from(loops), loops_by_slot[k], "robot {j}");
        let bytes: usize = lines[j].iter().map(|l| l.len() + 1).sum();
        let byte_s = 10.0 / params.robot.serial_baud;
        let covered = (f64::from(loops) * loop_s + bytes as f64 * byte_s) / c;
        let slack = (loop_s + 3.0 * 20.0 * byte_s) / c;
        assert!((covered - swarm_s).abs() <= slack, "robot {j}: loops cover {covered:.3} s of {swarm_s:.3} s");
        let ticks = f64::from(global("last_ticks"));
        let hz = 8e6 / 1024.0 / 256.0 * c;
        assert!(ticks <= swarm_s * hz && ticks >= (swarm_s - slack) * hz - 1.0, "robot {j}: kilo_ticks {ticks}, c {c}");
        assert!(n > 300.0, "robot {j}: {n} messages");
    }
}
