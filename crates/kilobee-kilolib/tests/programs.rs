//! C programs in the emulator: building, per-robot memory, load errors,
//! kilolib's semantics (messages, motors, serial port, botinfo), and exact
//! results of deterministic programs.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use kilobee_kilobots::controller::{Controller, Motion};
use kilobee_kilobots::emulator::Emulator;
use kilobee_kilobots::params::Params;
use kilobee_kilobots::record::{Collect, Plan, RecordError, record};
use kilobee_kilobots::swarm;
use kilobee_kilolib::KilolibError;
use kilobee_kilolib::compile::{Source, build};
use kilobee_kilolib::program::{CRobot, Program};
use kilobee_space::Arena;

fn programs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/programs")
}

fn scratch(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kilobee-kilolib-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{name}.c"));
    std::fs::write(&file, text).unwrap();
    file
}

fn load(file: PathBuf) -> Result<Arc<Program>, KilolibError> {
    Program::load(&build(&Source { files: vec![file], defines: vec![] })?.library)
}

/// Robots of `program` at fixed positions, every message received, no noise.
fn still_swarm(program: &Arc<Program>, points: &[[f64; 2]], seed: u64) -> Emulator<CRobot> {
    let mut params = Params::default();
    params.ir.success = 1.0;
    params.ir.distance_noise = 0.0;
    let arena = Arena::new(40.0, 3.3).unwrap();
    let loop_s = params.robot.loop_s;
    swarm::programs(points.len() as u64, &arena, Some(points), &params, seed, 0, |_| {
        CRobot::new(program.clone(), loop_s, [0, 0, 1, 2, 0, 0, 0, 0])
    })
    .unwrap()
}

fn gradient() -> Arc<Program> {
    load(programs().join("gradient.c")).unwrap()
}

/// Robot `id`'s user data.
fn userdata(e: &Emulator<CRobot>, id: u32) -> Vec<u8> {
    e.controllers()[e.bodies().slot(id)].userdata().to_vec()
}

#[test]
fn a_hop_count_gradient_reaches_exactly_the_hop_distances() {
    // Ten still robots 6 cm apart on a line, IR range 10 cm: each hears only
    // its neighbours, so robot i ends i hops from robot 0.
    let points: Vec<[f64; 2]> = (0..10).map(|i| [-27.0 + 6.0 * i as f64, 0.0]).collect();
    let mut e = still_swarm(&gradient(), &points, 1);
    for _ in 0..3000 {
        e.step();
    }
    for id in 0..10u32 {
        let d = userdata(&e, id);
        assert_eq!((d[0], d[5]), (id as u8, 1), "robot {id}: {d:?}");
    }
    // The LED shows the parity of the hop count: red at the source.
    let states: Vec<u8> = (0..10).map(|id| e.controllers()[e.bodies().slot(id)].observed_state()).collect();
    assert_eq!(states, [0, 1, 2, 1, 2, 1, 2, 1, 2, 1]);
}

#[test]
fn message_crc_is_crc_ccitt_of_data_and_type() {
    // Reference: the bitwise reflected CRC (polynomial 0x8408, initial 0xffff)
    // of "123456789" followed by the type byte 0.
    let mut crc: u16 = 0xffff;
    for &b in b"123456789\0" {
        crc ^= u16::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 { (crc >> 1) ^ 0x8408 } else { crc >> 1 };
        }
    }
    let e = still_swarm(&gradient(), &[[0.0, 0.0]], 1);
    let d = userdata(&e, 0);
    assert_eq!(u16::from_le_bytes([d[6], d[7]]), crc);
}

#[test]
fn rand_soft_is_pinned_and_differs_between_robots() {
    // Pinned: changing the host's generator or its seeding changes these.
    let e = still_swarm(&gradient(), &[[0.0, 0.0], [10.0, 0.0]], 5);
    let (a, b) = (userdata(&e, 0), userdata(&e, 1));
    assert_eq!(&a[1..5], PINNED);
    assert_ne!(&a[1..5], &b[1..5]);
}

