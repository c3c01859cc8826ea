//! `kilobee calibrate`: fits the robot model's channel and clock to serial
//! logs of real robots (kilobee-calibrate).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use kilobee_calibrate::format::{BUILT_IN, LogFormat};
use kilobee_calibrate::{CalibrateError, DataSpec, Options, Progress};
use kilobee_run::output::OutputDir;

use crate::bad;

#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Serial logs (of real robots, or of emulated ones).
    #[arg(required = true, value_name = "LOG")]
    logs: Vec<PathBuf>,
    /// The set-up scenario that simulates the logs' experiment (scenarios/calibration-*.toml):
    /// once for every LOG, or once per LOG in order.
    #[arg(long, required = true, value_name = "SCENARIO")]
    setup: Vec<PathBuf>,
    /// Output directory: fitted.toml, report.csv, report.md and figures (created if needed).
    #[arg(long)]
    out: PathBuf,
    /// The logs' line format: a TOML file (robots/formats/) or a built-in (messages, distance, timing);
    /// once for every LOG or once per LOG. Default: the built-in format of the set-up's program.
    #[arg(long, value_name = "CONFIG")]
    format: Vec<String>,
    /// Parameters to fit, comma-separated dotted scenario keys (ir.peak,ir.rx_spread,...).
    /// Default: those the logs identify (docs/calibrate.md).
    #[arg(long, value_delimiter = ',', value_name = "KEYS")]
    fit: Option<Vec<String>>,
    #[command(flatten)]
    set: crate::set::SetArgs,
    /// Seed of every simulation and of the bootstrap (default: the first set-up's seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Simulations of every data set the optimiser may make (1: compare at the start values only).
    #[arg(long, default_value_t = 80)]
    evaluations: usize,
    /// Leave a sender out of the logs (a robot that shared another's id): ID for every LOG,
    /// ID@LOG for one (LOG as given or its file name). Repeatable.
    #[arg(long = "leave-out", value_name = "ID[@LOG]")]
    leave_out: Vec<String>,
    /// Worker threads (default: all cores). Output does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

/// One value per LOG from a flag given once or once per LOG.
fn per_log<'a, T>(flag: &str, given: &'a [T], logs: usize) -> Result<Vec<Option<&'a T>>> {
    match given.len() {
        0 => Ok(vec![None; logs]),
        1 => Ok(vec![given.first(); logs]),
        n if n == logs => Ok(given.iter().map(Some).collect()),
        n => Err(bad(format!("{flag} given {n} times for {logs} logs: allowed once (for every LOG) or once per LOG"))),
    }
}

/// A `--format` value: a built-in name or a file.
fn read_format(value: &str) -> Result<LogFormat> {
    if let Some(f) = LogFormat::built_in(value) {
        return Ok(f);
    }
    let path = Path::new(value);
    if !path.exists() {
        return Err(bad(format!(
            "--format {value}: no such file: allowed a format file or a built-in format ({})",
            BUILT_IN.join(", ")
        )));
    }
    LogFormat::from_file(path).map_err(|e| bad(e.to_string()))
}

/// `--leave-out` values as sender ids per log.
fn leave_out(values: &[String], logs: &[PathBuf]) -> Result<Vec<Vec<i64>>> {
    let mut out = vec![Vec::new(); logs.len()];
    for v in values {
        let (id, log) = match v.split_once('@') {
            Some((id, log)) => (id, Some(log)),
            None => (v.as_str(), None),
        };
        let id: i64 =
            id.trim().parse().map_err(|_| bad(format!("--leave-out {v}: allowed ID or ID@LOG, ID a robot id")))?;
        match log {
            None => out.iter_mut().for_each(|l| l.push(id)),
            Some(log) => {
                let matches: Vec<usize> = (0..logs.len())
                    .filter(|&i| logs[i] == Path::new(log) || logs[i].file_name().is_some_and(|n| n == log))
                    .collect();
                if matches.is_empty() {
                    return Err(bad(format!("--leave-out {v}: {log} is none of the LOG files given")));
                }
                matches.into_iter().for_each(|i| out[i].push(id));
            }
        }
    }
    Ok(out)
}

