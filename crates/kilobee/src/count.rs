//! `kilobee count`: LEDs by colour in experiment frames, one frame per window.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use kilobee_run::output::{OutputDir, Row};
use kilobee_video::calibrate::calibrate;
use kilobee_video::count::{Config, FrameCount};
use kilobee_video::count_batch::{CountError, CountOptions, count_frames, estimate_scale, find_region};
use kilobee_video::detect::Lighting;
use kilobee_video::roi::{Roi, RoiChoice};
use kilobee_video::scale::{LedScale, ScaleSource};
use kilobee_video::source::{FrameFiles, FrameSource, VideoError, VideoFrames, VideoOptions};
use kilobee_video::tally::{Acceptance, COUNTS_HEADER, Summary, count_rows};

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
    // The text is clap's help, where [detect] names a TOML table, not a link.
    #[allow(rustdoc::broken_intra_doc_links)]
    #[arg(long)]
    config: Option<PathBuf>,
    /// One LED's blob, pixels across (overrides the config's detect.led_size; default: estimated from the first 8 frames).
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

pub fn run(args: CountArgs) -> Result<()> {
    let (mut config, scale_source) = config(&args)?;
    if args.print_config {
        print!("{}", config.to_toml());
        return Ok(());
    }
    let roi_choice: RoiChoice = args.roi.parse().map_err(|e| bad(format!("--roi {e}")))?;
    crate::set_threads(args.threads)?;
    let source = source(&args)?;
    let roi = find_region(&*source, roi_choice).map_err(counting_error)?;

    if args.calibrate {
        return print_calibration(&*source, &mut config, scale_source, &roi);
    }

    let Some(n) = args.n else { return Err(bad("--n: the number of robots is needed to accept or reject frames")) };
    let acceptance = Acceptance::new(n, args.tolerance).map_err(|e| bad(e.as_flag()))?;
    let Some(out_path) = &args.out else { return Err(bad("--out DIR: where counts.csv and summary.json go")) };
    let scale = led_scale(&*source, &mut config, scale_source, &roi);
    let mut out = OutputDir::create(out_path).with_context(|| format!("creating {}", out_path.display()))?;
    let started = Instant::now();
    if args.overlay_every > 0 {
        std::fs::create_dir_all(out.path().join("overlays")).context("creating overlays/")?;
    }
    let write_overlay = |w: usize, bytes: Vec<u8>| -> Result<()> {
        let mut f = out.file(&format!("overlays/{w:06}.png"))?;
        f.write_all(&bytes)?;
        f.flush()?;
        Ok(())
    };
    let show = |k: usize, total: usize| {
        if k.is_multiple_of(16) || k == total {
            eprint!("\r{k}/{total} frames");
        }
    };
    let progress: &(dyn Fn(usize, usize) + Sync) = if args.quiet { &|_, _| {} } else { &show };
    let options = CountOptions::with_overlays(args.overlay_every);
    let counted = count_frames(&*source, &config, &roi, &options, progress, write_overlay).map_err(counting_error)?;
    if !args.quiet {
        eprint!("\r\x1b[K");
    }
    let seconds = started.elapsed().as_secs_f64();
    if let Some(first) =
        counted.iter().find_map(|c| c.unreadable.as_ref()).filter(|_| counted.iter().all(|c| c.unreadable.is_some()))
    {
        return Err(bad(format!("every frame unreadable, the first: {first}")));
    }

    let summary = Summary::new(&counted, acceptance, roi, &config, &scale, seconds);
    write_tables(&mut out, &*source, &counted, &summary, acceptance)?;
    out.commit().with_context(|| format!("writing {}", out_path.display()))?;
    drop(source);
    for line in summary.explain() {
        eprintln!("{line}");
    }
    println!(
        "{} frames, {} accepted ({} rejected: total != {n}{}{}), {:.1} frames/s; region {roi}",
        summary.frames,
        summary.accepted,
        summary.rejected,
        if args.tolerance > 0 { format!(" +- {}", args.tolerance) } else { String::new() },
        if summary.damaged > 0 { format!(", {} unreadable", summary.damaged) } else { String::new() },
        summary.frames_per_second
    );
    println!("wrote {}", out_path.display());
    Ok(())
}

/// The LED scale to count with: the one given, or (with neither --led-size
/// nor the config's detect.led_size) estimated from the first frames and
/// put into `config`, said in one line on stderr.
fn led_scale(source: &dyn FrameSource, config: &mut Config, given: Option<ScaleSource>, roi: &Roi) -> LedScale {
    if let Some(from) = given {
        return LedScale::given(config.detect.led_size, from);
    }
    let scale = estimate_scale(source, roi, &config.detect);
    config.detect.led_size = scale.led_size;
    match (&scale.note, &scale.diameters) {
        (Some(note), _) => eprintln!("note: {note} (give --led-size)"),
        (None, Some(d)) => eprintln!(
            "led_size {} px, estimated from {} isolated blobs in {} frame(s) (median diameter {:.1} px); --led-size overrides",
            scale.led_size, scale.blobs, scale.frames, d.median
        ),
        (None, None) => {}
    }
    scale
}