const PINNED: &[u8] = &[241, 142, 114, 137];

#[test]
fn two_threads_running_the_same_program_do_not_disturb_each_other() {
    let points: Vec<[f64; 2]> = (0..10).map(|i| [-27.0 + 6.0 * i as f64, 0.0]).collect();
    let program = gradient();
    let run = |loops: usize| {
        let mut e = still_swarm(&program, &points, 3);
        let mut trace = Vec::new();
        for l in 0..loops {
            e.step();
            if l % 50 == 0 {
                trace.push((0..10).map(|id| userdata(&e, id)[0]).collect::<Vec<u8>>());
            }
        }
        trace
    };
    let alone = run(800);
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(|| run(800));
        let b = s.spawn(|| run(800));
        (a.join().unwrap(), b.join().unwrap())
    });
    assert_eq!(a, alone);
    assert_eq!(b, alone);
}

#[test]
fn a_swarm_handed_to_another_thread_reports_a_fault_rather_than_use_a_foreign_image() {
    // Each robot's memory image belongs to the copy of the library on the
    // thread that booted it: moved to another thread, a robot stops with the
    // reason and the recording ends, rather than run in another copy.
    let points: Vec<[f64; 2]> = (0..4).map(|i| [-9.0 + 6.0 * i as f64, 0.0]).collect();
    let mut e = still_swarm(&gradient(), &points, 3);
    e.step();
    let mut e = std::thread::spawn(move || {
        e.step();
        e
    })
    .join()
    .unwrap();
    let err = record(&mut e, &Plan::windows(2, 10, 1), &mut Collect::default()).unwrap_err();
    let RecordError::Program { fault, .. } = &err else { panic!("{err}") };
    assert!(matches!(fault.downcast_ref::<KilolibError>(), Some(KilolibError::ForeignThread { .. })), "{err}");
}

#[test]
fn a_program_whose_library_cannot_be_copied_for_a_thread_stops_the_recording() {
    // Each thread runs its own copy of the library, made on first use: with
    // the library gone after loading, the first robot's setup cannot make
    // one, and the recording ends with the reason instead of a panic.
    let file = scratch(
        "vanishing",
        "#include <kilolib.h>\nstatic void loop(void) { set_motors(1, 1); }\nint main(void) { kilo_start(0, loop); return 0; }\n",
    );
    let lib = build(&Source { files: vec![file], defines: vec![] }).unwrap().library;
    let program = Program::load(&lib).unwrap();
    std::fs::remove_file(&lib).unwrap();
    let mut e = still_swarm(&program, &[[0.0, 0.0], [8.0, 0.0]], 1);
    let err = record(&mut e, &Plan::windows(2, 10, 1), &mut Collect::default()).unwrap_err();
    let RecordError::Program { robot, fault } = &err else { panic!("{err}") };
    assert_eq!(*robot, 0);
    let fault = fault.downcast_ref::<KilolibError>();
    assert!(
        matches!(fault, Some(KilolibError::ThreadCopy { file, .. }) if *file == lib.display().to_string()),
        "{err}"
    );
    // Its robots stand still rather than run the program (it drives straight).
    assert!((0..2).all(|k| e.bodies().motion(k) == Motion::Stop));
}

#[test]
fn a_runtime_whose_shared_struct_differs_from_rust_s_is_refused_on_load() {
    // host.c with one more per-site count than layout.rs: every offset
    // after the array moves, and the struct grows.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let host = std::fs::read_to_string(root.join("c/host.c")).unwrap();
    let changed = host.replace("uint16_t per_site[8];", "uint16_t per_site[9];");
    assert_ne!(changed, host);
    let program = scratch(
        "layout",
        "#include <kilolib.h>\nstatic void loop(void) {}\nint main(void) { kilo_start(0, loop); return 0; }\n",
    );
    let dir = program.parent().unwrap();
    let lib = dir.join("layout.so");
    // Built as compile::build does, with the given runtime.
    let build_with = |host: &str| {
        std::fs::write(dir.join("host.c"), host).unwrap();
        let cc = std::env::var("CC").ok().filter(|c| !c.trim().is_empty()).unwrap_or_else(|| "cc".into());
        let out = std::process::Command::new(cc)
            .args(["-std=gnu11", "-O2", "-fPIC", "-shared", "-w", "-DSIMULATOR", "-DKILOBEE_HOST", "-I"])
            .arg(root.join("c/include"))
            .arg(&program)
            .arg(dir.join("host.c"))
            .arg("-o")
            .arg(&lib)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        Program::load(&lib)
    };
    let e = build_with(&changed).unwrap_err();
    assert_eq!(e, KilolibError::Layout { item: "sizeof(kilobee_host_t)".into(), c: 104, rust: 96 }, "{e}");
    assert!(build_with(&host).is_ok(), "the unchanged runtime loads");
}

