//! The programs of the study's set-ups in robots/ (relay, still, counter,
//! gradient) run in the emulator, several programs in one swarm as on the
//! robots, and bee.c's defines out of range stop its build naming them.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use kilobee_kilobots::bee::Detection;
use kilobee_kilobots::controller::{Controller, Led};
use kilobee_kilobots::emulator::Emulator;
use kilobee_kilobots::params::Params;
use kilobee_kilobots::record::{Collect, Plan, Recorded, record};
use kilobee_kilobots::swarm;
use kilobee_kilolib::KilolibError;
use kilobee_kilolib::compile::{Source, build};
use kilobee_kilolib::program::{CRobot, Program};
use kilobee_space::Arena;

fn robots() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots")
}

fn defines(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
    pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
}

fn program(file: &str, pairs: &[(&str, &str)]) -> Arc<Program> {
    let source = Source { files: vec![robots().join(file)], defines: defines(pairs) };
    Program::load(&build(&source).unwrap_or_else(|e| panic!("{file} {pairs:?}: {e}")).library).unwrap()
}

/// Robot `i` at `points[i]` runs `programs[i]`; every message in range is
/// received, distances exact, IR range 10 cm.
fn swarm_of(programs: &[Arc<Program>], points: &[[f64; 2]]) -> Emulator<CRobot> {
    assert_eq!(programs.len(), points.len());
    let mut params = Params::default();
    params.ir.success = 1.0;
    params.ir.distance_noise = 0.0;
    let arena = Arena::new(40.0, 3.3).unwrap();
    let loop_s = params.robot.loop_s;
    swarm::programs(points.len() as u64, &arena, Some(points), &params, 3, 0, |i| {
        CRobot::new(programs[i as usize].clone(), loop_s, [0, 0, 1, 2, 0, 0, 0, 0])
    })
    .unwrap()
}

fn controller(e: &Emulator<CRobot>, id: u32) -> &CRobot {
    &e.controllers()[e.bodies().slot(id)]
}

fn led(e: &Emulator<CRobot>, id: u32) -> Led {
    e.leds()[e.bodies().slot(id)]
}

/// `(loop, robot, detection)` of every detection reported in `loops` loops.
fn detections(e: &mut Emulator<CRobot>, loops: u64) -> Vec<(u64, u32, Detection)> {
    let mut found = Vec::new();
    for l in 0..loops {
        e.step();
        let (controllers, bodies) = e.controllers_and_bodies();
        for (k, c) in controllers.iter_mut().enumerate() {
            if let Some(d) = Recorded::detection(c) {
                found.push((l, bodies.id(k), d));
            }
        }
    }
    found
}

/// Bees that never commit and hear everyone they can: their windows end
/// only at a newer window number.
fn listening_bee() -> Arc<Program> {
    program("bee.c", &[("LAMBDA", "0"), ("PI_1", "0"), ("PI_2", "0"), ("MAX_DISTANCE_MM", "255"), ("BEACON", "1")])
}

#[test]
fn bees_out_of_the_beacon_s_range_follow_its_windows_through_a_relay() {
    // Beacon at 0, relay 8 cm away, two bees 14.9 and 16 cm from the beacon
    // (out of its 10 cm range), within the relay's and 5.4 cm apart.
    let points = [[0.0, 0.0], [8.0, 0.0], [16.0, 0.0], [14.0, 5.0]];
    let bee = listening_bee();
    let run = |middle: &str| {
        let programs = [program("beacon.c", &[]), program(middle, &[]), bee.clone(), bee.clone()];
        let mut e = swarm_of(&programs, &points);
        let found = detections(&mut e, 6 * 800 + 200);
        (e, found)
    };
    let (e, found) = run("relay.c");
    assert_eq!(led(&e, 1), Led::Off, "the relay's LED");
    for id in [2, 3] {
        let mine: Vec<&(u64, u32, Detection)> = found.iter().filter(|f| f.1 == id).collect();
        let windows: Vec<u64> = mine.iter().map(|f| f.2.window).collect();
        assert_eq!(windows, [0, 1, 2, 3, 4, 5], "bee {id}");
        for (l, _, d) in &mine {
            // Beacon windows close about 3 loops before each multiple of
            // 800; the number then takes at most two broadcast periods (47
            // loops each) to reach the bee through the relay.
            let boundary = 800 * (d.window + 1);
            assert!(*l + 5 >= boundary && *l <= boundary + 2 * 47, "bee {id}: window {} ended at loop {l}", d.window);
            // The other bee only: beacon and relay are left out.
            assert_eq!(d.detected, 1, "bee {id}, window {}", d.window);
        }
    }
    // A still robot in the relay's place sends no window number: the bees'
    // windows never end.
    let (_, found) = run("still.c");
    assert!(found.is_empty(), "{found:?}");
}

