//! From an emulated run to frames, counts and the analysis: `kilobee run`,
//! `kilobee render`, `kilobee count` and `kilobee analyse` end to end.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{kilobee, run_without_trajectory, s, scenario, scratch, stderr};

/// A 35-robot run of 30 windows with a pose per window, and its output directory.
fn recorded_run(dir: &Path) -> PathBuf {
    let text = scenario("kilobots.toml")
        .replace("replicates = 50", "replicates = 1")
        .replace("steps = 200", "steps = 30")
        .replace("transient = 50", "transient = 5")
        .replace("trajectory_every = 0", "trajectory_every = 800");
    let scenario = dir.join("run.toml");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.join("run");
    let o = kilobee(&["run", s(&scenario), "--out", s(&out), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    out
}

fn frames_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "jpg"))
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn round_trip_gives_the_runs_own_fractions() {
    let dir = scratch("round-trip");
    let run = recorded_run(&dir);
    let frames = dir.join("frames");
    let o = kilobee(&["render", s(&run), "--out", s(&frames), "--width", "1280", "--height", "720"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut files = frames_in(&frames);
    assert_eq!(files.len(), 31, "one frame per window boundary 0..=30");
    // Frame 7 replaced by a dark one: counted 0, so rejected.
    let blank = kilobee_video::frames::RgbImage::from_pixel(1280, 720, kilobee_video::frames::Rgb([5, 5, 5]));
    let blank_path = frames.join("frame_000007_blank.png");
    std::fs::write(&blank_path, kilobee_video::frames::png(&blank).unwrap()).unwrap();
    files[7] = s(&blank_path).to_string();

    let counted = dir.join("counted");
    let mut args = vec!["count", "--n", "35", "--out", s(&counted), "--overlay-every", "10", "-q"];
    args.extend(files.iter().map(String::as_str));
    let o = kilobee(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["counts.csv", "summary.json", "overlays/000000.png", "overlays/000010.png", "overlays/000030.png"] {
        assert!(counted.join(f).exists(), "{f} missing");
    }
    let counts = std::fs::read_to_string(counted.join("counts.csv")).unwrap();
    let ts = std::fs::read_to_string(run.join("timeseries.csv")).unwrap();
    let mut lines = counts.lines();
    assert_eq!(lines.next(), Some("window,frame,red,green,blue,white,total,accepted"));
    let mut rejected = 0;
    for (c, t) in lines.zip(ts.lines().skip(1)) {
        let c: Vec<&str> = c.split(',').collect();
        let t: Vec<f64> = t.split(',').skip(2).map(|x| x.parse().unwrap()).collect();
        if c[7] == "false" {
            rejected += 1;
            assert_eq!(c[0], "7", "only the blank frame is rejected");
            continue;
        }
        // Exactly the emulator's fractions: counts / N as it computes them.
        let f: Vec<f64> = c[2..5].iter().map(|x| x.parse::<u64>().unwrap() as f64 / 35.0).collect();
        assert_eq!(f, t, "window {}", c[0]);
        assert_eq!(c[5], "0");
    }
    assert_eq!(rejected, 1);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(counted.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["accepted"], 30);
    assert_eq!(summary["rejected_windows"], serde_json::json!([7]));

    // analyse leaves the rejected frame out and says so.
    let o = kilobee(&["analyse", s(&counted.join("counts.csv")), "--n", "35", "--transient", "5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("left out 1 rejected frame (accepted = false)"), "{}", stderr(&o));
    let a: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(a["left_out"], 1);
    assert_eq!(a["samples"], 30 - 5);
}

#[test]
fn video_through_ffmpeg() {
    // Needs ffmpeg, which the README's test command installs when missing.
    let dir = scratch("ffmpeg-video");
    let run = recorded_run(&dir);
    let frames = dir.join("frames");
    let video = dir.join("run.mp4");
    let o =
        kilobee(&["render", s(&run), "--out", s(&frames), "--width", "1280", "--height", "720", "--video", s(&video)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let truth: Vec<Vec<String>> = std::fs::read_to_string(frames.join("truth.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(truth.len(), 31);
    // Every fifth frame from 0.2 s on (25 frames/s: frames 5, 10, ..., 30),
    // through H.264, counted as the frames themselves were drawn.
    let counted = dir.join("counted");
    let o = kilobee(&[
        "count",
        "--video",
        s(&video),
        "--every",
        "5",
        "--start",
        "0.2",
        "--n",
        "35",
        "--out",
        s(&counted),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let counts = std::fs::read_to_string(counted.join("counts.csv")).unwrap();
    let rows: Vec<Vec<&str>> = counts.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 6, "{counts}");
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[1], (5 * i).to_string(), "frame numbers count from --start");
        let t = &truth[5 * (i + 1)];
        assert_eq!(&r[2..7], &t[3..8], "video frame {} (window {})", 5 * i, 5 * (i + 1));
        assert_eq!(r[7], "true");
    }
    // The extracted frames are cleaned up.
    assert!(
        !std::fs::read_dir(&dir).unwrap().any(|e| e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .starts_with(".kilobee-frames"))
    );
}

#[test]
fn render_needs_a_trajectory() {
    let dir = scratch("no-trajectory");
    let run = run_without_trajectory(&dir);
    let o = kilobee(&["render", s(&run), "--out", s(&dir.join("frames"))]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("set `[record] trajectory_every`"), "{}", stderr(&o));
    assert!(!dir.join("frames").exists(), "nothing written");
}

#[test]
fn count_errors_are_one_line_and_exit_2() {
    let dir = scratch("errors");
    let frame = dir.join("f.png");
    let img = kilobee_video::frames::RgbImage::from_pixel(64, 48, kilobee_video::frames::Rgb([0, 0, 0]));
    std::fs::write(&frame, kilobee_video::frames::png(&img).unwrap()).unwrap();
    let bad_config = dir.join("bad.toml");
    std::fs::write(&bad_config, "[colour]\nred_green = 400.0\n").unwrap();
    let out = dir.join("out");
    let missing = dir.join("missing.png");
    // Not a video: ffmpeg cannot read it (or, without ffmpeg, the package is named).
    let corrupt = dir.join("corrupt.mp4");
    std::fs::write(&corrupt, (0..100_000u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8).collect::<Vec<_>>())
        .unwrap();
    // A JPEG cut at 60%: once decoded without a word (the rest grey).
    let cut = dir.join("cut.jpg");
    let whole = kilobee_video::frames::jpeg(&img, 90).unwrap();
    std::fs::write(&cut, &whole[..whole.len() * 6 / 10]).unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["count", s(&cut), "--n", "35", "--out", s(&out)], "cut.jpg: a truncated JPEG"),
        (vec!["count", "--video", s(&corrupt), "--every", "10", "--n", "35", "--out", s(&out)], "corrupt.mp4"),
        (
            vec!["count", s(&frame), "--n", "35", "--out", s(&out), "--roi", "1,2"],
            "--roi `1,2`: allowed auto, full or CX,CY,R",
        ),
        (
            vec!["count", s(&frame), "--n", "35", "--out", s(&out), "--config", s(&bad_config)],
            "colour.red_green = 400: allowed [0, 360)",
        ),
        (vec!["count", s(&frame), "--out", s(&out)], "--n: the number of robots"),
        (
            vec!["count", s(&frame), "--n", "35", "--out", s(&out), "--led-size", "0.2"],
            "--led-size = 0.2: allowed [1, 200] pixels",
        ),
        (
            vec!["count", s(&frame), "--n", "35", "--out", s(&out), "--lighting", "dim"],
            "--lighting = dim: allowed dark, lit or auto",
        ),
        (vec!["count", "--n", "35", "--out", s(&out)], "no frames"),
        (vec!["count", s(&missing), "--n", "35", "--out", s(&out)], "missing.png"),
    ];
    for (args, want) in cases {
        let o = kilobee(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
        assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    }
    assert!(!out.exists(), "no output on bad input");
}

#[test]
fn video_without_ffmpeg_names_the_package() {
    let dir = scratch("ffmpeg");
    let video = dir.join("v.mp4");
    std::fs::write(&video, b"not really a video").unwrap();
    // A PATH without ffmpeg on it.
    let o = Command::new(env!("CARGO_BIN_EXE_kilobee"))
        .args(["count", "--video", s(&video), "--every", "206", "--n", "35", "--out", s(&dir.join("out"))])
        .env("PATH", s(&dir))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("ffmpeg not found") && stderr(&o).contains("apt-get install ffmpeg"), "{}", stderr(&o));
}

#[test]
fn calibrate_proposes_thresholds() {
    let dir = scratch("calibrate");
    let run = recorded_run(&dir);
    let frames = dir.join("frames");
    let o = kilobee(&["render", s(&run), "--out", s(&frames), "--width", "960", "--height", "540", "--every", "8000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let files = frames_in(&frames);
    assert_eq!(files.len(), 4, "loops 0, 8000, 16000, 24000");
    let mut args = vec!["count", "--calibrate"];
    args.extend(files.iter().map(String::as_str));
    let o = kilobee(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("140 blobs in 4 frame(s)"), "{text}");
    assert!(text.contains("[colour]") && text.contains("red_green = "), "{text}");
}