#[test]
fn the_walk_moves_every_robot_and_keeps_them_apart() {
    let program = load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/walk.c")).unwrap();
    let params = Params::default();
    let arena = Arena::new(20.0, 3.3).unwrap();
    let mut e = swarm::programs(20, &arena, None, &params, 2, 0, |_| {
        CRobot::new(program.clone(), 0.0103, [0, 0, 1, 2, 0, 0, 0, 0])
    })
    .unwrap();
    // Path length per robot over 31 s: at 0.9 cm/s a robot that walks covers
    // centimetres even if it ends near where it started.
    let by_id = |e: &Emulator<CRobot>| {
        let mut p = vec![[0.0; 2]; 20];
        for (k, &id) in e.bodies().ids().iter().enumerate() {
            p[id as usize] = e.bodies().position(k);
        }
        p
    };
    let mut last = by_id(&e);
    let mut path = [0.0f64; 20];
    let mut turned = [false; 20];
    for _ in 0..3000 {
        e.step();
        let now = by_id(&e);
        for i in 0..20 {
            path[i] += (now[i][0] - last[i][0]).hypot(now[i][1] - last[i][1]);
        }
        for (k, &id) in e.bodies().ids().iter().enumerate() {
            turned[id as usize] |= matches!(e.bodies().motion(k), Motion::Left | Motion::Right);
        }
        last = now;
    }
    for id in 0..20 {
        assert!(path[id] > 5.0 && turned[id], "robot {id}: path {} cm, turned {}", path[id], turned[id]);
        assert!(last[id][0].hypot(last[id][1]) <= 20.0 - 1.65 + 0.01);
    }
}

#[test]
fn compile_errors_are_refused_with_the_compiler_s_message() {
    let broken = scratch("broken", "#include <kilolib.h>\nint main(void) { return missing; }\n");
    let e = load(broken).unwrap_err();
    assert!(matches!(&e, KilolibError::Compile { message, .. } if message.contains("missing")), "{e}");
}

#[test]
fn botsseen_shows_the_count_of_robots_detected_as_a_colour_bin() {
    // LED states mapped so that the observed state is the colour bin
    // (red 0-3 -> 0, green 4-7 -> 1, blue 8-11 -> 2, white 12+ -> 3; off -> 9).
    let robots = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    // Two programs of one folder share their neighbours, not their library.
    let lib = |f: &str| build(&Source { files: vec![robots.join(f)], defines: vec![] }).unwrap().library;
    assert_ne!(lib("botsseen.c"), lib("walk.c"));
    let program = load(robots.join("botsseen.c")).unwrap();
    let params = Params::default();
    let arena = Arena::new(15.0, 3.3).unwrap();
    let mut e = swarm::programs(35, &arena, None, &params, 6, 0, |i| {
        CRobot::new(program.clone(), params.robot.loop_s, [9, 0, 1, 2, 3, 0, 0, 0]).with_initial_state((i % 3) as u8)
    })
    .unwrap();
    let mut bins = [0u32; 4];
    for l in 0..8000 {
        e.step();
        if l % 50 != 0 {
            continue;
        }
        for c in e.controllers() {
            // bee.c's user data: site, then the count of the last window.
            let (site, detected) = (c.userdata()[0], c.userdata()[1]);
            let expect = if site == 0 { (detected / 4).min(3) } else { 9 };
            assert_eq!(c.observed_state(), expect, "site {site}, detected {detected}");
            if site == 0 {
                bins[expect as usize] += 1;
            }
        }
    }
    // A dense arena (35 robots in R = 15 cm) shows more than one bin.
    assert!(bins.iter().filter(|&&b| b > 0).count() >= 2, "{bins:?}");
}

