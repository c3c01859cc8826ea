//! Counting frames rendered from emulated runs recovers the true counts.
//!
//! Each frame is rendered at the defaults (1920x1080, dark room, blur 0.8 px,
//! noise 2, gradient 0.3, floor reflections), compressed as JPEG at quality
//! 75, decoded and counted with the default configuration and an
//! auto-detected region. Detections are matched to the drawn LEDs (nearest
//! within one LED size) for the colour confusion matrix, printed with
//! `--nocapture`.

use kilobee_video::colour::Class;
use kilobee_video::count::{Config, Counter};
use kilobee_video::frames;
use kilobee_video::render::{RenderParams, Robot, Scene, led_pixel, render};
use kilobee_video::roi::Roi;
use rand::Rng;
use rayon::prelude::*;

mod common;

use common::emulate;

#[derive(Default, Debug)]
struct Tally {
    frames: usize,
    exact: usize,
    worst: u32,
    /// confusion[true][detected], with row 4 = spurious and column 4 = missed.
    confusion: [[u64; 5]; 5],
}

impl Tally {
    fn print(&self, what: &str) {
        println!(
            "{what}: {} of {} frames exact ({:.2}%), worst frame off by {}",
            self.exact,
            self.frames,
            100.0 * self.exact as f64 / self.frames as f64,
            self.worst
        );
        println!("  true \\ counted   red  green   blue  white  missed");
        for (i, name) in ["red", "green", "blue", "white", "spurious"].iter().enumerate() {
            println!(
                "  {name:<15} {:>5} {:>6} {:>6} {:>6} {:>7}",
                self.confusion[i][0],
                self.confusion[i][1],
                self.confusion[i][2],
                self.confusion[i][3],
                self.confusion[i][4]
            );
        }
    }
}

/// Renders, compresses, counts and compares every frame.
fn count_frames(frames: &[Vec<Robot>], radius: f64, p: &RenderParams, quality: u8, seed: u64) -> Tally {
    let config = Config {
        detect: kilobee_video::detect::DetectParams { led_size: p.led_size, ..Default::default() },
        ..Default::default()
    };
    let first = render(&Scene { arena_radius: radius, bot_diameter: 3.3, robots: &frames[0] }, p, seed, 0);
    let roi = Roi::detect(&frames::decode(&frames::jpeg(&first, quality).unwrap()).unwrap());
    let per: Vec<(bool, u32, [[u64; 5]; 5])> = frames
        .par_iter()
        .enumerate()
        .map_init(
            || Counter::new(&config),
            |counter, (k, robots)| {
                let scene = Scene { arena_radius: radius, bot_diameter: 3.3, robots };
                let img = frames::decode(&frames::jpeg(&render(&scene, p, seed, k as u64), quality).unwrap()).unwrap();
                let c = counter.count(&img, &roi);
                let truth = scene.counts();
                let off: u32 = (0..4).map(|i| truth[i].abs_diff(c.counts[i])).sum();
                // Match detections to drawn LEDs, nearest first.
                let leds: Vec<((f64, f64), Class)> =
                    robots.iter().filter_map(|r| Class::of_led(r.led).map(|l| (led_pixel(&scene, p, r), l))).collect();
                let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
                for (i, (xy, _)) in leds.iter().enumerate() {
                    for (j, d) in c.leds.iter().enumerate() {
                        let d2 = (xy.0 - d.blob.x).powi(2) + (xy.1 - d.blob.y).powi(2);
                        if d2 < p.led_size * p.led_size {
                            pairs.push((d2, i, j));
                        }
                    }
                }
                pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
                let (mut used_t, mut used_d) = (vec![false; leds.len()], vec![false; c.leds.len()]);
                let mut m = [[0u64; 5]; 5];
                for (_, i, j) in pairs {
                    if !used_t[i] && !used_d[j] {
                        used_t[i] = true;
                        used_d[j] = true;
                        m[leds[i].1.index()][c.leds[j].class.index()] += 1;
                    }
                }
                leds.iter().zip(&used_t).filter(|(_, u)| !**u).for_each(|(l, _)| m[l.1.index()][4] += 1);
                c.leds.iter().zip(&used_d).filter(|(_, u)| !**u).for_each(|(d, _)| m[4][d.class.index()] += 1);
                (c.counts == truth, off, m)
            },
        )
        .collect();
    let mut t = Tally { frames: per.len(), ..Default::default() };
    for (exact, off, m) in per {
        t.exact += exact as usize;
        t.worst = t.worst.max(off);
        for (row, m_row) in t.confusion.iter_mut().zip(&m) {
            row.iter_mut().zip(m_row).for_each(|(a, b)| *a += b);
        }
    }
    t
}

