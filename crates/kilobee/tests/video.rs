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
    assert_eq!(lines.next(), Some("window,frame,red,green,blue,white,total,accepted,reason"));
    let mut rejected = 0;
    for (c, t) in lines.zip(ts.lines().skip(1)) {
        let c: Vec<&str> = c.split(',').collect();
        let t: Vec<f64> = t.split(',').skip(2).map(|x| x.parse().unwrap()).collect();
        if c[7] == "false" {
            rejected += 1;
            assert_eq!(c[0], "7", "only the blank frame is rejected");
            assert_eq!(c[8], "too_few");
            continue;
        }
        assert_eq!(c[8], "", "no reason for an accepted frame");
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
    assert_eq!(summary["reasons"], serde_json::json!({"too_few": 1}));
    // The default footage's scale is estimated at about its 10 px, and said.
    assert_eq!(summary["led_size"]["source"], "estimated");
    let size = summary["led_size"]["led_size"].as_f64().unwrap();
    assert!((8.5..=11.5).contains(&size), "{size}");
    assert_eq!(summary["config"]["detect"]["led_size"].as_f64(), Some(size));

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
    // The LED size too, from the blobs' diameters, as a key of the proposed file.
    assert!(text.contains("blob diameters: median ") && text.contains("p10-p90"), "{text}");
    let proposed = text.split("[detect]\nled_size = ").nth(1).expect("a [detect] led_size");
    let size: f64 = proposed.split_whitespace().next().unwrap().parse().unwrap();
    assert!((8.5..=11.5).contains(&size), "{size}: the frames' LEDs are 10 px");
}

