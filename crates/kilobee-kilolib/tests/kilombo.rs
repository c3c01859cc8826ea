//! The examples that ship with Kilombo (JIC-CSB/kilombo: gradient, orbit,
//! follow, edge; MIT, tests/programs/kilombo/LICENSE), vendored unchanged,
//! built and run through the crate's public API. Each test checks what the
//! example's own logic implies.
//!
//! They need what programs written for the robots need: every robot its own
//! copy of the program's globals (each example has a writable
//! `botinfo_buffer`, and some a writable colour table), `main` run for each
//! robot with its `kilo_uid`, and `botinfo` recorded (issue 20, items 1-2).

use std::f64::consts::{PI, TAU};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use kilobee_kilobots::controller::Led;
use kilobee_kilobots::emulator::Emulator;
use kilobee_kilobots::params::Params;
use kilobee_kilobots::record::Recorded;
use kilobee_kilobots::swarm;
use kilobee_kilolib::compile::{Source, build};
use kilobee_kilolib::program::{CRobot, Program, led_of};
use kilobee_space::{Arena, Point};

/// Example `name`: every `.c` file of its folder, as its Makefile's SOURCES.
fn example(name: &str) -> Arc<Program> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/programs/kilombo").join(name);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "c"))
        .collect();
    files.sort();
    let lib = build(&Source { files, defines: vec![] }).unwrap_or_else(|e| panic!("{name}: {e}"));
    Program::load(&lib.library).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Robots of `program` at `points` (robot i at points[i]).
fn robots(program: &Arc<Program>, points: &[Point], params: &Params, seed: u64) -> Emulator<CRobot> {
    let arena = Arena::new(60.0, 3.3).unwrap();
    swarm::programs(points.len() as u64, &arena, Some(points), params, seed, 0, |_| {
        CRobot::new(program.clone(), params.robot.loop_s, [0, 1, 2, 3, 4, 5, 6, 7])
    })
    .unwrap()
}

fn position(e: &Emulator<CRobot>, id: u32) -> Point {
    e.bodies().position(e.bodies().slot(id))
}

fn led(e: &Emulator<CRobot>, id: u32) -> Led {
    e.leds()[e.bodies().slot(id)]
}

fn distance(a: Point, b: Point) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Robot `id`'s botinfo text now.
fn botinfo(e: &mut Emulator<CRobot>, id: u32) -> String {
    let k = e.bodies().slot(id);
    Recorded::botinfo(&mut e.controllers_mut()[k]).unwrap_or_else(|| panic!("robot {id} has no botinfo"))
}

/// The lines of a botinfo text, without trailing blanks.
fn lines(text: &str) -> Vec<String> {
    text.lines().map(|l| l.trim_end().to_string()).filter(|l| !l.is_empty()).collect()
}

/// Steps `e` `loops` times, adding up each robot's path (cm, by id).
fn run(e: &mut Emulator<CRobot>, loops: usize, path: &mut [f64], mut each: impl FnMut(&Emulator<CRobot>)) {
    let ids = 0..path.len() as u32;
    let mut last: Vec<Point> = ids.clone().map(|id| position(e, id)).collect();
    for _ in 0..loops {
        e.step();
        for id in ids.clone() {
            let now = position(e, id);
            path[id as usize] += distance(now, last[id as usize]);
            last[id as usize] = now;
        }
        each(e);
    }
}

/// Kilombo's `RGB`, for the examples' colour tables.
fn rgb(r: u8, g: u8, b: u8) -> u8 {
    (r & 3) | ((g & 3) << 2) | ((b & 3) << 4)
}

#[test]
fn gradient_gives_each_robot_its_hop_count_from_robot_0_in_colour_and_botinfo() {
    // Needs issue 20's host: per-robot globals (botinfo_buffer, colors[]) and botinfo recorded.
    // Still robots 6 cm apart on a line, IR range 10 cm, every message
    // received: robot i hears only its neighbours, so it ends i hops from the
    // seed (robot 0, value 0), each value the smallest heard plus one.
    let mut params = Params::default();
    params.ir.success = 1.0;
    params.ir.distance_noise = 0.0;
    let points: Vec<Point> = (0..9).map(|i| [-24.0 + 6.0 * i as f64, 0.0]).collect();
    let program = example("gradient");
    assert!(!program.obstacles_callback, "botinfo, reset and json_state are not obstacles");
    let mut e = robots(&program, &points, &params, 1);
    run(&mut e, 800, &mut [0.0; 9], |_| {});
    // gradient.c's rainbow table, colors[value % 10].
    let colors = [
        rgb(0, 0, 0),
        rgb(2, 0, 0),
        rgb(2, 1, 0),
        rgb(2, 2, 0),
        rgb(1, 2, 0),
        rgb(0, 2, 0),
        rgb(0, 1, 1),
        rgb(0, 0, 1),
        rgb(1, 0, 1),
        rgb(3, 3, 3),
    ];
    for id in 0..9u32 {
        assert_eq!(led(&e, id), led_of(colors[id as usize]), "robot {id}");
    }
    // A robot nobody hears keeps UINT16_MAX.
    let mut lone = robots(&program, &[[0.0, 0.0], [30.0, 0.0]], &params, 1);
    run(&mut lone, 200, &mut [0.0; 2], |_| {});
    assert_eq!(led(&lone, 1), led_of(colors[65535 % 10]));
    for id in 0..9u32 {
        let info = botinfo(&mut e, id);
        assert_eq!(lines(&info), [format!("ID: {id}"), format!("Gradient Value: {id}")], "robot {id}");
    }
    assert_eq!(lines(&botinfo(&mut lone, 1))[1], "Gradient Value: 65535");
}