#[test]
fn bees_follow_the_beacon_and_leave_it_out_of_their_counts() {
    // Everyone hears everyone (range 100 cm, success 1, no distance filter) and
    // nobody commits (lambda = 0, no discovery): each window every bee hears
    // the 18 other bees, never the beacon (robot 0), and its windows end only
    // when the beacon's number reaches it.
    let robots = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    let defines = |beacon: bool| {
        let mut d: Vec<(String, String)> =
            [("LAMBDA", "0"), ("PI_1", "0"), ("PI_2", "0"), ("MAX_DISTANCE_MM", "255"), ("BEACON", "1")]
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect();
        if beacon {
            d.push(("BEACON_UID".into(), "0".into()));
        }
        d
    };
    let run = |beacon: bool| {
        let source = Source { files: vec![robots.join("bee.c")], defines: defines(beacon) };
        let program = Program::load(&build(&source).unwrap().library).unwrap();
        let mut params = Params::default();
        params.ir.range = 100.0;
        params.ir.success = 1.0;
        let arena = Arena::new(15.0, 3.3).unwrap();
        let mut e = swarm::programs(20, &arena, None, &params, 8, 0, |_| {
            CRobot::new(program.clone(), params.robot.loop_s, [0, 0, 1, 2, 0, 0, 0, 0])
        })
        .unwrap();
        let mut found = Vec::new();
        // Six windows and a broadcast period (47 loops) for the last number
        // to arrive.
        for _ in 0..=6 * 800 + 60 {
            e.step();
            let (controllers, bodies) = e.controllers_and_bodies();
            for (k, c) in controllers.iter_mut().enumerate() {
                if let Some(d) = kilobee_kilobots::record::Recorded::detection(c) {
                    found.push((bodies.id(k), d));
                }
            }
        }
        found
    };
    let with_beacon = run(true);
    assert!(with_beacon.iter().all(|(id, _)| *id != 0), "the beacon reports no detections");
    assert!(with_beacon.iter().all(|(_, d)| d.detected == 18), "{:?}", &with_beacon[..3]);
    for id in 1..20u32 {
        let windows: Vec<u64> = with_beacon.iter().filter(|(r, _)| *r == id).map(|(_, d)| d.window).collect();
        assert_eq!(windows, [0, 1, 2, 3, 4, 5], "robot {id}");
    }
    // Without a beacon no window ever ends.
    assert!(run(false).is_empty());
}

#[test]
fn every_shipped_program_builds_and_loads_in_the_emulator() {
    let robots = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    let mut names = Vec::new();
    for entry in std::fs::read_dir(&robots).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|x| x == "c") {
            let program = load(path.clone()).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            // Every robot of a small swarm runs setup and a window of loops.
            let mut e = still_swarm(&program, &[[0.0, 0.0], [8.0, 0.0], [0.0, 8.0]], 1);
            for _ in 0..800 {
                e.step();
            }
            names.push(path.file_name().unwrap().to_string_lossy().into_owned());
        }
    }
    names.sort();
    assert_eq!(
        names,
        [
            "beacon.c",
            "bee.c",
            "botsseen.c",
            "counter.c",
            "distance.c",
            "gradient.c",
            "messages.c",
            "relay.c",
            "still.c",
            "timing.c",
            "walk.c"
        ]
    );
}

/// Robot `id`'s global `name`.
fn global(e: &Emulator<CRobot>, id: u32, name: &str) -> Vec<u8> {
    e.controllers()[e.bodies().slot(id)].global(name).unwrap_or_else(|| panic!("no global {name}"))
}

fn u16_of(bytes: &[u8]) -> u16 {
    u16::from_le_bytes([bytes[0], bytes[1]])
}

