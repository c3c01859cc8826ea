//! Runs without a model: what a camera counts per LED colour, against a
//! hand-computed case (`tests/programs/colours.c`).

use std::path::Path;

use kilobee_run::files::{Sinks, write};
use kilobee_run::{Overrides, Scenario, Summary};

/// 7 still robots running colours.c for 4 windows of 10 loops, 2 replicates,
/// statistics from window 2 on; `extra` goes into `[decision]`.
fn colours(extra: &str) -> Scenario {
    let program = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/programs/colours.c");
    let text = format!(
        r#"
level = "kilobots"
seed = 3
replicates = 2
[swarm]
n = 7
[time]
steps = 4
transient = 2
[decision]
window = 10
controller = "c"
program = "{}"
defines = {{ WINDOW = "decision.window"{extra} }}
"#,
        program.display()
    );
    let s = Scenario::from_toml(&text, "colours.toml", &Overrides::default()).unwrap();
    kilobee_run::program::load(s).unwrap()
}

/// The time series, detections and summary of `s`.
fn outputs(s: &Scenario) -> (String, String, Summary) {
    let (mut ts, mut det) = (Vec::new(), Vec::new());
    let mut sinks = Sinks::timeseries(&mut ts);
    sinks.detections = Some(&mut det);
    let summary = write(s, &mut sinks, &|| {}).unwrap();
    (String::from_utf8(ts).unwrap(), String::from_utf8(det).unwrap(), summary)
}

/// Robot `uid` shows colour `(uid % 3 + w) % 4` of red, green, yellow, off in
/// window `w`: uids 0, 3, 6 (three robots) start red, 1 and 4 green, 2 and 5
/// yellow, and each group moves one colour on per window.
const WINDOWS: [&str; 5] = [
    "0,3,2,0,0,2,0,0", // red 3, green 2, yellow 2
    "2,0,3,0,0,2,0,0", // green 3, yellow 2, off 2
    "2,2,0,0,0,3,0,0", // yellow 3, off 2, red 2
    "3,2,2,0,0,0,0,0", // off 3, red 2, green 2
    "0,3,2,0,0,2,0,0", // as window 0
];

#[test]
fn a_camera_counts_each_colour_exactly_window_by_window() {
    let (ts, det, summary) = outputs(&colours(""));
    let mut expect = String::from("replicate,window,off,red,green,blue,white,yellow,magenta,cyan\n");
    for r in 0..2 {
        for (w, counts) in WINDOWS.iter().enumerate() {
            expect.push_str(&format!("{r},{w},{counts}\n"));
        }
    }
    assert_eq!(ts, expect);
    // No sites without a model, and this program reports no detections.
    assert_eq!(det, "replicate,window,robot,detected\n");
    assert!(summary.detected.is_none());
    assert!(summary.model().is_none());
    assert_eq!((summary.n, summary.robots, summary.samples, summary.replicates), (7, None, 2 * 3, 2));

    // Windows 2..=4: off 2, 3, 0; red 2, 2, 3; green 0, 2, 2; yellow 3, 0, 2.
    let c = summary.colours().unwrap();
    let names: Vec<&str> = c.0.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["off", "red", "green", "blue", "white", "yellow", "magenta", "cyan"]);
    for (name, mean, var) in
        [("off", 5.0 / 3.0, 7.0f64 / 3.0), ("red", 7.0 / 3.0, 1.0 / 3.0), ("green", 4.0 / 3.0, 4.0 / 3.0)]
    {
        let s = c.get(name).unwrap();
        assert!((s.mean - mean).abs() < 1e-12, "{name}: {s:?}");
        // Both replicates see the same counts: the pooled std over 6 points.
        assert!((s.std - (var * 4.0 / 5.0).sqrt()).abs() < 1e-12, "{name}: {s:?}");
        assert!(s.sem.unwrap().abs() < 1e-12, "identical replicates: {s:?}");
    }
    let blue = c.get("blue").unwrap();
    assert_eq!((blue.mean, blue.std, blue.sem), (0.0, 0.0, Some(0.0)));
}

