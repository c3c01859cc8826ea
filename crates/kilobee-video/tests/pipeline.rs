//! The pipelines end to end on a tiny synthetic run: its trajectory drawn by
//! the batch renderer into files, the files counted, the truth read back.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use kilobee_video::camera::{Arena, Camera};
use kilobee_video::count::{Config, FrameCount};
use kilobee_video::count_batch::{CountError, CountOptions, count_frames, find_region};
use kilobee_video::render::{RenderParams, Robot};
use kilobee_video::render_batch::{RenderError, RenderOptions, RenderedFrame, render_trajectory};
use kilobee_video::roi::{Roi, RoiChoice};
use kilobee_video::scale::{LedScale, ScaleSource};
use kilobee_video::source::{FrameFiles, FrameSource, RenderedFrames};
use kilobee_video::tally::{Acceptance, LightingClass, Summary, count_rows};

const LEDS: [&str; 4] = ["red", "green", "blue", "off"];

/// Nine robots on a 3x3 grid 8 cm apart, in an arena of radius 20 cm; at
/// loop `k`, robot `i` shows LED `(i + k / 100) % 4`. Recorded every 100
/// loops for 12 records, of replicates 0 and 1.
fn trajectory() -> String {
    let mut t = String::from("replicate,loop,robot,x,y,heading,led\n");
    for rep in 0..2 {
        for k in 0..12u64 {
            for i in 0..9u64 {
                let (x, y) = (8.0 * (i % 3) as f64 - 8.0, 8.0 * (i / 3) as f64 - 8.0);
                let led = LEDS[((i + k + rep) % 4) as usize];
                t.push_str(&format!("{rep},{},{i},{x},{y},{},{led}\n", 100 * k, 0.5 * i as f64));
            }
        }
    }
    t
}