/// --calibrate: the clusters of every blob of the frames, and thresholds
/// and an LED size proposed from them.
fn print_calibration(
    source: &dyn FrameSource,
    config: &mut Config,
    given: Option<ScaleSource>,
    roi: &Roi,
) -> Result<()> {
    // The blobs' sizes propose a scale even when one is given: that is what calibrating checks.
    let proposed = estimate_scale(source, roi, &config.detect);
    if given.is_none() {
        config.detect.led_size = proposed.led_size;
    }
    let no_overlay = |_, _| Ok::<(), CountError>(());
    let counted =
        count_frames(source, config, roi, &CountOptions::default(), &|_, _| {}, no_overlay).map_err(counting_error)?;
    let unreadable = counted.iter().filter(|c| c.unreadable.is_some()).count();
    let leds: Vec<_> = counted.into_iter().flat_map(|c| c.leds).collect();
    let skipped = if unreadable > 0 { format!(" ({unreadable} unreadable, left out)") } else { String::new() };
    println!(
        "{} blobs in {} frame(s){skipped}, region {roi}, led_size {}",
        leds.len(),
        source.len(),
        config.detect.led_size
    );
    println!("{}", calibrate(&leds, &config.colour).with_led_size(proposed));
    Ok(())
}

/// counts.csv and summary.json into `out`.
fn write_tables(
    out: &mut OutputDir,
    source: &dyn FrameSource,
    counted: &[FrameCount],
    summary: &Summary,
    acceptance: Acceptance,
) -> Result<()> {
    let mut csv = out.file("counts.csv")?;
    writeln!(csv, "{COUNTS_HEADER}")?;
    let mut row = Row::new();
    for r in count_rows(source, counted, acceptance) {
        row.int(r.window).text(&r.frame);
        r.counts.iter().for_each(|&k| {
            row.int(k);
        });
        row.int(r.total).text(if r.accepted { "true" } else { "false" });
        row.text(&r.reason.map(|x| x.to_string()).unwrap_or_default());
        row.write_to(&mut csv)?;
    }
    csv.flush()?;
    drop(csv);
    let mut s = out.file("summary.json")?;
    writeln!(s, "{}", serde_json::to_string_pretty(summary)?)?;
    s.flush()?;
    Ok(())
}

/// The config file's thresholds (or the defaults), with --led-size and
/// --lighting over them, and where the LED size came from (`None`: to be
/// estimated from the frames).
fn config(args: &CountArgs) -> Result<(Config, Option<ScaleSource>)> {
    let mut source = None;
    let mut config = match &args.config {
        Some(p) => {
            let text = kilobee_format::input::read_to_string(p)
                .map_err(|e| bad(format!("cannot read config {}: {e}", p.display())))?;
            if Config::sets_led_size(&text) {
                source = Some(ScaleSource::Config);
            }
            Config::from_toml(&text).map_err(|e| bad(format!("{}: {e}", p.display())))?
        }
        None => Config::default(),
    };
    if let Some(size) = args.led_size {
        config.detect.led_size = size;
        source = Some(ScaleSource::Given);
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
    Ok((config, source))
}

const NO_FRAMES: &str = "no frames: give FRAME... (PNG or JPEG) or --video FILE --every K";

/// The frame files, or the frames of --video extracted beside --out.
fn source(args: &CountArgs) -> Result<Box<dyn FrameSource>> {
    match (&args.video, args.frames.is_empty()) {
        (Some(_), false) => Err(bad("give frames or --video, not both")),
        (None, true) => Err(bad(NO_FRAMES)),
        (None, false) => {
            // A file that is not there is a typo: said before anything is counted.
            if let Some(p) = args.frames.iter().find(|p| !p.exists()) {
                return Err(bad(format!("{}: no such file", p.display())));
            }
            Ok(Box::new(FrameFiles::new(args.frames.clone())))
        }
        (Some(video), true) => {
            let Some(every) = args.every else {
                return Err(bad(
                    "--video needs --every K (frames per window; 206 for 800 loops of 10.3 ms at 25 frames/s)",
                ));
            };
            let options = VideoOptions::new(every, args.start).map_err(|e| bad(e.as_flag()))?;
            let beside = args.out.as_deref().unwrap_or(Path::new("."));
            match VideoFrames::extract(video, &options, beside) {
                Ok(frames) => Ok(Box::new(frames)),
                Err(VideoError::NoSuchFile(_)) => Err(bad(format!("--video {}: no such file", video.display()))),
                Err(e @ VideoError::Unavailable(_)) => Err(bad(e.to_string())),
                Err(VideoError::NoFrames { .. }) => {
                    Err(bad(format!("--video {}: no frames after --start = {} s", video.display(), args.start)))
                }
                // ffmpeg could not decode it: a corrupt or unsupported file is the user's to fix.
                Err(VideoError::Extract(kilobee_video::frames::FrameError::Ffmpeg { message, .. })) => {
                    Err(bad(format!("--video {}: not a video ffmpeg can read ({message})", video.display())))
                }
                Err(e) => Err(e.into()),
            }
        }
    }
}

/// An unreadable frame is the user's to fix (exit 2); anything else is a failure.
fn counting_error(e: impl Into<anyhow::Error>) -> anyhow::Error {
    let e = e.into();
    match e.downcast::<CountError>() {
        Ok(CountError::Read(f)) => bad(f.to_string()),
        Ok(CountError::NoFrames) => bad(NO_FRAMES),
        Ok(e) => e.into(),
        Err(e) => e,
    }
}