#[test]
fn plain_globals_and_statics_are_each_robot_s_own() {
    // A program for the real robots: its state in globals and a static.
    let file = scratch(
        "counter",
        "#include <kilolib.h>\nuint16_t count;\nstatic uint8_t seen_uid;\n\
         static void setup(void) { seen_uid = (uint8_t)kilo_uid; if (kilo_uid == 0) count = 1000; }\n\
         static void loop(void) { count++; set_color(seen_uid ? RGB(0, 1, 0) : RGB(1, 0, 0)); }\n\
         int main(void) { kilo_init(); kilo_start(setup, loop); return 0; }\n",
    );
    let program = load(file).unwrap();
    let mut e = still_swarm(&program, &[[0.0, 0.0], [8.0, 0.0], [0.0, 8.0]], 1);
    for _ in 0..50 {
        e.step();
    }
    assert_eq!(u16_of(&global(&e, 0, "count")), 1050);
    for id in 1..3 {
        assert_eq!(u16_of(&global(&e, id, "count")), 50, "robot {id}");
        assert_eq!(global(&e, id, "seen_uid"), [id as u8]);
    }
    // kilolib's globals are the robot's too.
    assert_eq!(u16_of(&global(&e, 2, "kilo_uid")), 2);
    assert!(program.footprint() >= 8, "{}", program.footprint());
}

#[test]
fn main_runs_per_robot_with_its_image_so_kilolib_calls_before_kilo_start_work() {
    let file = scratch(
        "main_calls",
        "#include <kilolib.h>\nuint8_t first;\nstatic void loop(void) {}\n\
         int main(void) { kilo_init(); set_color(RGB(0, 0, 1)); first = rand_hard(); kilo_start(0, loop); return 0; }\n",
    );
    let e = still_swarm(&load(file).unwrap(), &[[0.0, 0.0], [8.0, 0.0], [0.0, 8.0]], 2);
    // Blue: state 2, on every robot from the first loop.
    assert!(e.controllers().iter().all(|c| c.observed_state() == 2));
    let firsts: Vec<u8> = (0..3).map(|id| global(&e, id, "first")[0]).collect();
    assert!(firsts.iter().any(|&f| f != firsts[0]), "each robot's own generator: {firsts:?}");
}

#[test]
fn a_kilombo_botinfo_buffer_is_each_robot_s_own_and_its_text_is_recorded() {
    let file = scratch(
        "botinfo",
        "#include <kilombo.h>\ntypedef struct { uint16_t loops; } USERDATA;\nREGISTER_USERDATA(USERDATA)\n\
         #ifdef SIMULATOR\n#include <stdio.h>\nstatic char botinfo_buffer[10000];\n\
         static char *botinfo(void) { snprintf(botinfo_buffer, sizeof botinfo_buffer, \"robot %u, %u loops\", kilo_uid, mydata->loops); return botinfo_buffer; }\n#endif\n\
         static void loop(void) { mydata->loops++; }\n\
         int main(void) { kilo_init(); SET_CALLBACK(botinfo, botinfo); kilo_start(0, loop); return 0; }\n",
    );
    let program = load(file).unwrap();
    assert!(program.footprint() >= 10_000, "{}", program.footprint());
    let mut e = still_swarm(&program, &[[0.0, 0.0], [8.0, 0.0]], 1);
    let mut plan = Plan::windows(2, 10, 1);
    plan.trajectory_every = 5;
    let mut seen = Collect::default();
    record(&mut e, &plan, &mut seen).unwrap();
    let at_5: Vec<&(u32, u64, String)> = seen.botinfo.iter().filter(|b| b.1 == 5).collect();
    assert_eq!(at_5.len(), 2, "{:?}", seen.botinfo);
    assert_eq!(at_5[0].2, "robot 0, 6 loops");
    assert_eq!(at_5[1].2, "robot 1, 6 loops");
}

