//! `kilobee count`: LEDs by colour in experiment frames, one frame per window.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use kilobee_run::output::{OutputDir, Row};
use kilobee_video::calibrate::calibrate;
use kilobee_video::count::{Config, Counter, FrameCount};
use kilobee_video::detect::Lighting;
use kilobee_video::frames;
use kilobee_video::overlay::overlay;
use kilobee_video::roi::{Roi, RoiChoice};
use rayon::prelude::*;
use serde::Serialize;

use crate::bad;

#[derive(Debug, Args)]
pub struct CountArgs {
    /// Frames (PNG or JPEG) in window order.
    frames: Vec<PathBuf>,
    /// A video to take frames from instead (needs ffmpeg).
    #[arg(long)]
    video: Option<PathBuf>,
    /// With --video: one frame every this many (206 for windows of 800 loops at 25 frames/s).
    #[arg(long)]
    every: Option<u64>,
    /// With --video: seconds skipped at the start.
    #[arg(long, default_value_t = 0.0)]
    start: f64,
    /// Robots in the arena: a frame is accepted when its total is N (within --tolerance).
    #[arg(long)]
    n: Option<u32>,
    /// Robots a total may be off by and the frame still accepted.
    #[arg(long, default_value_t = 0)]
    tolerance: u32,
    /// Output directory: counts.csv, summary.json, overlays/.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Detection and colour thresholds (TOML: [detect] and [colour]; see --print-config).
    #[arg(long)]
    config: Option<PathBuf>,
    /// One LED's blob, pixels across (overrides the config's detect.led_size; default 10).
    #[arg(long)]
    led_size: Option<f64>,
    /// dark, lit or auto (overrides the config's detect.lighting).
    #[arg(long)]
    lighting: Option<String>,
    /// Region of interest: auto (the arena circle, found in the first frame), full, or CX,CY,R in pixels.
    #[arg(long, default_value = "auto")]
    roi: String,
    /// Write an overlay (PNG, detections circled) of every K-th frame; 0 = none.
    #[arg(long, default_value_t = 0)]
    overlay_every: usize,
    /// Print the hue, saturation and value clusters of the frames' blobs and propose thresholds.
    #[arg(long)]
    calibrate: bool,
    /// Print the configuration in use (defaults, or --config's) as TOML and stop.
    #[arg(long)]
    print_config: bool,
    /// Worker threads (default: all cores). Output does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// No progress line.
    #[arg(long, short)]
    quiet: bool,
}

/// The header of counts.csv.
pub use kilobee_format::columns::COUNTS_HEADER;

#[derive(Serialize)]
struct Summary<'a> {
    n: Option<u32>,
    tolerance: u32,
    frames: usize,
    accepted: usize,
    rejected: usize,
    /// Windows of the rejected frames.
    rejected_windows: Vec<usize>,
    /// Mean LEDs per accepted frame: red, green, blue, white.
    mean_counts: [f64; 4],
    roi: Roi,
    lighting: &'a str,
    config: &'a Config,
    seconds: f64,
    frames_per_second: f64,
}

