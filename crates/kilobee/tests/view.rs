//! `kilobee view` in a real browser: headless Chromium (Debian's `chromium`,
//! which the README's test command installs when missing) loads the page,
//! runs its unit tests (`#test`), reports its self-check, and a screenshot
//! at a fixed frame shows each robot in its LED colour where the trajectory
//! file puts it.

mod common;

use common::{kilobee, run_without_trajectory, s, scenario, scratch, stderr};
use std::path::{Path, PathBuf};

use kilobee_view::browser;

/// Runs `text` into `dir/run` and writes its page.
fn run_and_view(dir: &Path, text: &str) -> (PathBuf, PathBuf) {
    let file = dir.join("run.toml");
    std::fs::write(&file, text).unwrap();
    let run = dir.join("run");
    let o = kilobee(&["run", s(&file), "--out", s(&run), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let page = dir.join("view.html");
    let o = kilobee(&["view", s(&run), "--out", s(&page)]);
    assert!(o.status.success(), "{}", stderr(&o));
    (run, page)
}

/// The page's self-check after loading at `fragment`.
fn self_check(page: &Path, fragment: &str) -> serde_json::Value {
    let dom = browser::dom(page, fragment).expect("chromium runs");
    serde_json::from_str(browser::element_text(&dom, "selfcheck").expect("a self-check")).unwrap()
}

/// Robots of replicate 0 at the recorded loop `loop_index`: (x, y, heading, led).
fn poses(run: &Path, loop_index: u64) -> Vec<(f64, f64, f64, String)> {
    std::fs::read_to_string(run.join("trajectory.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| f[0] == "0" && f[1] == loop_index.to_string())
        .map(|f| (f[3].parse().unwrap(), f[4].parse().unwrap(), f[5].parse().unwrap(), f[6].to_string()))
        .collect()
}

/// Every robot's disc, beside its heading line, shows its LED colour.
fn check_screenshot(page: &Path, run: &Path, frame: u64, loop_index: u64, radius: f64, diameter: f64) {
    let png = page.with_extension("png");
    let (w, h) = (640u32, 640u32);
    browser::screenshot(page, &format!("static&frame={frame}"), &png, w, h).expect("chromium runs");
    let img = kilobee_video::frames::read(&png).unwrap();
    let scale = 0.95 * w.min(h) as f64 / (2.0 * radius);
    let robots = poses(run, loop_index);
    assert!(!robots.is_empty());
    for (i, (x, y, heading, led)) in robots.iter().enumerate() {
        // Half a radius from the centre, at right angles to the heading line.
        let off = 0.25 * diameter * scale;
        let (px, py) =
            (w as f64 / 2.0 + x * scale - off * heading.sin(), h as f64 / 2.0 - y * scale - off * heading.cos());
        let [r, g, b] = img.get_pixel(px as u32, py as u32).0;
        let seen = if r > 200 && g > 200 && b > 200 {
            "white"
        } else if r > 150 && r > 2 * g && r > 2 * b {
            "red"
        } else if g > 150 && g > r + 60 && g > b + 60 {
            "green"
        } else if b > 150 && b > r + 60 && b > g + 30 {
            "blue"
        } else {
            "off"
        };
        assert_eq!(seen, led, "robot {i} at ({x:.2}, {y:.2}) cm, pixel ({px:.0}, {py:.0}) = {:?}", [r, g, b]);
    }
}

#[test]
fn kilobots_page_draws_the_trajectory() {
    let dir = scratch("kilobots");
    let text = scenario("kilobots.toml")
        .replace("replicates = 50", "replicates = 2")
        .replace("steps = 200", "steps = 20")
        .replace("transient = 50", "transient = 5")
        .replace("trajectory_every = 0", "trajectory_every = 400")
        .replace("contacts_delta_t = []", "contacts_delta_t = [0, 800]");
    let (run, page) = run_and_view(&dir, &text);
    // The page's own unit tests (decoding, interpolation, clusters, links).
    let dom = browser::dom(&page, "test").expect("chromium runs");
    let tests: serde_json::Value = serde_json::from_str(browser::element_text(&dom, "tests").unwrap()).unwrap();
    assert_eq!(tests["failed"], 0, "{tests}");
    assert!(tests["passed"].as_u64().unwrap() >= 20, "{tests}");
    // Self-check: drawn, every robot, no script error.
    let check = self_check(&page, "frame=10");
    assert!(check["frames_drawn"].as_u64().unwrap() >= 1, "{check}");
    assert_eq!(check["robots_drawn"], 35, "{check}");
    assert_eq!(check["errors"], serde_json::json!([]), "{check}");
    // Frame 10 is loop 4000 (every 400 loops).
    check_screenshot(&page, &run, 10, 4000, 20.0, 3.3);
    check_screenshot(&page, &run, 0, 0, 20.0, 3.3);
}

#[test]
fn quenched_page_shows_fixed_agents() {
    let dir = scratch("quenched");
    let text = scenario("quenched.toml")
        .replace("replicates = 100", "replicates = 1")
        .replace("steps = 300", "steps = 40")
        .replace("transient = 50", "transient = 5")
        + "\n[record]\ntrajectory_every = 2\n";
    let (run, page) = run_and_view(&dir, &text);
    let check = self_check(&page, "frame=5");
    assert_eq!(check["errors"], serde_json::json!([]), "{check}");
    assert_eq!(check["robots_drawn"], 35, "{check}");
    // Frame 5 is step 10; quenched agents have no heading (0).
    let toml: toml::Table = toml::from_str(&std::fs::read_to_string(run.join("scenario.toml")).unwrap()).unwrap();
    let radius = toml["arena"]["radius"].as_float().unwrap();
    check_screenshot(&page, &run, 5, 10, radius, 3.3);
}

#[test]
fn view_needs_a_trajectory() {
    let dir = scratch("none");
    let run = run_without_trajectory(&dir);
    let o = kilobee(&["view", s(&run)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("set `[record] trajectory_every`"), "{}", stderr(&o));
    assert!(!run.join("view.html").exists());
    let o = kilobee(&["view", s(&dir)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("scenario.toml"), "{}", stderr(&o));
}

#[test]
fn groups_page_rings_the_robots_the_camera_does_not_count() {
    let dir = scratch("groups");
    let text = r#"
level = "kilobots"
seed = 2
replicates = 1
[model]
lambda = 0.6
dance = "fixed"
sites = [ { quality = 7, discovery = 0.3 }, { quality = 10, discovery = 0.3 } ]
[time]
steps = 4
transient = 1
[arena]
radius = 20.0
[record]
trajectory_every = 400
[[group]]
name = "walkers"
count = 3
controller = "walk"
counted = false
[[group]]
name = "bees"
count = 20
controller = "bee"
initial = [4, 8, 8]
"#;
    let (run, page) = run_and_view(&dir, text);
    let dom = browser::dom(&page, "test").expect("chromium runs");
    let tests: serde_json::Value = serde_json::from_str(browser::element_text(&dom, "tests").unwrap()).unwrap();
    assert_eq!(tests["failed"], 0, "{tests}");
    let check = self_check(&page, "frame=4");
    assert_eq!(check["robots_drawn"], 23, "{check}");
    assert_eq!(check["errors"], serde_json::json!([]), "{check}");
    // Every robot in its LED colour; the walkers (ids 0..3) inside a dashed
    // grey ring 3 px beyond their disc.
    check_screenshot(&page, &run, 4, 1600, 20.0, 3.3);
    let png = page.with_extension("png");
    let img = kilobee_video::frames::read(&png).unwrap();
    let scale = 0.95 * 640.0 / 40.0;
    // Angles at which some pixel 2 to 4 px beyond the disc is light grey
    // (the background and the wall are darker, LEDs are coloured or white).
    let ring = |x: f64, y: f64| {
        (0..32)
            .filter(|q| {
                let a = std::f64::consts::TAU * f64::from(*q) / 32.0;
                [2.0, 2.5, 3.0, 3.5, 4.0].iter().any(|extra| {
                    let r = 0.5 * 3.3 * scale + extra;
                    let (px, py) = (320.0 + x * scale + r * a.cos(), 320.0 - y * scale + r * a.sin());
                    let [r, g, b] = img.get_pixel(px.round() as u32, py.round() as u32).0.map(i32::from);
                    let grey = (r - g).abs() < 25 && (g - b).abs() < 25;
                    grey && (0x70..0xd0).contains(&g)
                })
            })
            .count()
    };
    let robots = poses(&run, 1600);
    for (i, (x, y, _, _)) in robots.iter().enumerate().take(3) {
        assert!(ring(*x, *y) >= 10, "walker {i} at ({x:.2}, {y:.2}) has no ring");
    }
    // A bee away from the walkers (whose rings reach 1.9 cm) has none: its
    // neighbours are bees, red, green or blue.
    let alone: Vec<&(f64, f64, f64, String)> =
        robots[3..].iter().filter(|a| robots[..3].iter().all(|b| (a.0 - b.0).hypot(a.1 - b.1) > 5.0)).collect();
    assert!(alone.len() >= 10);
    for (x, y, _, _) in alone {
        assert!(ring(*x, *y) < 3, "the bee at ({x:.2}, {y:.2}) has a ring");
    }
}
