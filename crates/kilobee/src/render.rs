//! `kilobee render`: synthetic camera frames of a recorded kilobots run.

use std::fs::File;
use std::io::{BufReader, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use kilobee_run::output::{OutputDir, Row};
use kilobee_video::camera::{Arena, Camera};
use kilobee_video::frames;
use kilobee_video::render::RenderParams;
use kilobee_video::render_batch::{
    RenderError, RenderOptions, RenderedFrame, TRUTH_HEADER, assemble_video, render_trajectory,
};
use kilobee_view::replay::Facts;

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
    crate::note_run_dir(dir);
    if f.level != "kilobots" {
        return Err(bad(format!(
            "{}: level is not kilobots: render draws emulated robots",
            dir.join("scenario.toml").display()
        )));
    }
    Ok(f)
}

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
    let replicates =
        kilobee_run::scenario::Scenario::from_run_dir(&args.dir).map_err(|e| bad(e.to_string()))?.replicates();
    let options = RenderOptions::new(every, run.every, args.replicate)
        .and_then(|o| o.with_replicates(replicates))
        .map_err(|e| bad(e.as_flag()))?;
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
    let arena = Arena { radius: run.arena_radius, bot_diameter: run.bot_diameter };
    let camera =
        Camera::new(arena, params, args.quality, args.seed.unwrap_or(run.seed)).map_err(|e| bad(e.as_flag()))?;
    if args.video.is_some() {
        frames::ffmpeg_available().map_err(|e| bad(e.to_string()))?;
    }
    crate::set_threads(args.threads)?;

    let mut out = OutputDir::create(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let mut truth = out.file("truth.csv")?;
    writeln!(truth, "{TRUTH_HEADER}")?;
    let file = traj.display().to_string();
    let reader = BufReader::new(File::open(&traj).with_context(|| format!("opening {file}"))?);
    let mut row = Row::new();
    let write = |f: RenderedFrame| -> Result<()> {
        let mut w = out.file(&f.name)?;
        w.write_all(&f.bytes)?;
        w.flush()?;
        row.int(f.index).text(&f.name).int(f.loop_index);
        f.counts.iter().for_each(|&k| {
            row.int(k);
        });
        row.int(f.total());
        row.write_to(&mut truth)?;
        Ok(())
    };
    let written = render_trajectory(reader, &file, &options, &camera, &|_| {}, write).map_err(|e| match e
        .downcast::<RenderError>()
    {
        Ok(RenderError::Trajectory(t)) => bad(t.to_string()),
        Ok(RenderError::NoReplicate { .. }) => bad(format!("--replicate = {}: not in {file}", args.replicate)),
        Ok(e) => e.into(),
        Err(e) => e,
    })?;
    truth.flush()?;
    drop(truth);
    out.commit().with_context(|| format!("writing {}", args.out.display()))?;
    let ext = camera.ext();
    println!("wrote {written} frames ({}x{}, {ext}) and truth.csv to {}", args.width, args.height, args.out.display());
    if let Some(video) = &args.video {
        assemble_video(&args.out, &camera, video)?;
        println!("wrote {}", video.display());
    }
    Ok(())
}