/// A program that records what it receives: messages, beacon-format ones,
/// the last sender and window number.
const LISTENER: &str = "#include <kilolib.h>\n#include \"beacon.h\"\n\
    uint16_t messages, beacon_format, last_sender;\nuint32_t last_window;\n\
    static void rx(message_t *m, distance_measurement_t *d) {\n  (void)d;\n  messages++;\n\
      if (m->data[2] == BEACON_STATE) beacon_format++;\n\
      last_sender = (uint16_t)(m->data[0] | (m->data[1] << 8));\n  last_window = get_window(m);\n}\n\
    static void loop(void) {}\n\
    int main(void) { kilo_init(); kilo_message_rx = rx; kilo_start(0, loop); return 0; }\n";

fn listener() -> Arc<Program> {
    let dir = std::env::temp_dir().join(format!("kilobee-robots-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(robots().join("beacon.h"), dir.join("beacon.h")).unwrap();
    let file = dir.join("listener.c");
    std::fs::write(&file, LISTENER).unwrap();
    Program::load(&build(&Source { files: vec![file], defines: vec![] }).unwrap().library).unwrap()
}

fn u16_global(e: &Emulator<CRobot>, id: u32, name: &str) -> u16 {
    let b = controller(e, id).global(name).unwrap();
    u16::from_le_bytes([b[0], b[1]])
}

#[test]
fn a_relay_is_silent_until_it_hears_a_beacon_then_sends_the_beacon_s_format_and_number() {
    // The relay (robot 0) hears a still robot (robot 1) and, in the second
    // run, a beacon (robot 3); the listener (robot 2) hears only the relay.
    let points = [[0.0, 0.0], [-6.0, 0.0], [6.0, 0.0], [-8.0, 3.0]];
    let mut programs = vec![program("relay.c", &[]), program("still.c", &[]), listener()];
    let mut e = swarm_of(&programs, &points[..3]);
    for _ in 0..2000 {
        e.step();
    }
    assert_eq!(u16_global(&e, 2, "messages"), 0, "a relay that heard no beacon sends nothing");
    programs.push(program("beacon.c", &[]));
    let mut e = swarm_of(&programs, &points);
    // Loop 2000 is 403 loops into the beacon's window 2.
    for _ in 0..2000 {
        e.step();
    }
    let messages = u16_global(&e, 2, "messages");
    assert!(messages >= 40, "{messages} messages in 2000 loops of 47-loop broadcasts");
    assert_eq!(u16_global(&e, 2, "beacon_format"), messages, "every message in the beacon's format");
    assert_eq!(u16_global(&e, 2, "last_sender"), 0, "the relay's id");
    let w = controller(&e, 2).global("last_window").unwrap();
    assert_eq!(u32::from_le_bytes([w[0], w[1], w[2], w[3]]), 2);
}

/// The calibration set-up's positions: counter, beacon (as
/// scenarios/calibration.toml places them), then the 29 still robots of
/// scenarios/calibration-still.csv.
fn calibration_positions() -> Vec<[f64; 2]> {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/calibration-still.csv");
    let text = std::fs::read_to_string(&file).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("x,y"));
    let still = lines.map(|l| {
        let (x, y) = l.split_once(',').unwrap();
        [x.parse().unwrap(), y.parse().unwrap()]
    });
    [[0.0, 0.0], [8.487, -4.9]].into_iter().chain(still).collect()
}

#[test]
fn the_calibration_layout_has_29_still_robots_within_range_of_the_counter_and_no_overlaps() {
    let p = calibration_positions();
    assert_eq!(p.len(), 31);
    assert_eq!(p[0], [0.0, 0.0]);
    let d = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            assert!(d(p[i], p[j]) >= 3.3, "rows {i} and {j} overlap: {} cm", d(p[i], p[j]));
        }
    }
    let from_counter: Vec<f64> = p[1..].iter().map(|&q| d(p[0], q)).collect();
    assert!(from_counter.iter().all(|&r| r < 10.0), "{from_counter:?}");
    // The nearest touch it (within 1 mm).
    assert!(from_counter.iter().cloned().fold(f64::INFINITY, f64::min) < 3.3 + 0.1);
}