fn camera(quality: u8) -> Camera {
    let params = RenderParams { width: 480, height: 360, ..Default::default() };
    Camera::new(Arena { radius: 20.0, bot_diameter: 3.3 }, params, quality, 11).unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kilobee-video-pipeline-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Renders replicate 1 every 200 loops into `dir`; the frames handed over.
fn render_into(dir: &Path, camera: &Camera) -> Vec<RenderedFrame> {
    let mut frames = Vec::new();
    let options = RenderOptions::new(200, 100, 1).unwrap();
    render_trajectory::<_, RenderError>(trajectory().as_bytes(), "t.csv", &options, camera, &|_| {}, |f| {
        std::fs::write(dir.join(&f.name), &f.bytes).unwrap();
        frames.push(f);
        Ok(())
    })
    .unwrap();
    frames
}

fn count(source: &dyn FrameSource, options: &CountOptions) -> (Vec<FrameCount>, Vec<(usize, usize)>) {
    let roi = find_region(source, RoiChoice::Auto).unwrap();
    let mut overlays = Vec::new();
    let counted = count_frames(source, &Config::default(), &roi, options, &|_, _| {}, |w, png: Vec<u8>| {
        assert!(png.starts_with(b"\x89PNG"));
        overlays.push((w, png.len()));
        Ok::<(), CountError>(())
    })
    .unwrap();
    (counted, overlays)
}

#[test]
fn a_rendered_run_counts_back_to_its_truth() {
    let dir = scratch("truth");
    let cam = camera(75);
    let drawn = render_into(&dir, &cam);
    assert_eq!(drawn.len(), 6, "loops 0, 200, ..., 1000");
    assert_eq!(drawn.iter().map(|f| f.loop_index).collect::<Vec<_>>(), [0, 200, 400, 600, 800, 1000]);
    let files = FrameFiles::new(drawn.iter().map(|f| dir.join(&f.name)).collect());
    let (counted, _) = count(&files, &CountOptions::default());
    for (f, c) in drawn.iter().zip(&counted) {
        assert_eq!(c.counts, f.counts, "{}", f.name);
    }
    // Every record shows 9 robots, a quarter of them (2 or 3) off.
    let acceptance = Acceptance::new(7, 0).unwrap();
    let rows: Vec<_> = count_rows(&files, &counted, acceptance).collect();
    assert_eq!(rows[2].frame, "frame_000002.jpg");
    let accepted: Vec<bool> = rows.iter().map(|r| r.accepted).collect();
    let want: Vec<bool> = drawn.iter().map(|f| f.total() == 7).collect();
    assert_eq!(accepted, want);
    let config = Config::default();
    let scale = LedScale::given(config.detect.led_size, ScaleSource::Given);
    let summary = Summary::new(&counted, acceptance, Roi::Full, &config, &scale, 1.0);
    assert_eq!(summary.accepted, want.iter().filter(|&&a| a).count());
    assert_eq!(summary.lighting, LightingClass::Dark);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn in_memory_frames_count_as_their_files_do() {
    let dir = scratch("memory");
    let cam = camera(75);
    let drawn = render_into(&dir, &cam);
    let files = FrameFiles::new(drawn.iter().map(|f| dir.join(&f.name)).collect());
    // The same robots, filmed in memory: the same pixels, so the same blobs.
    let text = trajectory();
    let mut robots: Vec<Vec<Robot>> = Vec::new();
    kilobee_video::trajectory::for_each_frame::<_, kilobee_video::trajectory::TrajectoryError>(
        text.as_bytes(),
        "t.csv",
        Some(1),
        |f| {
            if f.loop_index % 200 == 0 {
                robots.push(f.robots);
            }
            Ok(())
        },
    )
    .unwrap();
    let memory = RenderedFrames::new(&cam, &robots);
    assert_eq!((memory.len(), memory.name(3)), (6, "3".to_string()));
    assert_eq!(count(&memory, &CountOptions::default()).0, count(&files, &CountOptions::default()).0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn chunking_does_not_change_counts_or_overlays() {
    let cam = camera(0);
    let robots: Vec<Vec<Robot>> = (0..7)
        .map(|k| {
            (0..k + 1)
                .map(|i| Robot {
                    id: i,
                    x: -12.0 + 4.0 * i as f64,
                    y: 3.0 * (k % 3) as f64,
                    heading: 0.0,
                    led: [kilobee_video::colour::Class::Red, kilobee_video::colour::Class::Blue][i as usize % 2].led(),
                })
                .collect()
        })
        .collect();
    let frames = RenderedFrames::new(&cam, &robots);
    let whole = count(&frames, &CountOptions::new(3, 64).unwrap());
    assert_eq!(whole.0.iter().map(FrameCount::total).collect::<Vec<_>>(), [1, 2, 3, 4, 5, 6, 7]);
    assert_eq!(whole.1.iter().map(|o| o.0).collect::<Vec<_>>(), [0, 3, 6], "overlays in frame order");
    for chunk in [1, 2, 5] {
        assert_eq!(count(&frames, &CountOptions::new(3, chunk).unwrap()), whole, "chunks of {chunk}");
    }
}

#[test]
fn progress_hears_every_frame_and_errors_name_the_frame() {
    let dir = scratch("progress");
    let cam = camera(0);
    let drawn = render_into(&dir, &cam);
    let mut paths: Vec<PathBuf> = drawn.iter().map(|f| dir.join(&f.name)).collect();
    let files = FrameFiles::new(paths.clone());
    let heard = Mutex::new(Vec::new());
    let roi = find_region(&files, RoiChoice::Fixed(Roi::Full)).unwrap();
    let options = CountOptions::new(0, 4).unwrap();
    let progress = |k: usize, total: usize| heard.lock().unwrap().push((k, total));
    count_frames(&files, &Config::default(), &roi, &options, &progress, |_, _| Ok::<(), CountError>(())).unwrap();
    let mut heard = heard.into_inner().unwrap();
    heard.sort();
    assert_eq!(heard, (1..=6).map(|k| (k, 6)).collect::<Vec<_>>());

    // A frame that cannot be read is rejected with the reason, the others counted as before.
    let whole =
        count_frames(&files, &Config::default(), &roi, &options, &|_, _| {}, |_, _| Ok::<(), CountError>(())).unwrap();
    paths[4] = dir.join("missing.png");
    let broken = FrameFiles::new(paths);
    let counted =
        count_frames(&broken, &Config::default(), &roi, &options, &|_, _| {}, |_, _| Ok::<(), CountError>(())).unwrap();
    let why = counted[4].unreadable.as_deref().unwrap_or_default();
    assert!(why.contains("missing.png"), "{why}");
    assert_eq!((counted[4].counts, counted[4].accepted(0, 0)), ([0; 4], false));
    assert_eq!([&counted[..4], &counted[5..]].concat(), [&whole[..4], &whole[5..]].concat());
    // The first frame gives the region: unreadable, it is the error it was.
    let e = find_region(&broken_first(&dir), RoiChoice::Auto).unwrap_err();
    assert!(matches!(&e, CountError::Read(_)) && e.to_string().contains("missing.png"), "{e:?}");
    let none = FrameFiles::new(Vec::new());
    assert!(matches!(find_region(&none, RoiChoice::Auto), Err(CountError::NoFrames)));
    let _ = std::fs::remove_dir_all(&dir);
}

fn broken_first(dir: &Path) -> FrameFiles {
    FrameFiles::new(vec![dir.join("missing.png")])
}

#[test]
fn bad_options_name_their_field() {
    let e = RenderOptions::new(150, 100, 0).unwrap_err();
    assert_eq!((e.field, e.value.as_str()), ("every", "150"));
    let e = Camera::new(
        Arena { radius: 20.0, bot_diameter: 3.3 },
        RenderParams { gradient: 2.0, ..Default::default() },
        75,
        0,
    )
    .unwrap_err();
    assert_eq!(e.to_string(), "gradient = 2: allowed [0, 0.9]");
    assert_eq!(CountOptions::new(1, 0).unwrap_err().field, "chunk");
    assert_eq!(Acceptance::new(0, 2).unwrap_err().to_string(), "n = 0: allowed an integer >= 1");
}
