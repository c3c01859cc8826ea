//! `kilobee run` and `kilobee view` of runs without a model (what a camera
//! counts per LED colour) and of groups the camera does not count.

#[allow(dead_code)]
mod common;

use std::path::{Path, PathBuf};

use common::{kilobee, s, scratch, stderr};
use kilobee_view::browser;

/// The hand-computed camera program of kilobee-run's tests.
fn colours_c() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../kilobee-run/tests/programs/colours.c").canonicalize().unwrap()
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Runs `text` as `dir/run.toml` into `dir/run`; returns the run directory and stdout.
fn run(dir: &Path, text: &str) -> (PathBuf, String) {
    let file = dir.join("run.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("run");
    let o = kilobee(&["run", s(&file), "--out", s(&out), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    (out, String::from_utf8(o.stdout).unwrap())
}

#[test]
fn a_camera_run_prints_and_writes_robots_per_colour() {
    let dir = scratch("camera");
    let text = format!(
        "level = \"kilobots\"\nseed = 3\nreplicates = 2\n[swarm]\nn = 7\n[time]\nsteps = 4\ntransient = 2\n\
         [decision]\nwindow = 10\ncontroller = \"c\"\nprogram = \"{}\"\ndefines = {{ WINDOW = \"decision.window\" }}\n",
        colours_c().display()
    );
    let (out, stdout) = run(&dir, &text);
    // Windows 2..=4 of colours.c: off 2, 3, 0; red 2, 2, 3; green 0, 2, 2; yellow 3, 0, 2.
    assert!(stdout.contains("camera counts (no model)"), "{stdout}");
    assert!(
        stdout.contains("off 1.67, red 2.33, green 1.33, blue 0.00, white 0.00, yellow 1.67, magenta 0.00, cyan 0.00"),
        "{stdout}"
    );
    assert!(!stdout.contains("detected"), "colours.c reports no detections: {stdout}");
    assert!(!stdout.contains("stationary f"), "{stdout}");
    let ts = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert_eq!(ts.lines().next(), Some("replicate,window,off,red,green,blue,white,yellow,magenta,cyan"));
    assert_eq!(ts.lines().nth(3), Some("0,2,2,2,0,0,0,3,0,0"), "{ts}");
    let summary = read_json(&out.join("summary.json"));
    assert!(summary["model"].is_null(), "{summary}");
    for key in ["stationary", "consensus", "outcomes", "detected", "robots"] {
        assert!(summary.get(key).is_none(), "{key}: {summary}");
    }
    assert_eq!(summary["n"], 7);
    let red = &summary["colours"]["red"];
    assert!((red["mean"].as_f64().unwrap() - 7.0 / 3.0).abs() < 1e-12, "{summary}");
    assert_eq!(red["sem"], 0.0, "identical replicates: {summary}");
}

/// Walkers among a beacon and two relays that the camera does not count.
const GROUPS: &str = r#"level = "kilobots"
seed = 2
replicates = 1
[time]
steps = 3
transient = 1
[decision]
controller = "walk"
window = 100
[record]
trajectory_every = 50
[[group]]
name = "beacon"
positions = [[0.0, 0.0]]
counted = false
[[group]]
name = "walkers"
count = 6
[[group]]
name = "relays"
positions = [[8.0, 0.0], [-8.0, 0.0]]
counted = false
"#;

#[test]
fn uncounted_groups_are_left_out_of_the_counts_and_ringed_in_the_viewer() {
    let dir = scratch("groups");
    let (out, stdout) = run(&dir, GROUPS);
    assert!(stdout.contains("6 of 9 robots counted"), "{stdout}");
    // Walkers show white; the beacon and the relays are not counted.
    let ts = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let rows: Vec<&str> = ts.lines().skip(1).collect();
    assert_eq!(rows, ["0,0,0,0,0,0,6,0,0,0", "0,1,0,0,0,0,6,0,0,0", "0,2,0,0,0,0,6,0,0,0", "0,3,0,0,0,0,6,0,0,0"]);
    let summary = read_json(&out.join("summary.json"));
    assert_eq!((summary["n"].as_u64(), summary["robots"].as_u64()), (Some(6), Some(9)), "{summary}");
    // The trajectory keeps every robot.
    let traj = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert_eq!(traj.lines().filter(|l| l.starts_with("0,0,")).count(), 9);

    let page = dir.join("view.html");
    let o = kilobee(&["view", s(&out), "--out", s(&page)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let dom = browser::dom(&page, "frame=2").expect("chromium runs");
    assert!(dom.contains("not counted (dashed grey ring): beacon (1), relays (2); counted: walkers (6)"), "the legend");
    assert!(dom.contains("(6 counted)") && dom.contains("camera counts"), "the title says so");
    let check: serde_json::Value = serde_json::from_str(browser::element_text(&dom, "selfcheck").unwrap()).unwrap();
    assert_eq!(check["robots_drawn"], 9, "{check}");
    assert_eq!(check["errors"], serde_json::json!([]), "{check}");
    check_rings(&page, &traj, 100);
}

/// At loop `loop_index` (frame 2) every robot shows its white LED half a
/// radius from its centre (beside its heading line), and the robots not
/// counted (ids 0, 7, 8) have a dashed grey ring 2 to 4 px beyond their disc.
fn check_rings(page: &Path, traj: &str, loop_index: u64) {
    let png = page.with_extension("png");
    let (w, h) = (640u32, 640u32);
    browser::screenshot(page, "static&frame=2", &png, w, h).expect("chromium runs");
    let img = kilobee_video::frames::read(&png).unwrap();
    let scale = 0.95 * w.min(h) as f64 / (2.0 * 20.0);
    let pixel = |px: f64, py: f64| img.get_pixel(px.round() as u32, py.round() as u32).0.map(i32::from);
    let mut robots = Vec::new();
    for row in traj.lines().skip(1).map(|l| l.split(',').collect::<Vec<_>>()) {
        if row[0] == "0" && row[1] == loop_index.to_string() {
            let v: Vec<f64> = row[2..6].iter().map(|x| x.parse().unwrap()).collect();
            robots.push((v[0] as u32, v[1], v[2], v[3]));
        }
    }
    assert_eq!(robots.len(), 9);
    for &(id, x, y, heading) in &robots {
        let (cx, cy) = (w as f64 / 2.0 + x * scale, h as f64 / 2.0 - y * scale);
        let off = 0.25 * 3.3 * scale;
        let [r, g, b] = pixel(cx - off * heading.sin(), cy - off * heading.cos());
        assert!(r > 200 && g > 200 && b > 200, "robot {id} at ({x:.2}, {y:.2}) is not white: {:?}", [r, g, b]);
        // Angles at which a pixel just beyond the disc is mid grey (the floor
        // is darker, the LEDs white).
        let ring = (0..32)
            .filter(|q| {
                let a = std::f64::consts::TAU * f64::from(*q) / 32.0;
                [2.0, 2.5, 3.0, 3.5, 4.0].iter().any(|extra| {
                    let d = 0.5 * 3.3 * scale + extra;
                    let [r, g, b] = pixel(cx + d * a.cos(), cy + d * a.sin());
                    (r - g).abs() < 25 && (g - b).abs() < 25 && (0x70..0xd0).contains(&g)
                })
            })
            .count();
        let near = robots.iter().any(|o| o.0 != id && (o.1 - x).hypot(o.2 - y) < 5.0);
        match (id, near) {
            (0 | 7 | 8, _) => assert!(ring >= 10, "robot {id} at ({x:.2}, {y:.2}) has no ring ({ring})"),
            (_, false) => assert!(ring < 3, "robot {id} at ({x:.2}, {y:.2}) has a ring ({ring})"),
            _ => {}
        }
    }
}
