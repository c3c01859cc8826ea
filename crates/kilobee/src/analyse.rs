//! `kilobee analyse`.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kilobee_run::analyse::{Options, analyse_checked, check_n, histograms_csv, read_series};
use kilobee_run::output::OutputDir;

use crate::{bad, bad_param};

#[derive(Debug, Args)]
pub struct AnalyseArgs {
    /// A time series: kilobee's timeseries.csv, `window,f_0,..`, real robots'
    /// LED counts `window,red,green,blue`, or `kilobee count`'s counts.csv.
    file: PathBuf,
    /// Robots per experiment: divides LED counts and gives exact histogram bins k/N.
    #[arg(long)]
    n: Option<u64>,
    /// Time points (windows) left out at the start.
    #[arg(long, default_value_t = 50)]
    transient: usize,
    /// The best site (1-based) for the consensus Q.
    #[arg(long, default_value_t = 2)]
    best: usize,
    /// Equal histogram bins on [0, 1] when N is unknown.
    #[arg(long, default_value_t = 36)]
    bins: usize,
    /// Write analysis.json and histograms.csv here.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(args: AnalyseArgs) -> Result<()> {
    let file = args.file.display().to_string();
    let text =
        kilobee_format::input::read_to_string(&args.file).map_err(|e| bad(format!("cannot read {file}: {e}")))?;
    const FLAGS: [&str; 4] = ["n", "bins", "best", "transient"];
    let n = check_n(args.n).map_err(|e| bad_param(e, &FLAGS))?;
    let options = Options::new(args.transient, args.best, args.bins).map_err(|e| bad_param(e, &FLAGS))?;
    let series = read_series(&text, &file, n).map_err(|e| bad(e.to_string()))?;
    if series.left_out > 0 {
        let s = if series.left_out == 1 { "" } else { "s" };
        eprintln!("note: left out {} rejected frame{s} (accepted = false)", series.left_out);
    }
    let a = analyse_checked(&series, &options).map_err(|e| bad_param(e, &FLAGS))?;
    let json = serde_json::to_string_pretty(&a)?;
    if let Some(out) = &args.out {
        let mut dir = OutputDir::create(out).with_context(|| format!("creating {}", out.display()))?;
        {
            let mut w = dir.file("analysis.json")?;
            writeln!(w, "{json}")?;
            w.flush()?;
        }
        {
            let mut w = dir.file("histograms.csv")?;
            w.write_all(histograms_csv(&a).as_bytes())?;
            w.flush()?;
        }
        dir.commit()?;
    }
    println!("{json}");
    Ok(())
}