#[test]
fn orbit_keeps_the_star_still_and_the_planet_circling_it() {
    // Needs issue 20's host: per-robot globals (botinfo_buffer) and botinfo recorded; main per robot (it sets kilo_message_tx for kilo_uid 0 only).
    // Robot 0 (the star) only sends and never drives; robot 1 (the planet)
    // pivots left inside DESIRED_DISTANCE (60 mm) and right outside it, and
    // goes straight when closer than 40 mm: it goes round the star. Bumping
    // into the star may push it, never turn it.
    let params = Params::default();
    let mut e = robots(&example("orbit"), &[[0.0, 0.0], [6.0, 0.0]], &params, 2);
    let heading = e.bodies().heading(e.bodies().slot(0));
    let (mut swept, mut angle, mut far) = (0.0f64, 0.0f64, 0.0f64);
    let mut path = [0.0; 2];
    run(&mut e, 8000, &mut path, |e| {
        let (p, star) = (position(e, 1), position(e, 0));
        let a = (p[1] - star[1]).atan2(p[0] - star[0]);
        swept += (a - angle + 3.0 * PI).rem_euclid(TAU) - PI;
        angle = a;
        far = far.max(distance(p, star));
        assert_eq!(e.bodies().heading(e.bodies().slot(0)), heading, "the star never turns");
    });
    assert_eq!((led(&e, 0), led(&e, 1)), (Led::Off, Led::Red));
    assert!(path[1] > 20.0, "the planet moves: {} cm", path[1]);
    assert!(far < 10.0, "the planet stays in range of the star: up to {far} cm");
    assert!(swept.abs() > PI, "the planet goes round the star: {swept} rad");
    let info = lines(&botinfo(&mut e, 1));
    assert!(info[0] == "ID: 1" && ["State: ORBIT_NORMAL", "State: ORBIT_TOOCLOSE"].contains(&&*info[1]), "{info:?}");
}

#[test]
fn follow_the_leader_builds_a_chain_behind_robot_0_and_the_leader_walks() {
    // Needs issue 20's host: per-robot globals (botinfo_buffer, colorNum[]) and botinfo recorded; mydata set in main (RB_init).
    // Robot 0 leads (white, gradient 0) and walks in cycles; the robot it
    // picks as follower (the nearest outside the chain) takes gradient 1,
    // picks its own, and so on down a line of robots 5 cm apart. A chain
    // member shows colorNum[(gradient - 1) % 10], a robot outside it is dark:
    // robot i, when in the chain, is i-th.
    let params = Params::default();
    let points: Vec<Point> = (0..6).map(|i| [-12.5 + 5.0 * i as f64, 0.0]).collect();
    let mut e = robots(&example("follow"), &points, &params, 3);
    // util.c's colour table.
    let color_num = [
        rgb(2, 0, 1),
        rgb(3, 0, 0),
        rgb(3, 1, 0),
        rgb(2, 2, 0),
        rgb(1, 3, 0),
        rgb(0, 3, 0),
        rgb(0, 2, 2),
        rgb(0, 1, 2),
        rgb(0, 0, 3),
        rgb(1, 0, 2),
    ];
    let (mut samples, mut in_chain) = (0, [0; 6]);
    let mut path = [0.0; 6];
    run(&mut e, 3000, &mut path, |e| {
        if e.ticks() < 500 || e.ticks() % 50 != 0 {
            return;
        }
        samples += 1;
        assert_eq!(led(e, 0), Led::White, "the leader");
        for id in 1..6u32 {
            let own = led_of(color_num[(id as usize - 1) % 10]);
            let now = led(e, id);
            assert!(now == own || now == Led::Off, "robot {id} at loop {}: {now:?}, not {own:?} or off", e.ticks());
            in_chain[id as usize] += usize::from(now == own);
        }
    });
    assert!(path[0] > 3.0, "the leader walks: {} cm", path[0]);
    for (id, &n) in in_chain.iter().enumerate().skip(1) {
        assert!(n * 2 > samples, "robot {id} in the chain {n} of {samples} times");
    }
    for id in 0..6u32 {
        // "state: S  gradient: G  GO" (or WAIT), then the neighbours.
        let info = lines(&botinfo(&mut e, id));
        assert_eq!(info[0], format!("ID: {id}"));
        if led(&e, id) != Led::Off {
            assert!(info[1].contains(&format!("gradient: {id} ")), "robot {id}: {info:?}");
        }
    }
}

