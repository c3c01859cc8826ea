//! `kilobee debug`: one replicate of a kilobots scenario behind a local web
//! page, live and rewindable (kilobee-debug).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kilobee_debug::{DebugError, Server, Session, browser};
use kilobee_run::{Overrides, Scenario};

use crate::{bad, bad_param};

#[derive(Debug, Args)]
pub struct DebugArgs {
    /// A kilobots-level scenario file (any controller, C programs included).
    scenario: PathBuf,
    /// The replicate to debug (the one `kilobee run` runs as replicate R).
    #[arg(long, default_value_t = 0)]
    replicate: u64,
    /// Loops between checkpoints of the whole swarm (a rewind replays at most K - 1 loops).
    #[arg(long, default_value_t = kilobee_debug::CHECKPOINT_EVERY)]
    checkpoint_every: u64,
    /// Port on 127.0.0.1 (default: a free one).
    #[arg(long, default_value_t = 0)]
    port: u16,
    /// Print the address only (a remote machine: forward the port over ssh).
    #[arg(long)]
    no_open: bool,
    /// Save a PNG of the page after --script ran, then exit (needs chromium).
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// The page's scripted actions for --screenshot, comma-separated:
    /// goto:L, step:N, back:N, runto:L, click:ID, links:on.
    #[arg(long, default_value = "")]
    script: String,
    /// Screenshot size, pixels: WIDTHxHEIGHT.
    #[arg(long, default_value = "1200x800")]
    size: String,
}

fn size(s: &str) -> Result<(u32, u32)> {
    let parsed = s.split_once('x').and_then(|(w, h)| Some((w.trim().parse().ok()?, h.trim().parse().ok()?)));
    match parsed {
        Some((w, h)) if (200..=8000).contains(&w) && (200..=8000).contains(&h) => Ok((w, h)),
        _ => Err(bad(format!("--size = {s}: allowed WIDTHxHEIGHT, each in [200, 8000] pixels"))),
    }
}

/// A session's error as the command's: a value out of range names its flag.
fn session_error(e: DebugError) -> anyhow::Error {
    match e {
        DebugError::Param(p) => bad_param(p, &["replicate", "checkpoint_every"]),
        DebugError::Level { .. } | DebugError::ProgramNotLoaded => bad(e.to_string()),
        // As `kilobee run` words and classes it (a placement is bad input).
        DebugError::Run(r) => anyhow::Error::new(*r),
        e => anyhow::Error::new(e),
    }
}

pub fn run(args: DebugArgs) -> Result<()> {
    let file = args.scenario.display().to_string();
    let text = kilobee_format::input::read_to_string(&args.scenario)
        .map_err(|e| bad(format!("cannot read scenario {file}: {e}")))?;
    let scenario = Scenario::from_toml(&text, &file, &Overrides::default())?;
    let size = size(&args.size)?;
    if args.screenshot.is_some() {
        kilobee_view::browser::chromium().map_err(|e| bad(e.to_string()))?;
    }
    let scenario = kilobee_run::program::load(scenario)?;
    let mut session = Session::new(&scenario, args.replicate, args.checkpoint_every).map_err(session_error)?;
    let server = Server::bind(args.port).map_err(|e| bad(e.to_string()))?;
    if let Some(png) = &args.screenshot {
        // Written beside its final name, then renamed: no half-written file.
        let name = png.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "debug.png".into());
        let tmp = png.with_file_name(format!(".{name}.tmp.png"));
        let url = format!("{}#script={}", server.url(), args.script);
        let (tmp_shot, (w, h)) = (tmp.clone(), size);
        let shot = std::thread::spawn(move || browser::screenshot(&url, &tmp_shot, w, h));
        server.serve(&mut session, &|| shot.is_finished())?;
        let taken = shot.join().map_err(|_| anyhow::anyhow!("the screenshot thread panicked"))?;
        if let Err(e) = taken {
            let _ = std::fs::remove_file(&tmp);
            return Err(e.into());
        }
        std::fs::rename(&tmp, png).with_context(|| format!("writing {}", png.display()))?;
        println!("wrote {} (loop {})", png.display(), session.loop_index());
        return Ok(());
    }
    let info = session.info();
    println!(
        "debugging {file}, replicate {}: {} robots, loops 0..={}, a checkpoint every {} loops",
        args.replicate, info.robots, info.last_loop, info.checkpoint_every
    );
    println!("open {}", server.url());
    println!("(only this address with its token drives the session; Ctrl-C or the page's quit ends it)");
    if !args.no_open {
        let opener = if cfg!(target_os = "macos") { "open" } else { "xdg-open" };
        // No browser to open is no failure: the address is printed.
        let _ = std::process::Command::new(opener)
            .arg(server.url())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn();
    }
    server.serve(&mut session, &|| false)?;
    Ok(())
}
