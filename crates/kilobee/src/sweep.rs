//! `kilobee sweep` and `kilobee merge`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use kilobee_run::Overrides;
use kilobee_run::sweep::{Shard, Sweep, SweepError, claim, merge, run, save_copy};

use crate::bad;

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Scenario file with a [sweep] table.
    scenario: PathBuf,
    /// Output directory: sweep.json (what it holds), tasks/, results and points as CSV and Parquet, sweep.toml.
    #[arg(long)]
    out: PathBuf,
    /// Run only shard K of M (tasks t with t mod M = K - 1), e.g. for a Slurm array.
    #[arg(long)]
    shard: Option<String>,
    /// Worker threads (default: all cores). Output does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Seconds one call into a C program may take before the sweep stops with
    /// "hung" (default 10, or $KILOBEE_CALL_TIMEOUT).
    #[arg(long, value_name = "SECONDS")]
    call_timeout: Option<String>,
    #[command(flatten)]
    set: crate::set::SetArgs,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The sweep's scenario file.
    scenario: PathBuf,
    /// Output directory of the merged sweep.
    #[arg(long)]
    out: PathBuf,
    /// Shard output directories.
    #[arg(required = true)]
    shards: Vec<PathBuf>,
    /// The sweep's `--set` changes, as given to `kilobee sweep`.
    #[command(flatten)]
    set: crate::set::SetArgs,
}

fn load(path: &std::path::Path, set: &crate::set::SetArgs) -> Result<(String, Sweep)> {
    let file = path.display().to_string();
    let text =
        kilobee_format::input::read_to_string(path).map_err(|e| bad(format!("cannot read scenario {file}: {e}")))?;
    let edits = set.edits()?;
    let sweep = Sweep::from_toml_edited(&text, &file, &Overrides::default(), &edits).map_err(input)?;
    if let Some(point) = sweep.points.first() {
        crate::set::note_unread(&point.scenario, &edits);
    }
    Ok((text, sweep))
}

/// The file's text as the sweep's copy keeps it: the `--set` changes first,
/// as comments.
fn with_sets(text: &str, set: &crate::set::SetArgs) -> String {
    let mut copy: String = set.given().iter().map(|s| format!("# with --set {s}\n")).collect();
    copy.push_str(text);
    copy
}

fn input(e: SweepError) -> anyhow::Error {
    if e.is_input() { bad(e.to_string()) } else { anyhow::Error::new(e) }
}

pub fn sweep(args: SweepArgs) -> Result<()> {
    let (text, mut sweep) = load(&args.scenario, &args.set)?;
    let shard = match &args.shard {
        None => Shard::ALL,
        Some(s) => Shard::parse(s).ok_or_else(|| bad(format!("--shard = {s}: allowed K/M with 1 <= K <= M")))?,
    };
    crate::set_threads(args.threads)?;
    crate::set_call_timeout(args.call_timeout.as_deref())?;
    claim(&sweep, &args.out).map_err(input)?;
    save_copy(&args.out, &with_sets(&text, &args.set))
        .with_context(|| format!("writing {}/sweep.toml", args.out.display()))?;
    let (_, notes) = sweep.load_programs().map_err(input)?;
    crate::run::print_notes(&notes);
    let mine = shard.tasks(&sweep).len() as u64;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(Some(mine), ProgressDrawTarget::stderr())
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} tasks, {elapsed} elapsed, ETA {eta}")
            .expect("valid template"),
    );
    let p = run(&sweep, &args.out, shard, &|| bar.inc(1)).map_err(input)?;
    bar.finish_and_clear();
    if let Some(first) = p.damaged.first() {
        eprintln!(
            "note: {} damaged task file(s) (unreadable, or failing their checksum) computed again, the first {}",
            p.damaged.len(),
            first.display()
        );
    }
    println!(
        "{} points x {} replicates: {} tasks of this shard already done, {} run now",
        sweep.points.len(),
        sweep.replicates,
        p.done_before,
        p.ran
    );
    if p.complete {
        println!("wrote {}/results.csv and points.csv", args.out.display());
    } else {
        println!("shard {}/{} done; `kilobee merge` the shard directories when all have run", shard.index, shard.count);
    }
    Ok(())
}

pub fn merge_shards(args: MergeArgs) -> Result<()> {
    let (text, sweep) = load(&args.scenario, &args.set)?;
    merge(&sweep, &args.out, &args.shards, &with_sets(&text, &args.set)).map_err(input)?;
    println!("wrote {}/results.csv and points.csv", args.out.display());
    Ok(())
}