#[test]
fn what_a_robot_prints_through_debug_h_is_its_serial_log_line_by_line() {
    let long = "x".repeat(300);
    let file = scratch(
        "serial",
        &format!(
            "#define DEBUG\n#include <kilolib.h>\n#include <debug.h>\nstatic uint8_t n;\n\
             static void loop(void) {{ if (n < 3) printf(\"robot %u line %u\\n\", kilo_uid, n); \
             if (n == 3) {{ printf(\"half \"); printf(\"a line\\n\"); puts(\"{long}\"); printf(\"never ended\"); }} n++; }}\n\
             int main(void) {{ kilo_init(); debug_init(); kilo_start(0, loop); return 0; }}\n"
        ),
    );
    let mut e = still_swarm(&load(file).unwrap(), &[[0.0, 0.0], [8.0, 0.0]], 1);
    let mut seen = Collect::default();
    record(&mut e, &Plan::windows(2, 10, 1), &mut seen).unwrap();
    let mut expect = Vec::new();
    for l in 0..3u64 {
        for r in 0..2u32 {
            expect.push((r, l, format!("robot {r} line {l}")));
        }
    }
    for r in 0..2u32 {
        expect.push((r, 3, "half a line".to_string()));
        expect.push((r, 3, "x".repeat(kilobee_kilolib::program::SERIAL_LINE)));
    }
    assert_eq!(seen.serial, expect);
}

#[test]
fn without_debug_printf_is_defined_away_as_on_the_robot() {
    let file = scratch(
        "quiet",
        "#include <kilolib.h>\n#include <debug.h>\nstatic void loop(void) { printf(\"nothing %u\\n\", kilo_uid); }\n\
         int main(void) { kilo_init(); debug_init(); kilo_start(0, loop); return 0; }\n",
    );
    let mut e = still_swarm(&load(file).unwrap(), &[[0.0, 0.0]], 1);
    let mut seen = Collect::default();
    record(&mut e, &Plan::windows(2, 10, 1), &mut seen).unwrap();
    assert!(seen.serial.is_empty(), "{:?}", seen.serial);
}

#[test]
fn a_misspelt_function_is_named_at_link_time_and_a_program_without_main_is_told_so() {
    let typo = scratch(
        "typo",
        "#include <kilolib.h>\nstatic void loop(void) { set_colour(RGB(1, 0, 0)); }\n\
         int main(void) { kilo_start(0, loop); return 0; }\n",
    );
    let e = build(&Source { files: vec![typo.clone()], defines: vec![] }).unwrap_err();
    assert_eq!(
        e,
        KilolibError::Undefined { symbols: vec!["set_colour".into()], files: typo.display().to_string() },
        "{e}"
    );
    assert!(e.to_string().contains("docs/emulator.md"), "{e}");
    let headless =
        scratch("headless", "#include <kilolib.h>\nvoid loop(void) {}\nvoid setup(void) { kilo_start(0, loop); }\n");
    let e = build(&Source { files: vec![headless.clone()], defines: vec![] }).unwrap_err();
    assert_eq!(e, KilolibError::NoMain { files: headless.display().to_string() }, "{e}");
}

#[test]
fn a_thread_local_variable_is_refused_with_its_name() {
    let file = scratch(
        "tls",
        "#include <kilolib.h>\nstatic __thread uint8_t mine;\nstatic void loop(void) { mine++; set_color(mine); }\n\
         int main(void) { kilo_start(0, loop); return 0; }\n",
    );
    let e = load(file).unwrap_err();
    assert!(
        matches!(&e, KilolibError::ThreadLocal { symbol } if symbol.contains("mine") || symbol.starts_with(".t")),
        "{e}"
    );
}