/// The counter's serial lines, with each line's robot id.
fn serial(e: &mut Emulator<CRobot>, windows: u64) -> Vec<(u32, String)> {
    let mut seen = Collect::default();
    record(e, &Plan::windows(2, 800, windows), &mut seen).unwrap();
    seen.serial.into_iter().map(|(r, _, line)| (r, line)).collect()
}

/// `window W heard N robots M messages` as (W, N, M).
fn summary(line: &str) -> (u64, u64, u64) {
    let w: Vec<&str> = line.split(' ').collect();
    assert_eq!((w.len(), w[0], w[2], w[4], w[6]), (7, "window", "heard", "robots", "messages"), "{line}");
    (w[1].parse().unwrap(), w[3].parse().unwrap(), w[5].parse().unwrap())
}

#[test]
fn the_counter_reports_every_still_robot_and_leaves_the_beacon_out() {
    // The calibration set-up: all 29 still robots (and the beacon) in range,
    // every message received.
    let p = calibration_positions();
    let mut programs = vec![program("counter.c", &[]), program("beacon.c", &[])];
    programs.extend((0..29).map(|_| program("still.c", &[])));
    let mut e = swarm_of(&programs, &p);
    let lines = serial(&mut e, 6);
    assert!(lines.iter().all(|(r, _)| *r == 0), "only the counter prints");
    let windows: Vec<(u64, u64, u64)> = lines.iter().map(|(_, l)| summary(l)).collect();
    assert_eq!(windows.iter().map(|w| w.0).collect::<Vec<_>>(), [0, 1, 2, 3, 4, 5]);
    for &(w, robots, messages) in &windows {
        assert_eq!(robots, 29, "window {w}");
        // About 800 loops of broadcasts every 47 loops: 16 to 18 from each.
        assert!((29 * 16..=29 * 18).contains(&messages), "window {w}: {messages} messages");
    }
    assert_eq!(led(&e, 0), Led::White, "29 robots: 12 or more");
    assert!((1..31).all(|id| led(&e, id) == Led::Off), "beacon and still robots unlit");
}

#[test]
fn the_counter_s_per_sender_lines_and_led_follow_what_it_heard() {
    // Five still robots around the counter, a sixth out of range.
    let points = [[0.0, 0.0], [4.0, 0.0], [0.0, 4.0], [-4.0, 0.0], [0.0, -4.0], [5.0, 5.0], [15.0, 0.0]];
    let mut programs = vec![program("counter.c", &[("PER_SENDER", "1")])];
    programs.extend((0..6).map(|_| program("still.c", &[])));
    let mut e = swarm_of(&programs, &points);
    let lines: Vec<String> = serial(&mut e, 3).into_iter().map(|(_, l)| l).collect();
    // Per window: the summary, then a line per sender.
    assert_eq!(lines.len(), 3 * 6, "{lines:#?}");
    for (w, chunk) in lines.chunks(6).enumerate() {
        let (window, robots, messages) = summary(&chunk[0]);
        assert_eq!((window, robots), (w as u64, 5), "{chunk:?}");
        let mut senders = Vec::new();
        let mut total = 0;
        for line in &chunk[1..] {
            let f: Vec<&str> = line.split(' ').collect();
            assert_eq!((f[0], f[1], f[2], f[4]), ("window", &*w.to_string(), "robot", "messages"), "{line}");
            senders.push(f[3].parse::<u32>().unwrap());
            let n: u64 = f[5].parse().unwrap();
            assert!((16..=18).contains(&n), "{line}");
            total += n;
        }
        senders.sort();
        assert_eq!(senders, [1, 2, 3, 4, 5], "robot 6 is out of range");
        assert_eq!(total, messages);
    }
    // 5 robots: green (4-7); with bins of 2, blue (4-5).
    assert_eq!(led(&e, 0), Led::Green);
    programs[0] = program("counter.c", &[("LED_BIN", "2")]);
    let mut e = swarm_of(&programs, &points);
    serial(&mut e, 1);
    assert_eq!(led(&e, 0), Led::Blue);
}