pub fn run(args: CountArgs) -> Result<()> {
    let config = match &args.config {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).map_err(|e| bad(format!("cannot read config {}: {e}", p.display())))?;
            Config::from_toml(&text).map_err(|e| bad(format!("{}: {e}", p.display())))?
        }
        None => Config::default(),
    };
    let mut config = config;
    if let Some(size) = args.led_size {
        config.detect.led_size = size;
    }
    if let Some(l) = &args.lighting {
        config.detect.lighting = match l.as_str() {
            "dark" => Lighting::Dark,
            "lit" => Lighting::Lit,
            "auto" => Lighting::Auto,
            _ => return Err(bad(format!("--lighting = {l}: allowed dark, lit or auto"))),
        };
    }
    config.validate().map_err(|e| bad(e.replace("detect.led_size", "--led-size")))?;
    if args.print_config {
        print!("{}", config.to_toml());
        return Ok(());
    }
    let roi_choice: RoiChoice = args.roi.parse().map_err(|e| bad(format!("--roi {e}")))?;
    crate::set_threads(args.threads)?;

    // Frames from the files, or extracted from the video into a temporary folder.
    let mut extracted: Option<TempDir> = None;
    let (paths, names): (Vec<PathBuf>, Vec<String>) = match (&args.video, args.frames.is_empty()) {
        (Some(_), false) => return Err(bad("give frames or --video, not both")),
        (None, true) => return Err(bad("no frames: give FRAME... (PNG or JPEG) or --video FILE --every K")),
        (None, false) => {
            let names = args
                .frames
                .iter()
                .map(|p| p.file_name().map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into_owned()))
                .collect();
            (args.frames.clone(), names)
        }
        (Some(video), true) => {
            let every = match args.every {
                Some(k) if k >= 1 => k,
                Some(k) => return Err(bad(format!("--every = {k}: allowed an integer >= 1"))),
                None => {
                    return Err(bad(
                        "--video needs --every K (frames per window; 206 for 800 loops of 10.3 ms at 25 frames/s)",
                    ));
                }
            };
            if !(args.start.is_finite() && args.start >= 0.0) {
                return Err(bad(format!("--start = {}: allowed seconds >= 0", args.start)));
            }
            if !video.exists() {
                return Err(bad(format!("--video {}: no such file", video.display())));
            }
            frames::ffmpeg_available().map_err(|e| bad(e.to_string()))?;
            let tmp = TempDir::new(args.out.as_deref().unwrap_or(Path::new(".")))?;
            let files = frames::extract(video, every, args.start, &tmp.0)?;
            if files.is_empty() {
                return Err(bad(format!("--video {}: no frames after --start = {} s", video.display(), args.start)));
            }
            let names = (0..files.len()).map(|i| (i as u64 * every).to_string()).collect();
            extracted = Some(tmp);
            (files, names)
        }
    };

    let first = frames::read(&paths[0]).map_err(|e| bad(e.to_string()))?;
    let roi = match roi_choice {
        RoiChoice::Auto => Roi::detect(&first),
        RoiChoice::Fixed(r) => r,
    };
    drop(first);

    if args.calibrate {
        let counted = count_all(&paths, &config, &roi, 0, None, &mut |_, _| Ok(()))?;
        let leds: Vec<_> = counted.into_iter().flat_map(|c| c.leds).collect();
        println!("{} blobs in {} frame(s), region {roi}", leds.len(), paths.len());
        println!("{}", calibrate(&leds, &config.colour));
        return Ok(());
    }

    let Some(n) = args.n else { return Err(bad("--n: the number of robots is needed to accept or reject frames")) };
    if n == 0 {
        return Err(bad("--n = 0: allowed an integer >= 1"));
    }
    let Some(out_path) = &args.out else { return Err(bad("--out DIR: where counts.csv and summary.json go")) };
    let mut out = OutputDir::create(out_path).with_context(|| format!("creating {}", out_path.display()))?;
    let started = Instant::now();
    let progress = (!args.quiet).then(|| std::sync::atomic::AtomicUsize::new(0));
    if args.overlay_every > 0 {
        std::fs::create_dir_all(out.path().join("overlays")).context("creating overlays/")?;
    }
    let mut write_overlay = |w: usize, bytes: Vec<u8>| -> Result<()> {
        let mut f = out.file(&format!("overlays/{w:06}.png"))?;
        f.write_all(&bytes)?;
        f.flush()?;
        Ok(())
    };
    let counted = count_all(
        &paths,
        &config,
        &roi,
        args.overlay_every,
        progress.as_ref().map(|p| (p, paths.len())),
        &mut write_overlay,
    )?;
    if progress.is_some() {
        eprint!("\r\x1b[K");
    }
    let seconds = started.elapsed().as_secs_f64();

    let mut csv = out.file("counts.csv")?;
    writeln!(csv, "{COUNTS_HEADER}")?;
    let mut row = Row::new();
    let (mut accepted, mut rejected_windows, mut sums) = (0usize, Vec::new(), [0u64; 4]);
    let mut lit = 0usize;
    for (w, (c, name)) in counted.iter().zip(&names).enumerate() {
        let ok = c.accepted(n, args.tolerance);
        row.int(w).text(name);
        c.counts.iter().for_each(|&k| {
            row.int(k);
        });
        row.int(c.total()).text(if ok { "true" } else { "false" });
        row.write_to(&mut csv)?;
        if ok {
            accepted += 1;
            (0..4).for_each(|k| sums[k] += c.counts[k] as u64);
        } else {
            rejected_windows.push(w);
        }
        lit += (c.lighting == Lighting::Lit) as usize;
    }
    csv.flush()?;
    drop(csv);
    let frames = counted.len();
    let summary = Summary {
        n: Some(n),
        tolerance: args.tolerance,
        frames,
        accepted,
        rejected: frames - accepted,
        rejected_windows,
        mean_counts: sums.map(|s| if accepted > 0 { s as f64 / accepted as f64 } else { 0.0 }),
        roi,
        lighting: if lit == 0 {
            "dark"
        } else if lit == frames {
            "lit"
        } else {
            "mixed"
        },
        config: &config,
        seconds,
        frames_per_second: frames as f64 / seconds.max(1e-9),
    };
    let mut s = out.file("summary.json")?;
    writeln!(s, "{}", serde_json::to_string_pretty(&summary)?)?;
    s.flush()?;
    drop(s);
    out.commit().with_context(|| format!("writing {}", out_path.display()))?;
    drop(extracted);
    println!(
        "{frames} frames, {accepted} accepted ({} rejected: total != {n}{}), {:.1} frames/s; region {roi}",
        frames - accepted,
        if args.tolerance > 0 { format!(" +- {}", args.tolerance) } else { String::new() },
        summary.frames_per_second
    );
    println!("wrote {}", out_path.display());
    Ok(())
}