#[test]
fn messages_with_a_wrong_crc_or_a_system_type_never_reach_message_rx_and_the_type_travels() {
    // Robot 0 sends in turn a GPS message, one with a wrong CRC and a RESET
    // (a system type with the right CRC); the others count what arrives.
    let file = scratch(
        "types",
        "#include <kilolib.h>\nstatic message_t m;\nstatic uint8_t turn;\nuint16_t gps, bad, system_, normal;\n\
         static message_t *tx(void) {\n  if (kilo_uid != 0) return 0;\n  turn = (uint8_t)((turn + 1) % 3);\n\
           m.data[0] = turn;\n  m.type = turn == 2 ? RESET : GPS;\n  m.crc = message_crc(&m) ^ (turn == 1 ? 1 : 0);\n  return &m;\n}\n\
         static void rx(message_t *msg, distance_measurement_t *d) {\n  (void)d;\n\
           if (msg->data[0] == 1) bad++;\n  else if (msg->type >= BOOT) system_++;\n  else if (msg->type == GPS) gps++;\n  else normal++;\n}\n\
         static void loop(void) {}\n\
         int main(void) { kilo_init(); kilo_message_tx = tx; kilo_message_rx = rx; kilo_start(0, loop); return 0; }\n",
    );
    let mut e = still_swarm(&load(file).unwrap(), &[[0.0, 0.0], [6.0, 0.0], [0.0, 6.0]], 1);
    for _ in 0..47 * 30 {
        e.step();
    }
    for id in 1..3 {
        let count = |name: &str| u16_of(&global(&e, id, name));
        assert!(count("gps") >= 8, "robot {id}: {}", count("gps"));
        assert_eq!((count("bad"), count("system_"), count("normal")), (0, 0, 0), "robot {id}");
    }
}

#[test]
fn warnings_are_reported_and_avr_gcc_shows_what_a_16_bit_int_does() {
    let file = scratch(
        "overflow",
        "#include <kilolib.h>\nstatic void loop(void) {\n  int unused;\n  int t = kilo_ticks;\n\
           if (t * 100 > 40000) set_color(RGB(0, 1, 0));\n}\n\
         int main(void) { kilo_init(); kilo_start(0, loop); return 0; }\n",
    );
    let b = build(&Source { files: vec![file], defines: vec![] }).unwrap();
    assert!(b.warnings.contains("unused variable"), "{}", b.warnings);
    let notes = b.notes();
    assert!(notes.iter().any(|n| n.contains("unused variable")), "{notes:?}");
    match &b.avr {
        Some(avr) => {
            assert!(avr.warnings.contains("always false"), "{}", avr.warnings);
            assert!(avr.compiled && avr.flash > 0, "{avr:?}");
            assert!(notes.iter().any(|n| n.contains("always false")), "{notes:?}");
        }
        None => eprintln!("note: avr-gcc is not installed: the ATmega328P check was skipped"),
    }
    // A cached build says the same again.
    let again = build(&Source {
        files: b.inputs.iter().filter(|f| f.ends_with("overflow.c")).cloned().collect(),
        defines: vec![],
    })
    .unwrap();
    assert_eq!(again.warnings, b.warnings);
    assert_eq!(again.avr, b.avr);
}

#[test]
fn static_data_beyond_the_robot_s_sram_is_noted_when_avr_gcc_is_installed() {
    let file = scratch(
        "big",
        "#include <kilolib.h>\nuint8_t table[3000];\n#ifdef SIMULATOR\nstatic char log_buffer[20000];\n#endif\n\
         static void loop(void) { table[kilo_ticks % 3000]++; }\n\
         int main(void) { kilo_init(); kilo_start(0, loop); return 0; }\n",
    );
    let b = build(&Source { files: vec![file], defines: vec![] }).unwrap();
    let Some(avr) = &b.avr else {
        eprintln!("note: avr-gcc is not installed: the SRAM check was skipped");
        return;
    };
    assert!(avr.sram >= 3000 && avr.sram < 20_000, "{avr:?}");
    assert!(b.notes().iter().any(|n| n.contains("2048 B of SRAM")), "{:?}", b.notes());
}