#[test]
fn the_counter_with_beacon_follows_the_beacon_s_windows() {
    // The beacon's windows of 400 loops (WINDOW_CENTITICKS 12772), the
    // counter's own clock of 800: with BEACON the counter prints twice as
    // many windows, each with half the messages.
    let points = [[0.0, 0.0], [5.0, 0.0], [-5.0, 0.0]];
    let programs = [
        program("counter.c", &[("BEACON", "1")]),
        program("beacon.c", &[("WINDOW_CENTITICKS", "12772")]),
        program("still.c", &[]),
    ];
    let mut e = swarm_of(&programs, &points);
    // 1601 loops: the number 4 arrives about loop 1600, possibly after.
    let windows: Vec<(u64, u64, u64)> = serial(&mut e, 2).iter().map(|(_, l)| summary(l)).collect();
    let numbers: Vec<u64> = windows.iter().map(|w| w.0).collect();
    assert!(numbers == [0, 1, 2] || numbers == [0, 1, 2, 3], "{windows:?}");
    assert!(windows.iter().all(|&(_, robots, messages)| robots == 1 && (7..=10).contains(&messages)), "{windows:?}");
}

/// Robot `id`'s gradient value (the first two bytes of its user data).
fn value(e: &Emulator<CRobot>, id: u32) -> u16 {
    let d = controller(e, id).userdata();
    u16::from_le_bytes([d[0], d[1]])
}

/// Ten robots on a line `spacing` cm apart and one far from them, running
/// gradient.c with `pairs`, after 3000 loops.
fn gradient_line(spacing: f64, pairs: &[(&str, &str)]) -> Emulator<CRobot> {
    let mut points: Vec<[f64; 2]> = (0..10).map(|i| [-27.0 + spacing * i as f64, 0.0]).collect();
    points.push([0.0, 30.0]);
    let gradient = program("gradient.c", pairs);
    let mut e = swarm_of(&vec![gradient; 11], &points);
    for _ in 0..3000 {
        e.step();
    }
    e
}

#[test]
fn gradient_values_are_hop_counts_and_the_led_shows_them() {
    // 6 cm apart, range 10 cm: each robot hears only its neighbours.
    let e = gradient_line(6.0, &[]);
    let values: Vec<u16> = (0..10).map(|id| value(&e, id)).collect();
    assert_eq!(values, [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]);
    let leds: Vec<Led> = (0..10).map(|id| led(&e, id)).collect();
    use Led::{Blue, Green, Red, White};
    assert_eq!(leds, [White, Red, Green, Blue, Red, Green, Blue, Red, Green, Blue]);
    // The robot out of everyone's range has no value and its LED is off.
    assert_eq!((value(&e, 10), led(&e, 10)), (0xffff, Led::Off));
    // The seed elsewhere: hops to robot 3.
    let e = gradient_line(6.0, &[("SEED_UID", "3")]);
    let values: Vec<u16> = (0..10).map(|id| value(&e, id)).collect();
    assert_eq!(values, [3, 2, 1, 0, 1, 2, 3, 4, 5, 6]);
}

#[test]
fn gradient_max_mm_sets_the_hop_length() {
    // 4 cm apart: robots 8 cm apart hear each other too, so by default a hop
    // spans two places; with GRADIENT_MAX_MM = 50 only the neighbours count.
    let e = gradient_line(4.0, &[]);
    assert_eq!((0..10).map(|id| value(&e, id)).collect::<Vec<u16>>(), [0, 1, 1, 2, 2, 3, 3, 4, 4, 5]);
    let e = gradient_line(4.0, &[("GRADIENT_MAX_MM", "50")]);
    assert_eq!((0..10).map(|id| value(&e, id)).collect::<Vec<u16>>(), [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]);
}

#[test]
fn still_robots_stay_put_unlit_and_broadcast_their_id() {
    let points = [[0.0, 0.0], [5.0, 0.0]];
    let programs = [program("still.c", &[]), listener()];
    let mut e = swarm_of(&programs, &points);
    let start = e.bodies().position(e.bodies().slot(0));
    for _ in 0..47 * 10 {
        e.step();
    }
    assert_eq!(e.bodies().position(e.bodies().slot(0)), start);
    assert_eq!(led(&e, 0), Led::Off);
    assert_eq!(controller(&e, 0).observed_state(), 0);
    assert!((9..=11).contains(&u16_global(&e, 1, "messages")));
    assert_eq!(u16_global(&e, 1, "beacon_format"), 0);
    assert_eq!(u16_global(&e, 1, "last_sender"), 0);
}

/// Building `file` with `pairs` fails; the compiler's message.
fn refused(file: &str, pairs: &[(&str, &str)]) -> String {
    let source = Source { files: vec![robots().join(file)], defines: defines(pairs) };
    match build(&source) {
        Err(KilolibError::Compile { message, .. }) => message,
        other => panic!("{file} with {pairs:?}: {:?}", other.map(|b| b.library)),
    }
}