/// Counts every frame in parallel, results in order, handing the PNG overlay
/// of every `overlay_every`-th frame to `on_overlay` as it is made. Frames go
/// in chunks of 64, so memory holds at most one chunk's images.
fn count_all(
    paths: &[PathBuf],
    config: &Config,
    roi: &Roi,
    overlay_every: usize,
    progress: Option<(&std::sync::atomic::AtomicUsize, usize)>,
    on_overlay: &mut dyn FnMut(usize, Vec<u8>) -> Result<()>,
) -> Result<Vec<FrameCount>> {
    let mut counted = Vec::with_capacity(paths.len());
    for (c, chunk) in paths.chunks(64).enumerate() {
        let done: Vec<(FrameCount, Option<Vec<u8>>)> = chunk
            .par_iter()
            .enumerate()
            .map_init(
                || Counter::new(config),
                |counter, (i, path)| {
                    let w = 64 * c + i;
                    let img = frames::read(path).map_err(|e| bad(e.to_string()))?;
                    let count = counter.count(&img, roi);
                    let o = if overlay_every > 0 && w.is_multiple_of(overlay_every) {
                        Some(frames::png(&overlay(&img, &count, roi, config.detect.led_size, &format!("window {w}")))?)
                    } else {
                        None
                    };
                    if let Some((done, total)) = progress {
                        let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                        if k % 16 == 0 || k == total {
                            eprint!("\r{k}/{total} frames");
                        }
                    }
                    Ok((count, o))
                },
            )
            .collect::<Result<_>>()?;
        for (i, (count, o)) in done.into_iter().enumerate() {
            if let Some(bytes) = o {
                on_overlay(64 * c + i, bytes)?;
            }
            counted.push(count);
        }
    }
    Ok(counted)
}

/// A folder removed when dropped (frames extracted from a video).
struct TempDir(PathBuf);

impl TempDir {
    fn new(beside: &Path) -> Result<TempDir> {
        let parent = if beside.exists() {
            beside.to_path_buf()
        } else {
            beside.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf)
        };
        let parent = if parent.as_os_str().is_empty() { PathBuf::from(".") } else { parent };
        let dir = parent.join(format!(".kilobee-frames-{}", std::process::id()));
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        Ok(TempDir(dir))
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
