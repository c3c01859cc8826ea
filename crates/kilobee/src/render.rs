//! `kilobee render`: synthetic camera frames of a recorded kilobots run.

use std::fs::File;
use std::io::{BufReader, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use kilobee_run::output::{OutputDir, Row};
use kilobee_video::frames;
use kilobee_video::render::{RenderParams, Scene, render};
use kilobee_video::trajectory::{Frame, TrajectoryError, for_each_frame};
use kilobee_view::replay::Facts;
use rayon::prelude::*;

use crate::bad;

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Output directory of a kilobots run recorded with `[record] trajectory_every`.
    dir: PathBuf,
    /// Directory for the frames (frame_000000.jpg, ...) and truth.csv.
    #[arg(long)]
    out: PathBuf,
    /// The replicate to draw.
    #[arg(long, default_value_t = 0)]
    replicate: u64,
    /// A frame every this many loops (default: one per decision window); a
    /// multiple of the run's trajectory_every.
    #[arg(long)]
    every: Option<u64>,
    #[arg(long, default_value_t = 1920)]
    width: u32,
    #[arg(long, default_value_t = 1080)]
    height: u32,
    /// Pixels per cm (default: the arena fills 95% of the height).
    #[arg(long)]
    scale: Option<f64>,
    /// Diameter of an LED's glow, pixels.
    #[arg(long, default_value_t = 10.0)]
    led_size: f64,
    /// Lights on: a bright floor and small LED spots, instead of a dark room.
    #[arg(long)]
    lights: bool,
    /// Gaussian blur, pixels (standard deviation).
    #[arg(long, default_value_t = 0.8)]
    blur: f64,
    /// Sensor noise, grey levels (standard deviation).
    #[arg(long, default_value_t = 2.0)]
    noise: f64,
    /// Illumination falling by this fraction across the frame.
    #[arg(long, default_value_t = 0.3)]
    gradient: f64,
    /// No floor reflections or specular highlights.
    #[arg(long)]
    no_reflections: bool,
    /// JPEG quality (1-100); 0 writes PNG.
    #[arg(long, default_value_t = 75)]
    quality: u8,
    /// Seed of the camera noise (default: the run's seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Also assemble the frames into this mp4 (needs ffmpeg), at 25 frames/s.
    #[arg(long)]
    video: Option<PathBuf>,
    /// Worker threads (default: all cores). Output does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
}

fn facts(dir: &Path) -> Result<Facts> {
    let f = kilobee_view::replay::facts(dir).map_err(|e| bad(e.to_string()))?;
    if f.level != "kilobots" {
        return Err(bad(format!(
            "{}: level is not kilobots: render draws emulated robots",
            dir.join("scenario.toml").display()
        )));
    }
    Ok(f)
}

/// The header of truth.csv: what a perfect counter sees.
pub use kilobee_format::columns::TRUTH_HEADER;

pub fn run(args: RenderArgs) -> Result<()> {
    let run = facts(&args.dir)?;
    let traj = args.dir.join("trajectory.csv");
    if run.every == 0 || !traj.exists() {
        return Err(bad(format!(
            "{} has no trajectory: set `[record] trajectory_every` (e.g. to the window, {}) in the scenario and run it again",
            args.dir.display(),
            run.window
        )));
    }
    let every = args.every.unwrap_or(run.window);
    if every == 0 || !every.is_multiple_of(run.every) {
        return Err(bad(format!(
            "--every = {every}: allowed a multiple of the run's record.trajectory_every = {}",
            run.every
        )));
    }
    let params = RenderParams {
        width: args.width,
        height: args.height,
        scale: args.scale,
        led_size: args.led_size,
        lights: args.lights,
        blur: args.blur,
        noise: args.noise,
        gradient: args.gradient,
        reflections: !args.no_reflections,
    };
    params.validate().map_err(|e| bad(format!("--{}", e.replace('_', "-"))))?;
    if args.quality > 100 {
        return Err(bad(format!("--quality = {}: allowed [0, 100] (0 = PNG)", args.quality)));
    }
    if args.video.is_some() {
        frames::ffmpeg_available().map_err(|e| bad(e.to_string()))?;
    }
    crate::set_threads(args.threads)?;
    let seed = args.seed.unwrap_or(run.seed);
    let ext = if args.quality == 0 { "png" } else { "jpg" };

    let mut out = OutputDir::create(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let mut truth = out.file("truth.csv")?;
    writeln!(truth, "{TRUTH_HEADER}")?;
    let mut batch: Vec<Frame> = Vec::new();
    let mut written = 0u64;
    let mut flush = |batch: &mut Vec<Frame>, out: &mut OutputDir, truth: &mut dyn Write| -> Result<u64> {
        let encoded: Vec<Result<Vec<u8>>> = batch
            .par_iter()
            .enumerate()
            .map(|(i, f)| {
                let scene = Scene { arena_radius: run.arena_radius, bot_diameter: run.bot_diameter, robots: &f.robots };
                let img = render(&scene, &params, seed, written + i as u64);
                Ok(if args.quality == 0 { frames::png(&img)? } else { frames::jpeg(&img, args.quality)? })
            })
            .collect();
        let mut row = Row::new();
        for (f, bytes) in batch.iter().zip(encoded) {
            let name = format!("frame_{written:06}.{ext}");
            let mut w = out.file(&name)?;
            w.write_all(&bytes?)?;
            w.flush()?;
            let c =
                Scene { arena_radius: run.arena_radius, bot_diameter: run.bot_diameter, robots: &f.robots }.counts();
            row.int(written).text(&name).int(f.loop_index);
            c.iter().for_each(|&k| {
                row.int(k);
            });
            row.int(c.iter().sum::<u32>());
            row.write_to(truth)?;
            written += 1;
        }
        batch.clear();
        Ok(written)
    };
    let file = traj.display().to_string();
    let reader = BufReader::new(File::open(&traj).with_context(|| format!("opening {file}"))?);
    let mut seen = false;
    for_each_frame::<_, anyhow::Error>(reader, &file, Some(args.replicate), |f| {
        seen = true;
        if f.loop_index.is_multiple_of(every) {
            batch.push(f);
            if batch.len() == 64 {
                flush(&mut batch, &mut out, &mut truth)?;
            }
        }
        Ok(())
    })
    .map_err(|e| match e.downcast::<TrajectoryError>() {
        Ok(t) => bad(t.to_string()),
        Err(e) => e,
    })?;
    let written = flush(&mut batch, &mut out, &mut truth)?;
    if !seen {
        return Err(bad(format!("--replicate = {}: not in {file}", args.replicate)));
    }
    truth.flush()?;
    drop(truth);
    out.commit().with_context(|| format!("writing {}", args.out.display()))?;
    println!("wrote {written} frames ({}x{}, {ext}) and truth.csv to {}", args.width, args.height, args.out.display());
    if let Some(video) = &args.video {
        frames::assemble(&args.out, ext, 25.0, video)?;
        println!("wrote {}", video.display());
    }
    Ok(())
}