/// The data sets: logs sharing a set-up and a format are one.
fn data_sets(args: &CalibrateArgs) -> Result<Vec<DataSpec>> {
    let n = args.logs.len();
    let setups = per_log("--setup", &args.setup, n)?;
    let formats = per_log("--format", &args.format, n)?;
    let left = leave_out(&args.leave_out, &args.logs)?;
    let mut sets: Vec<(PathBuf, Option<String>, DataSpec)> = Vec::new();
    for i in 0..n {
        let setup = setups[i].expect("--setup is required").clone();
        let format_name = formats[i].cloned();
        match sets.iter_mut().find(|(s, f, _)| *s == setup && *f == format_name) {
            Some((_, _, spec)) => {
                spec.logs.push(args.logs[i].clone());
                spec.leave_out.push(left[i].clone());
            }
            None => {
                let format = format_name.as_deref().map(read_format).transpose()?;
                let spec = DataSpec {
                    logs: vec![args.logs[i].clone()],
                    setup: setup.clone(),
                    format,
                    leave_out: vec![left[i].clone()],
                };
                sets.push((setup, format_name, spec));
            }
        }
    }
    Ok(sets.into_iter().map(|(_, _, s)| s).collect())
}

/// A library error as the command reports it: bad input (exit 2) as one
/// line, a scenario's or a run's own error kept for main's exit codes.
fn reported(e: CalibrateError) -> anyhow::Error {
    match e {
        CalibrateError::Scenario(e) => anyhow::Error::new(e),
        CalibrateError::Run(e) => anyhow::Error::new(e),
        e if e.is_bad_input() => bad(e.to_string()),
        e => anyhow::Error::new(e),
    }
}

pub fn run(args: CalibrateArgs) -> Result<()> {
    if args.evaluations == 0 {
        return Err(bad("--evaluations = 0: allowed an integer >= 1 (1 compares at the start values only)"));
    }
    let mut options = Options::new(data_sets(&args)?);
    options.fit = args.fit.clone().map(|keys| keys.into_iter().map(|k| k.trim().to_string()).collect());
    if let Some(keys) = &options.fit
        && keys.iter().any(String::is_empty)
    {
        return Err(bad("--fit: an empty key: allowed comma-separated dotted keys (ir.peak,ir.rx_spread)"));
    }
    options.edits = args.set.edits()?;
    options.seed = args.seed;
    options.optimiser.max_evaluations = args.evaluations;
    crate::set_threads(args.threads)?;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr())
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} evaluations, {msg}, {elapsed} elapsed, ETA {eta}")
            .expect("valid template"),
    );
    let progress = |p: Progress| match p {
        Progress::Started { evaluations } => bar.set_length(evaluations as u64),
        Progress::Evaluated { done, best, .. } => {
            bar.set_position(done as u64);
            bar.set_message(format!("best loss {best:.4}"));
        }
    };
    let calibration = kilobee_calibrate::calibrate(&options, &progress).map_err(reported)?;
    bar.finish_and_clear();
    let mut out = OutputDir::create(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    kilobee_calibrate::write(&calibration, &mut out).map_err(reported)?;
    out.commit().with_context(|| format!("writing {}", args.out.display()))?;
    for d in &calibration.data {
        for n in &d.notes {
            eprintln!("note: {n}");
        }
    }
    for p in &calibration.parameters {
        println!("{} = {} (from {})", p.key, p.value, p.start);
    }
    println!(
        "loss {:.4} -> {:.4} in {} evaluations ({:.1} s); wrote {}",
        calibration.loss_start,
        calibration.loss,
        calibration.evaluations,
        calibration.seconds,
        args.out.display()
    );
    Ok(())
}
