//! `kilobee reproduce`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kilobee_study::{Study, reproduce};

#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output directory: CSV, SVG and PNG per analysis, index.html, timings.csv.
    #[arg(long)]
    out: PathBuf,
    /// Few replicates and short runs (every file, in about a minute): for CI and smoke tests.
    #[arg(long)]
    quick: bool,
    /// Worker threads (default: all cores); results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// No progress lines on stderr.
    #[arg(long)]
    quiet: bool,
}

pub fn run(args: ReproduceArgs) -> Result<()> {
    crate::set_threads(args.threads)?;
    let quiet = args.quiet;
    let report = reproduce(&args.out, Study { quick: args.quick }, &|line| {
        if !quiet {
            eprintln!("{line}");
        }
    })
    .with_context(|| format!("reproducing into {}", args.out.display()))?;
    println!(
        "wrote {} files to {} in {:.1} s; open {}",
        report.files.len(),
        args.out.display(),
        report.seconds,
        args.out.join("index.html").display()
    );
    Ok(())
}