#[test]
fn a_camera_summary_says_model_null_and_names_its_colours() {
    let (_, _, summary) = outputs(&colours(""));
    let json = serde_json::to_value(&summary).unwrap();
    let keys: Vec<&str> = json.as_object().unwrap().keys().map(String::as_str).collect();
    // serde_json's map is sorted; what matters is which keys there are.
    for key in ["level", "n", "samples", "model", "colours"] {
        assert!(keys.contains(&key), "{key} in {keys:?}");
    }
    for key in ["stationary", "consensus", "outcomes", "detected", "robots"] {
        assert!(!keys.contains(&key), "{key} in {keys:?}");
    }
    assert!(json["model"].is_null());
    assert_eq!(json["colours"]["blue"], serde_json::json!({"mean": 0.0, "std": 0.0, "sem": 0.0}));
    // In the file the colours keep their order.
    let text = serde_json::to_string(&summary).unwrap();
    let at = |name: &str| text.find(&format!("\"{name}\":{{")).unwrap();
    assert!(at("off") < at("red") && at("red") < at("yellow") && at("yellow") < at("cyan"), "{text}");
}

#[test]
fn detections_are_reported_only_by_programs_that_report_them() {
    let (ts, det, summary) = outputs(&colours(", REPORT = true"));
    assert!(ts.lines().nth(1).unwrap().ends_with(WINDOWS[0]));
    // Each robot reports `uid` robots for every window that ended: windows
    // 0..=3 by robot id, no counts per site.
    let mut expect = String::from("replicate,window,robot,detected\n");
    for r in 0..2 {
        for w in 0..4 {
            for uid in 0..7 {
                expect.push_str(&format!("{r},{w},{uid},{uid}\n"));
            }
        }
    }
    assert_eq!(det, expect);
    // Windows 2 and 3 from the transient on: uids 0..=6 four times over.
    let d = summary.detected.unwrap();
    assert_eq!(d.count, 2 * 2 * 7);
    assert!((d.mean - 3.0).abs() < 1e-12);
    assert!((d.std - (4.0 * 28.0 / 27.0f64).sqrt()).abs() < 1e-12, "{d:?}");
}

/// robots/gradient.c on a line of 10 still robots 6 cm apart (only
/// neighbours within the 10 cm IR range), no model: robot 0 holds 0 (white),
/// robot `i` settles at `i` hops, shown red for 1, 4, 7, green for 2, 5, 8 and
/// blue for 3, 6, 9; a robot that has heard nothing yet is off.
#[test]
fn a_gradient_program_without_a_model_is_counted_by_colour() {
    let program = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/gradient.c");
    let positions: Vec<String> = (0..10).map(|i| format!("[{}.0, 0.0]", 6 * i - 27)).collect();
    let text = format!(
        r#"
level = "kilobots"
seed = 5
replicates = 2
[time]
steps = 6
transient = 3
[arena]
radius = 30.0
[ir]
success = 1.0
[decision]
window = 400
[[group]]
name = "line"
controller = "c"
program = "{}"
positions = [{}]
"#,
        program.display(),
        positions.join(", ")
    );
    let s = Scenario::from_toml(&text, "gradient.toml", &Overrides::default()).unwrap();
    let s = kilobee_run::program::load(s).unwrap();
    let (ts, det, summary) = outputs(&s);
    let rows: Vec<&str> = ts.lines().collect();
    assert_eq!(rows[0], "replicate,window,off,red,green,blue,white,yellow,magenta,cyan");
    for r in 0..2 {
        // Window 0 is the first loop: only the seed has a value.
        assert_eq!(rows[1 + r * 7], format!("{r},0,9,0,0,0,1,0,0,0"));
        // Every broadcast arrives (success 1): the gradient crosses the line
        // in 9 broadcast periods (423 loops), settled from window 2 on.
        for w in 2..=6 {
            assert_eq!(rows[1 + r * 7 + w], format!("{r},{w},0,3,3,3,1,0,0,0"), "replicate {r} window {w}");
        }
    }
    assert_eq!(det.lines().count(), 1, "gradient.c reports no detections: {det}");
    let colours = summary.colours().unwrap();
    for (name, mean) in [("off", 0.0), ("red", 3.0), ("green", 3.0), ("blue", 3.0), ("white", 1.0), ("cyan", 0.0)] {
        assert_eq!(colours.get(name).unwrap().mean, mean, "{name}");
    }
    assert!(summary.model().is_none() && summary.detected.is_none());
}
