//! `kilobee run`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use kilobee_run::output::OutputDir;
use kilobee_run::run::Statistics;
use kilobee_run::{Level, Overrides, Scenario};

use crate::bad;

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum LevelArg {
    MeanField,
    WellMixed,
    Quenched,
    Kilobots,
}

impl From<LevelArg> for Level {
    fn from(l: LevelArg) -> Level {
        match l {
            LevelArg::MeanField => Level::MeanField,
            LevelArg::WellMixed => Level::WellMixed,
            LevelArg::Quenched => Level::Quenched,
            LevelArg::Kilobots => Level::Kilobots,
        }
    }
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Output directory (created if needed; files in it are replaced).
    #[arg(long)]
    out: PathBuf,
    /// Level to run, overriding the file's `level`.
    #[arg(long, value_enum)]
    level: Option<LevelArg>,
    /// Seed, overriding the file's `seed`.
    #[arg(long)]
    seed: Option<u64>,
    /// Replicates, overriding the file's `replicates`.
    #[arg(long)]
    replicates: Option<u64>,
    /// Worker threads (default: all cores). Output does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Seconds one call into a C program may take before the run stops with
    /// "hung" (default 10, or $KILOBEE_CALL_TIMEOUT).
    #[arg(long, value_name = "SECONDS")]
    call_timeout: Option<String>,
    #[command(flatten)]
    set: crate::set::SetArgs,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

/// The load step's build notes (compiler warnings, avr-gcc's warnings and
/// sizes, the per-robot footprint), on stderr once before the run.
pub fn print_notes(notes: &[String]) {
    for n in notes {
        eprintln!("note: {n}");
    }
}

/// What the load step noticed about a scenario's C program, on stderr once
/// before the run.
pub fn print_program_notes(scenario: &Scenario, notes: &[String]) {
    print_notes(notes);
    if scenario.program().is_some_and(|p| p.obstacles_callback) {
        eprintln!(
            "note: the program's obstacles callback is not used: kilobee's arena wall (arena.radius) keeps robots in"
        );
    }
}

pub fn run(args: RunArgs) -> Result<()> {
    let file = args.scenario.display().to_string();
    let text = kilobee_format::input::read_to_string(&args.scenario)
        .map_err(|e| bad(format!("cannot read scenario {file}: {e}")))?;
    let overrides = Overrides { level: args.level.map(Level::from), seed: args.seed, replicates: args.replicates };
    let edits = args.set.edits()?;
    let scenario = Scenario::from_toml_edited(&text, &file, &overrides, &edits)?;
    crate::set::note_unread(&scenario, &edits);
    let (scenario, notes) = kilobee_run::program::load_with_notes(scenario)?;
    crate::set_threads(args.threads)?;
    crate::set_call_timeout(args.call_timeout.as_deref())?;

    let replicates = scenario.effective_replicates();
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(Some(replicates), ProgressDrawTarget::stderr())
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} replicates, {elapsed} elapsed, ETA {eta}")
            .expect("valid template"),
    );

    print_program_notes(&scenario, &notes);
    let summary = write_run_dir(&scenario, &args.out, &|| bar.inc(1))?;
    bar.finish_and_clear();

    print_summary(&summary);
    println!("wrote {}", args.out.display());
    Ok(())
}

/// Runs a loaded `scenario` into the run directory `dir`, committed
/// atomically: what `kilobee run SCENARIO --out DIR` writes (the Python
/// package's `run(..., out=DIR)` calls this too, so both write the same bytes).
///
/// # Errors
///
/// [`crate::BadInput`] when `dir` holds a sweep; the run's
/// [`kilobee_run::RunError`]; an I/O error creating or committing `dir`.
///
/// # Complexity
///
/// As [`kilobee_run::files::write_run`].
pub fn write_run_dir(
    scenario: &Scenario,
    dir: &std::path::Path,
    progress: &(dyn Fn() + Sync),
) -> Result<kilobee_run::Summary> {
    if dir.join("sweep.json").exists() {
        return Err(bad(format!(
            "{}: holds a sweep (sweep.json); a directory holds one run or one sweep: use another --out",
            dir.display()
        )));
    }
    let mut out = OutputDir::create(dir).with_context(|| format!("creating {}", dir.display()))?;
    let summary = kilobee_run::files::write_run(scenario, &mut out, progress)?;
    out.commit().with_context(|| format!("writing {}", dir.display()))?;
    Ok(summary)
}

/// The summary's lines on stdout: the model's fractions and `Q`, or a camera
/// run's mean robots per colour; detections when there are any.
fn print_summary(summary: &kilobee_run::Summary) {
    let head = format!("{} run, seed {}, {} replicate(s)", summary.level, summary.seed, summary.replicates);
    match &summary.statistics {
        Statistics::Model(m) => {
            let fmt = |v: &[f64]| v.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(", ");
            let (f, q) = (fmt(&m.stationary.mean), &m.consensus);
            println!("{head}: stationary f = [{f}], Q = {:.4} (std {:.4})", q.mean, q.std);
        }
        Statistics::Camera(c) => {
            let counts = c.colours.0.iter().map(|(name, s)| format!("{name} {:.2}", s.mean)).collect::<Vec<_>>();
            println!("{head}, camera counts (no model): mean robots per colour {}", counts.join(", "));
        }
    }
    if let Some(robots) = summary.robots {
        println!("{} of {robots} robots counted (the others are in groups with counted = false)", summary.n);
    }
    if let Some(d) = &summary.detected {
        println!("uncommitted robots detected {:.2} distinct robots per window (std {:.2})", d.mean, d.std);
    }
}