/// The positions (cm) in a Kilombo state file (`"x_position"`, `"y_position"`
/// in mm, robots in order), centred on their mean.
fn kilombo_positions(file: &str) -> Vec<Point> {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(file)).unwrap();
    let values = |key: &str| -> Vec<f64> {
        text.split(key)
            .skip(1)
            .map(|rest| {
                rest.trim_start_matches([':', ' ']).split([',', '\n', '}']).next().unwrap().trim().parse().unwrap()
            })
            .collect()
    };
    let (x, y) = (values("\"x_position\""), values("\"y_position\""));
    assert_eq!(x.len(), y.len());
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    x.iter().zip(&y).map(|(x, y)| [(x - mx) / 10.0, (y - my) / 10.0]).collect()
}

#[test]
fn edge_following_moves_robot_0_along_the_still_group() {
    // Needs issue 20's host: per-robot globals (botinfo_buffer, colorNum[]) and botinfo recorded; mydata set in main (RB_init).
    // Only robot 0 moves: it pivots right while its nearest neighbour is
    // farther than 55 mm and left while nearer, so it goes along the group's
    // edge (red); the others never set their motors or LED. The group as
    // the example's own bot_pos.json places it.
    let params = Params::default();
    let points = kilombo_positions("tests/programs/kilombo/edge/bot_pos.json");
    let n = points.len() as u32;
    assert_eq!(n, 14);
    let mut e = robots(&example("edge"), &points, &params, 4);
    let headings: Vec<f64> = (0..n).map(|id| e.bodies().heading(e.bodies().slot(id))).collect();
    let mut nearest_ids = std::collections::BTreeSet::new();
    let mut farthest = 0.0f64;
    let mut path = vec![0.0; n as usize];
    run(&mut e, 5000, &mut path, |e| {
        let p = position(e, 0);
        let (id, d) = (1..n).map(|id| (id, distance(p, position(e, id)))).min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
        nearest_ids.insert(id);
        farthest = farthest.max(d);
        for id in 1..n {
            assert_eq!(e.bodies().heading(e.bodies().slot(id)), headings[id as usize], "robot {id} never turns");
        }
    });
    for id in 1..n {
        assert_eq!(led(&e, id), Led::Off);
    }
    assert_eq!(led(&e, 0), Led::Red);
    assert!(farthest < 10.0, "robot 0 keeps to the edge: up to {farthest} cm from the group");
    assert!(nearest_ids.len() >= 3, "robot 0 travels along the group: nearest {nearest_ids:?}");
    // "ID: 0 Ns: N, dist: D": it hears some of the group.
    let info = botinfo(&mut e, 0);
    let heard: u32 = info
        .strip_prefix("ID: 0 Ns: ")
        .and_then(|rest| rest.split(',').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{info:?}"));
    assert!(heard > 0 && heard < n, "{info:?}");
}

#[test]
fn an_obstacles_callback_is_accepted_and_the_arena_wall_replaces_it() {
    // None of the four examples sets one; Kilombo's API has it.
    let dir = std::env::temp_dir().join(format!("kilobee-kilombo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("obstacles.c");
    std::fs::write(
        &file,
        "#include <kilombo.h>\n\
         typedef struct { uint8_t n; } USERDATA;\n\
         REGISTER_USERDATA(USERDATA)\n\
         int16_t wall(double x, double y, double *dx, double *dy) { (void)x; (void)y; *dx = 0; *dy = 0; return 0; }\n\
         void loop(void) { mydata->n++; }\n\
         int main(void) { kilo_init(); SET_CALLBACK(obstacles, wall); kilo_start(0, loop); return 0; }\n",
    )
    .unwrap();
    let program = Program::load(&build(&Source { files: vec![file], defines: vec![] }).unwrap().library).unwrap();
    assert!(program.obstacles_callback);
    let mut e = robots(&program, &[[0.0, 0.0], [10.0, 0.0]], &Params::default(), 5);
    run(&mut e, 10, &mut [0.0; 2], |_| {});
    assert!(e.controllers().iter().all(|c| c.obstacles_callback() && c.userdata() == [10]));
    std::fs::remove_dir_all(&dir).unwrap();
}