/// `kilobee count` of `files` into `out` with `extra` flags.
fn count(files: &[String], out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["count", "--n", "35", "--out", s(out), "-q"];
    args.extend(extra);
    args.extend(files.iter().map(String::as_str));
    kilobee(&args)
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn large_leds_are_counted_at_the_estimated_scale() {
    // LEDs of 40 px at 1920x1080: every blob over max_area at the default
    // 10 px, so counting at it rejects every frame (what `count` did before
    // it estimated the scale).
    let dir = scratch("large-leds");
    let run = recorded_run(&dir);
    let frames = dir.join("frames");
    let o = kilobee(&["render", s(&run), "--out", s(&frames), "--led-size", "40", "--every", "2400"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let files = frames_in(&frames);
    assert_eq!(files.len(), 11);
    let truth = std::fs::read_to_string(frames.join("truth.csv")).unwrap();

    let o = count(&files, &dir.join("estimated"), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).starts_with("led_size ") && stderr(&o).contains("estimated from"), "{}", stderr(&o));
    let counts = std::fs::read_to_string(dir.join("estimated/counts.csv")).unwrap();
    for (c, t) in counts.lines().skip(1).zip(truth.lines().skip(1)) {
        let (c, t): (Vec<&str>, Vec<&str>) = (c.split(',').collect(), t.split(',').collect());
        assert_eq!(&c[2..7], &t[3..8], "every frame exact: {c:?}");
        assert_eq!(c[7], "true");
    }
    let summary = json(&dir.join("estimated/summary.json"));
    assert_eq!(summary["accepted"], 11);
    let scale = &summary["led_size"];
    assert_eq!(scale["source"], "estimated");
    assert!((34.0..=46.0).contains(&scale["led_size"].as_f64().unwrap()), "{scale}");
    assert!(scale["blobs"].as_u64().unwrap() >= 8 && scale["frames"] == 8, "{scale}");

    // Told 10 px, every frame is rejected, and the command says why and what to try.
    let o = count(&files, &dir.join("given"), &["--led-size", "10"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = json(&dir.join("given/summary.json"));
    assert_eq!((summary["accepted"].as_u64(), summary["led_size"]["source"].as_str()), (Some(0), Some("given")));
    assert_eq!(summary["reasons"], serde_json::json!({"blobs_too_large": 11}));
    assert_eq!(
        stderr(&o).trim(),
        "11 of 11 frames rejected as blobs_too_large: LEDs larger than detect.max_area allows: try a larger --led-size (--calibrate proposes one)"
    );
    let counts = std::fs::read_to_string(dir.join("given/counts.csv")).unwrap();
    assert!(counts.lines().skip(1).all(|l| l.ends_with(",false,blobs_too_large")), "{counts}");

    // A config's led_size is as authoritative as the flag.
    let config = dir.join("c.toml");
    std::fs::write(&config, "[detect]\nled_size = 10.0\n").unwrap();
    let o = count(&files, &dir.join("config"), &["--config", s(&config)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = json(&dir.join("config/summary.json"));
    assert_eq!((summary["accepted"].as_u64(), summary["led_size"]["source"].as_str()), (Some(0), Some("config")));
}

#[test]
fn a_damaged_frame_is_rejected_with_its_reason_and_counting_goes_on() {
    let dir = scratch("damaged");
    let run = recorded_run(&dir);
    let frames = dir.join("frames");
    let o = kilobee(&["render", s(&run), "--out", s(&frames), "--width", "960", "--height", "540", "--every", "4000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut files = frames_in(&frames);
    assert_eq!(files.len(), 7);
    // Frame 2 cut at 60%, frame 4 not an image at all.
    let whole = std::fs::read(&files[2]).unwrap();
    let cut = dir.join("cut.jpg");
    std::fs::write(&cut, &whole[..whole.len() * 6 / 10]).unwrap();
    let junk = dir.join("junk.jpg");
    std::fs::write(&junk, b"not an image").unwrap();
    files[2] = s(&cut).to_string();
    files[4] = s(&junk).to_string();
    let out = dir.join("counted");
    let o = count(&files, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("2 unreadable"), "{}", String::from_utf8_lossy(&o.stdout));
    let counts = std::fs::read_to_string(out.join("counts.csv")).unwrap();
    let rows: Vec<Vec<&str>> = counts.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 7);
    assert_eq!(&rows[2][2..8], &["0", "0", "0", "0", "0", "false"]);
    assert!(rows[2][8].starts_with("unreadable: ") && rows[2][8].contains("cut.jpg: a truncated JPEG"), "{counts}");
    assert!(rows[4][8].starts_with("unreadable: ") && rows[4][8].contains("junk.jpg"), "{counts}");
    for i in [0, 1, 3, 5, 6] {
        assert_eq!((rows[i][7], rows[i][8]), ("true", ""), "frame {i}: {counts}");
    }
    let summary = json(&out.join("summary.json"));
    assert_eq!((summary["damaged"].as_u64(), summary["accepted"].as_u64()), (Some(2), Some(5)));
    assert_eq!(summary["rejected_windows"], serde_json::json!([2, 4]));
    // 2 of 7 rejected: not more than a few, so no advice; only the scale's line.
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    // analyse reads counts.csv with its reason column, leaving the damaged frames out.
    let o = kilobee(&["analyse", s(&out.join("counts.csv")), "--n", "35", "--transient", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("left out 2 rejected frames"), "{}", stderr(&o));

    // A file not there is a typo, wherever it is: exit 2 before counting, nothing written.
    let mut typo = files.clone();
    typo[5] = s(&dir.join("frame_00005.jpg")).to_string();
    let o = count(&typo, &dir.join("typo"), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).trim().ends_with("frame_00005.jpg: no such file"), "{}", stderr(&o));
    assert!(!dir.join("typo").exists());
    // The first frame is needed for the region: damaged, it stops the count.
    files.swap(0, 2);
    let o = count(&files, &dir.join("first"), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("cut.jpg: a truncated JPEG"), "{}", stderr(&o));
    assert!(!dir.join("first").exists());
}

#[test]
fn render_refuses_rows_that_cannot_be_the_run() {
    let dir = scratch("render-refuses");
    let run = recorded_run(&dir);
    let text = std::fs::read_to_string(run.join("trajectory.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1 + 31 * 35);
    let last: Vec<String> = lines[lines.len() - 35..].iter().map(|l| l.to_string()).collect();
    let at = |l: &str, from: &str, to: &str| l.replacen(from, to, 1);
    let cases: Vec<(&str, Vec<String>, String)> = vec![
        (
            "stray replicate",
            vec![at(lines[100], "0,", "1,")],
            format!("trajectory.csv:{}: replicate 1: allowed [0, 0], the run's replicates = 1", lines.len() + 1),
        ),
        (
            "loop off the grid",
            last.iter().map(|l| at(l, "0,24000,", "0,24400,")).collect(),
            format!(
                "trajectory.csv:{}: loop 24400 of replicate 0: allowed a multiple of record.trajectory_every = 800",
                lines.len() + 1
            ),
        ),
        (
            "a frame after a gap",
            last.iter().map(|l| at(l, "0,24000,", "0,26400,")).collect(),
            format!("trajectory.csv:{}: loop 26400 after loop 24000 of replicate 0: allowed 24800", lines.len() + 1),
        ),
        (
            "duplicated rows",
            last.clone(),
            // Caught by the trajectory reader, at the frame's first row.
            format!("trajectory.csv:{}: robot 0 twice in loop 24000 of replicate 0", lines.len() - 34),
        ),
    ];
    for (what, extra, want) in cases {
        let bad = dir.join(what.replace(' ', "-"));
        std::fs::create_dir_all(&bad).unwrap();
        for f in ["scenario.toml", "summary.json", "timeseries.csv", "detections.csv"] {
            if run.join(f).exists() {
                std::fs::copy(run.join(f), bad.join(f)).unwrap();
            }
        }
        std::fs::write(bad.join("trajectory.csv"), format!("{text}{}\n", extra.join("\n"))).unwrap();
        let frames = bad.join("frames");
        let o = kilobee(&["render", s(&bad), "--out", s(&frames), "--width", "320", "--height", "240"]);
        assert_eq!(o.status.code(), Some(2), "{what}: {}", stderr(&o));
        assert_eq!(stderr(&o).lines().count(), 1, "{what}: {}", stderr(&o));
        assert!(stderr(&o).contains(&want), "{what}: {} (want {want})", stderr(&o));
        assert!(!frames.exists(), "{what}: nothing written");
    }
    let o = kilobee(&["render", s(&run), "--out", s(&dir.join("r1")), "--replicate", "1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--replicate = 1: allowed [0, 0] (the run's replicates = 1)"), "{}", stderr(&o));
}