/// `-D` pairs.
type Defines = &'static [(&'static str, &'static str)];

/// Bad defines: (program, defines, what the message must hold).
const BAD: &[(&str, Defines, &str)] = &[
    ("bee.c", &[("LAMBDA", "0.6")], "LAMBDA = 0.6: interdependence lambda in whole percent, allowed 0..100"),
    ("bee.c", &[("LAMBDA", "600")], "LAMBDA = 600: interdependence lambda in whole percent, allowed 0..100"),
    ("bee.c", &[("LAMBDA", "-5")], "LAMBDA = -5: interdependence lambda in whole percent, allowed 0..100"),
    ("bee.c", &[("PI_1", "0.3")], "PI_1 = 0.3: discovery probability of site 1 in whole percent, allowed 0..100"),
    ("bee.c", &[("PI_2", "101")], "PI_2 = 101: discovery probability of site 2"),
    ("bee.c", &[("PI_1", "70"), ("PI_2", "40")], "PI_1 + PI_2 = 70 + 40: discovery probabilities"),
    (
        "bee.c",
        &[("DANCE_1", "0")],
        "DANCE_1 = 0: dance duration (quality) of site 1 in decision windows, allowed 1..255",
    ),
    ("bee.c", &[("DANCE_2", "256")], "DANCE_2 = 256: dance duration"),
    ("bee.c", &[("DANCE_2", "7.5")], "DANCE_2 = 7.5: dance duration"),
    ("bee.c", &[("WINDOW_CENTITICKS", "0")], "WINDOW_CENTITICKS = 0: decision window in 1/100 kilo_ticks"),
    ("bee.c", &[("MAX_DISTANCE_MM", "256")], "MAX_DISTANCE_MM = 256: acceptance distance in mm"),
    ("bee.c", &[("MAX_HEARD", "0")], "MAX_HEARD = 0: distinct senders remembered per window, allowed 1..255"),
    ("bee.c", &[("BEACON", "1"), ("BEACON_UID", "-1")], "BEACON_UID = -1: kilo_uid of the beacon robot"),
    ("botsseen.c", &[("LAMBDA", "0.6")], "LAMBDA = 0.6: interdependence"),
    ("beacon.c", &[("WINDOW_CENTITICKS", "0")], "WINDOW_CENTITICKS = 0: decision window"),
    ("counter.c", &[("LED_BIN", "0")], "LED_BIN = 0: robots per LED colour bin, allowed 1..63"),
    ("counter.c", &[("MAX_SENDERS", "300")], "MAX_SENDERS = 300: distinct senders"),
    ("gradient.c", &[("GRADIENT_MAX_MM", "1000")], "GRADIENT_MAX_MM = 1000: neighbour distance in mm"),
    ("gradient.c", &[("SEED_UID", "65536")], "SEED_UID = 65536: kilo_uid of the robot that holds 0"),
];

#[test]
fn a_define_out_of_its_range_stops_the_build_naming_it_the_value_and_the_range() {
    for (file, pairs, expect) in BAD {
        let message = refused(file, pairs);
        assert!(message.contains(expect), "{file} with {pairs:?}:\n{message}");
    }
    // The ends of the ranges build.
    program("bee.c", &[("LAMBDA", "100"), ("PI_1", "100"), ("PI_2", "0"), ("DANCE_1", "1"), ("DANCE_2", "255")]);
    program("bee.c", &[("LAMBDA", "0"), ("MAX_DISTANCE_MM", "0"), ("MAX_HEARD", "255"), ("WINDOW_CENTITICKS", "1")]);
}

#[test]
fn avr_gcc_stops_the_robot_build_with_the_same_messages() {
    if std::process::Command::new("avr-gcc").arg("--version").output().is_err() {
        eprintln!("skipped: avr-gcc is not installed");
        return;
    }
    let include = Path::new(env!("CARGO_MANIFEST_DIR")).join("c/include");
    for (file, pairs, expect) in BAD {
        let mut cmd = std::process::Command::new("avr-gcc");
        cmd.args(["-mmcu=atmega328p", "-Os", "-funsigned-char", "-funsigned-bitfields", "-fpack-struct"])
            .args(["-fshort-enums", "-Wall", "-Wextra", "-c", "-o", "/dev/null", "-I"])
            .arg(&include)
            .arg(robots().join(file));
        for (k, v) in *pairs {
            cmd.arg(format!("-D{k}={v}"));
        }
        let out = cmd.output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && stderr.contains(expect), "{file} with {pairs:?}:\n{stderr}");
    }
}
