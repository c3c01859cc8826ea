//! Frames counted per second at 1920x1080 on one core: the study's 35-robot
//! swarm rendered in the dark, compressed as JPEG at quality 75 (about the
//! study's footage), then decoded and counted; counting alone; and the LED
//! scale estimated from 8 such frames (what `kilobee count` does first when
//! no `--led-size` is given), at the default LED size and at 4 times it.

use divan::{Bencher, black_box};
use kilobee_kilobots::params::Params;
use kilobee_kilobots::record::{Collect, Plan, record};
use kilobee_kilobots::swarm;
use kilobee_model::{Dance, Model, Site, Swarm};
use kilobee_space::Arena;
use kilobee_video::count::{Config, Counter};
use kilobee_video::frames;
use kilobee_video::render::{RenderParams, Robot, Scene, render};
use kilobee_video::roi::Roi;
use kilobee_video::scale::{ESTIMATE_FRAMES, estimate};

fn main() {
    divan::main();
}

/// The study's swarm after 10 windows.
fn study_robots() -> Vec<Robot> {
    let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Fixed).unwrap();
    let swarm = Swarm::new(35, vec![5, 15, 15], 2).unwrap();
    let params = Params::default();
    let mut e = swarm::bees(&model, &swarm, &Arena::new(20.0, 3.3).unwrap(), None, &params, 3, 0).unwrap();
    let w = params.decision.window;
    let mut seen = Collect::default();
    record(&mut e, &Plan { trajectory_every: 10 * w, detections: false, ..Plan::windows(2, w, 10) }, &mut seen)
        .unwrap();
    seen.poses
        .iter()
        .filter(|p| p.loop_index == 10 * w)
        .map(|p| Robot { id: p.robot, x: p.x, y: p.y, heading: p.heading, led: p.led })
        .collect()
}

/// A JPEG frame of the study's swarm.
fn study_frame(lights: bool) -> Vec<u8> {
    let robots = study_robots();
    let scene = Scene { arena_radius: 20.0, bot_diameter: 3.3, robots: &robots };
    frames::jpeg(&render(&scene, &RenderParams { lights, ..Default::default() }, 3, 0), 75).unwrap()
}

/// Decode and count: what `kilobee count` does per frame.
#[divan::bench(args = [false, true])]
fn decode_and_count(bencher: Bencher, lights: bool) {
    let jpeg = study_frame(lights);
    let mut counter = Counter::new(&Config::default());
    bencher.counter(divan::counter::ItemsCount::new(1usize)).bench_local(|| {
        let img = frames::decode(black_box(&jpeg)).unwrap();
        black_box(counter.count(&img, &Roi::Full).total())
    });
}

/// Counting a decoded frame.
#[divan::bench]
fn count_only(bencher: Bencher) {
    let img = frames::decode(&study_frame(false)).unwrap();
    let mut counter = Counter::new(&Config::default());
    bencher
        .counter(divan::counter::ItemsCount::new(1usize))
        .bench_local(|| black_box(counter.count(black_box(&img), &Roi::Full).total()));
}

/// Rendering and compressing one frame (the ground truth's cost).
#[divan::bench]
fn render_frame(bencher: Bencher) {
    let robots = study_robots();
    let scene = Scene { arena_radius: 20.0, bot_diameter: 3.3, robots: &robots };
    let p = RenderParams::default();
    bencher
        .counter(divan::counter::ItemsCount::new(1usize))
        .bench_local(|| frames::jpeg(&render(black_box(&scene), &p, 3, 0), 75).unwrap().len());
}

/// The LED scale estimated from the first 8 frames of a run, LEDs of
/// `led_size` px (10: the default; 40: four times it).
#[divan::bench(args = [10.0, 40.0])]
fn estimate_scale(bencher: Bencher, led_size: f64) {
    let robots = study_robots();
    let scene = Scene { arena_radius: 20.0, bot_diameter: 3.3, robots: &robots };
    let p = RenderParams { led_size, ..Default::default() };
    let frames: Vec<_> = (0..ESTIMATE_FRAMES as u64)
        .map(|k| frames::decode(&frames::jpeg(&render(&scene, &p, 3, k), 75).unwrap()).unwrap())
        .collect();
    let params = Config::default().detect;
    bencher.bench_local(|| black_box(estimate(black_box(&frames), &Roi::Full, &params).led_size));
}