#[test]
fn editing_a_header_outside_the_program_s_folder_rebuilds_and_changes_the_fingerprint() {
    let root = std::env::temp_dir().join(format!("kilobee-kilolib-{}-outside", std::process::id()));
    std::fs::create_dir_all(root.join("common")).unwrap();
    std::fs::create_dir_all(root.join("prog")).unwrap();
    let header = root.join("common/params.h");
    let program = root.join("prog/prog.c");
    std::fs::write(&header, "#define COLOUR RGB(0, 1, 0)\n").unwrap();
    std::fs::write(
        &program,
        "#include <kilolib.h>\n#include \"../common/params.h\"\nstatic void loop(void) { set_color(COLOUR); }\n\
         int main(void) { kilo_start(0, loop); return 0; }\n",
    )
    .unwrap();
    let source = Source { files: vec![program.clone()], defines: vec![] };
    let (first, f1) = (build(&source).unwrap(), kilobee_kilolib::compile::source_fingerprint(&source).unwrap());
    assert!(first.inputs.iter().any(|f| f.ends_with("common/params.h")), "{:?}", first.inputs);
    let state = |lib: &Path| {
        let mut e = still_swarm(&Program::load(lib).unwrap(), &[[0.0, 0.0]], 1);
        e.step();
        e.controllers()[0].observed_state()
    };
    assert_eq!(state(&first.library), 1);
    std::fs::write(&header, "#define COLOUR RGB(0, 0, 1)\n").unwrap();
    let (second, f2) = (build(&source).unwrap(), kilobee_kilolib::compile::source_fingerprint(&source).unwrap());
    assert_ne!(second.library, first.library);
    assert_ne!(f2, f1);
    assert_eq!(state(&second.library), 2);
    // Back as it was: the first build is found again.
    std::fs::write(&header, "#define COLOUR RGB(0, 1, 0)\n").unwrap();
    assert_eq!(build(&source).unwrap().library, first.library);
    assert_eq!(kilobee_kilolib::compile::source_fingerprint(&source).unwrap(), f1);
}

/// How far each robot of a one-robot-per-program run moved in `loops`
/// loops, with the duties `left`, `right` set in setup.
fn moved(left: &str, right: &str, loops: usize) -> f64 {
    let file = scratch(
        &format!("duty-{}-{}", left.replace('_', ""), right.replace('_', "")),
        &format!(
            "#include <kilolib.h>\nstatic void setup(void) {{ spinup_motors(); set_motors({left}, {right}); }}\n\
             static void loop(void) {{}}\nint main(void) {{ kilo_init(); kilo_start(setup, loop); return 0; }}\n"
        ),
    );
    let program = load(file).unwrap();
    let e = &mut still_swarm(&program, &[[0.0, 0.0]], 9);
    let start = e.bodies().position(0);
    for _ in 0..loops {
        e.step();
    }
    let end = e.bodies().position(0);
    (end[0] - start[0]).hypot(end[1] - start[1])
}

#[test]
fn a_duty_below_the_stall_leaves_a_robot_still_and_one_above_its_calibration_moves_it_faster() {
    let still = moved("20", "25", 400);
    let calibrated = moved("kilo_straight_left", "kilo_straight_right", 400);
    let faster = moved("120", "120", 400);
    assert_eq!(still, 0.0);
    // 400 loops of 10.3 ms at about 0.9 cm/s.
    assert!(calibrated > 2.5 && calibrated < 5.0, "{calibrated}");
    assert!(faster > 1.5 * calibrated, "{faster} vs {calibrated}");
}

#[test]
fn spinup_motors_leaves_both_motors_at_full_duty_and_delay_advances_the_clock() {
    let file = scratch(
        "spinup",
        "#include <kilolib.h>\nuint32_t before, after;\n\
         static void setup(void) { before = kilo_ticks; spinup_motors(); delay(1000); after = kilo_ticks; }\n\
         static void loop(void) {}\nint main(void) { kilo_init(); kilo_start(setup, loop); return 0; }\n",
    );
    let e = still_swarm(&load(file).unwrap(), &[[0.0, 0.0]], 1);
    let (before, after) = (global(&e, 0, "before"), global(&e, 0, "after"));
    let ticks = |b: &[u8]| u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
    // 1015 ms at 31 ticks per second.
    assert_eq!(ticks(&after) - ticks(&before), 31);
    assert_eq!(e.bodies().motion(0), Motion::Drive { forward: 200, turn: 0 });
}
