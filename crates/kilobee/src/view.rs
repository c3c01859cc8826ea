//! `kilobee view`: a run as one self-contained HTML page.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kilobee_run::output::AtomicFile;
use kilobee_view::replay::ViewError;

use crate::bad;

#[derive(Debug, Args)]
pub struct ViewArgs {
    /// Output directory of a kilobots or quenched run recorded with `[record] trajectory_every`.
    dir: PathBuf,
    /// The page to write (default DIR/view.html).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also save a PNG of the page at --frame (needs chromium).
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// The recorded frame the screenshot shows.
    #[arg(long, default_value_t = 0)]
    frame: usize,
    /// Screenshot size, pixels: WIDTHxHEIGHT.
    #[arg(long, default_value = "1200x800")]
    size: String,
}

pub fn run(args: ViewArgs) -> Result<()> {
    let replay = kilobee_view::replay::read(&args.dir).map_err(|e| match e {
        ViewError::Input(_) | ViewError::Trajectory(_) | ViewError::Row { .. } => bad(e.to_string()),
        e => anyhow::Error::new(e),
    })?;
    crate::note_run_dir(&args.dir);
    let size = parse_size(&args.size)?;
    if args.screenshot.is_some() {
        kilobee_view::browser::chromium().map_err(|e| bad(e.to_string()))?;
    }
    let out = args.out.unwrap_or_else(|| args.dir.join("view.html"));
    let page = kilobee_view::page::page(&replay);
    let mut file = AtomicFile::create(&out).with_context(|| format!("creating {}", out.display()))?;
    file.writer().write_all(page.as_bytes())?;
    file.commit().with_context(|| format!("writing {}", out.display()))?;
    let frames: usize = replay.replicates.iter().map(|r| r.loops.len()).sum();
    println!(
        "wrote {} ({:.1} MB: {} robots, {} replicate(s), {frames} frames); open it in a browser",
        out.display(),
        page.len() as f64 / 1e6,
        replay.facts.n,
        replay.replicates.len()
    );
    if let Some(png) = &args.screenshot {
        let frames = replay.replicates.first().map_or(0, |r| r.loops.len());
        if args.frame >= frames {
            return Err(bad(format!(
                "--frame = {}: allowed [0, {}] (the recorded frames)",
                args.frame,
                frames.saturating_sub(1)
            )));
        }
        kilobee_view::browser::screenshot(&out, &format!("frame={}", args.frame), png, size.0, size.1)?;
        println!("wrote {}", png.display());
    }
    Ok(())
}

fn parse_size(s: &str) -> Result<(u32, u32)> {
    let parsed =
        s.split_once('x').and_then(|(w, h)| Some((w.trim().parse::<u32>().ok()?, h.trim().parse::<u32>().ok()?)));
    match parsed {
        Some((w, h)) if (200..=8000).contains(&w) && (200..=8000).contains(&h) => Ok((w, h)),
        _ => Err(bad(format!("--size = {s}: allowed WIDTHxHEIGHT, each in [200, 8000] pixels"))),
    }
}