fn check(t: &Tally) {
    // The target: at least 99.5% of frames exact, none off by more than one robot.
    assert!(t.exact as f64 >= 0.995 * t.frames as f64, "{t:?}");
    assert!(t.worst <= 1, "{t:?}");
}

#[test]
fn study_arena_35_robots() {
    let (frames, states) = emulate(35, 20.0, 200, 11);
    // The drawn LEDs are the emulator's states (red 0, green 1, blue 2).
    for (f, s) in frames.iter().zip(&states) {
        let c = Scene { arena_radius: 20.0, bot_diameter: 3.3, robots: f }.counts();
        assert_eq!([c[0] as u64, c[1] as u64, c[2] as u64], [s[0], s[1], s[2]]);
    }
    let t = count_frames(&frames, 20.0, &RenderParams::default(), 75, 11);
    t.print("N = 35, R = 20 cm, dark, JPEG 75");
    check(&t);
}

#[test]
fn hundred_robots_at_the_same_density() {
    let radius = 20.0 * (100.0f64 / 35.0).sqrt();
    let (frames, _) = emulate(100, radius, 100, 12);
    let t = count_frames(&frames, radius, &RenderParams::default(), 75, 12);
    t.print("N = 100, R = 33.8 cm, dark, JPEG 75");
    check(&t);
}

#[test]
fn lights_on() {
    let (frames, _) = emulate(35, 20.0, 60, 13);
    let t = count_frames(&frames, 20.0, &RenderParams { lights: true, ..Default::default() }, 75, 13);
    t.print("N = 35, lights on, JPEG 75");
    check(&t);
}

#[test]
fn touching_robots_at_the_study_scale() {
    // 61 robots in a hexagonal cluster, each touching its neighbours, at the
    // study's camera scale (6.7 px/cm: LEDs 22 px apart), every LED lit in
    // one of the four colours of the detection experiment, white included.
    let mut robots = Vec::new();
    for q in -4i32..=4 {
        for r in -4i32..=4 {
            if (q + r).abs() <= 4 {
                let (x, y) = (3.3 * (q as f64 + 0.5 * r as f64), 3.3 * 0.75f64.sqrt() * r as f64);
                robots.push(Robot { id: robots.len() as u32, x, y, heading: 0.0, led: kilobee_format::Led::Off });
            }
        }
    }
    assert_eq!(robots.len(), 61);
    let frames: Vec<Vec<Robot>> = (0..20u64)
        .map(|f| {
            robots
                .iter()
                .map(|r| {
                    let mut rng = kilobee_random::stream::rng(14, f, r.id as u64);
                    let heading = std::f64::consts::TAU * kilobee_random::uniform(&mut rng);
                    Robot { heading, led: Class::ALL[(rng.next_u64() % 4) as usize].led(), ..*r }
                })
                .collect()
        })
        .collect();
    let p = RenderParams { scale: Some(6.7), ..Default::default() };
    let t = count_frames(&frames, 20.0, &p, 75, 14);
    t.print("61 touching robots, 6.7 px/cm, four colours, JPEG 75");
    check(&t);
    assert_eq!(t.exact, t.frames, "every frame exact");
}
