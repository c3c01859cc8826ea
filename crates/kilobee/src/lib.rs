#![doc = include_str!("../README.md")]

mod analyse;
mod calibrate;
mod count;
mod debug;
#[cfg(unix)]
mod interrupt;
mod mean_field;
mod percolation;
mod plot;
mod render;
mod reproduce;
mod run;
mod set;
mod sweep;
mod view;

use clap::{Parser, Subcommand};

/// Honeybee-like collective decisions in Kilobot swarms.
#[derive(Debug, Parser)]
#[command(name = "kilobee", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

// The doc comments are the help text clap prints: `<S>` there is literal, not HTML.
#[allow(rustdoc::invalid_html_tags)]
#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scenario file at any level; write timeseries.csv, summary.json, scenario.toml.
    Run(run::RunArgs),
    /// Galla's mean-field equations: stationary states, crossover, integration, phase grids.
    #[command(subcommand)]
    MeanField(mean_field::MeanFieldCommand),
    /// Clusters of proximity networks against r_int over many configurations: <S>, S_max/N, <k>, r*.
    Percolation(percolation::PercolationArgs),
    /// Run a scenario's [sweep] axes: point x replicate tasks, resumable and shardable.
    Sweep(sweep::SweepArgs),
    /// Combine shard directories of a sweep into the unsharded output.
    Merge(sweep::MergeArgs),
    /// Stationary statistics, P(f_j), JSD and outcomes of a time series (simulated or real robots).
    Analyse(analyse::AnalyseArgs),
    /// LEDs by colour in experiment frames or video: counts.csv for `kilobee analyse`, overlays to check.
    Count(count::CountArgs),
    /// Synthetic camera frames of a kilobots run recorded with a trajectory (ground truth for count).
    Render(render::RenderArgs),
    /// A kilobots or quenched run recorded with a trajectory as one HTML page to watch in a browser.
    View(view::ViewArgs),
    /// One replicate of a kilobots scenario live in the browser: pause, step, rewind, breakpoints, robots' memory.
    Debug(debug::DebugArgs),
    /// A figure (SVG and PNG) of a sweep's points.csv: quantities against a swept axis.
    Plot(plot::PlotArgs),
    /// Every analysis of the study (docs/study.md): data, figures and DIR/index.html.
    Reproduce(reproduce::ReproduceArgs),
    /// Fit the robot model's channel and clock to robots' serial logs: fitted.toml, report, figures.
    Calibrate(calibrate::CalibrateArgs),
}

/// Input the user can fix: exit code 2.
#[derive(Debug)]
pub struct BadInput(pub String);

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

/// Shorthand for a bad-input error.
pub fn bad(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(BadInput(msg.into()))
}

/// A library's check of a value given as a flag: `names` (the library's
/// snake-case names) shown as the flags the user typed (`r_min` as `--r-min`).
pub fn bad_param(e: kilobee_model::ParamError, names: &[&str]) -> anyhow::Error {
    let text = e.to_string();
    let mut message = String::with_capacity(text.len() + 8);
    let mut word = String::new();
    let flush = |word: &mut String, message: &mut String| {
        if names.contains(&word.as_str()) {
            message.push_str("--");
            message.push_str(&word.replace('_', "-"));
        } else {
            message.push_str(word);
        }
        word.clear();
    };
    for c in text.chars() {
        if c.is_ascii_alphanumeric() || c == '_' {
            word.push(c);
        } else {
            flush(&mut word, &mut message);
            message.push(c);
        }
    }
    flush(&mut word, &mut message);
    bad(message)
}

/// A note on stderr for each program file of a run directory's scenario
/// that is gone or changed since the run (the run's files stay readable:
/// only a new run needs the program).
pub fn note_run_dir(dir: &std::path::Path) {
    if let Ok(s) = kilobee_run::Scenario::from_run_dir(dir) {
        for change in s.program_changes() {
            eprintln!("note: {}: {change}", s.origin());
        }
    }
}

/// Applies `--call-timeout` (seconds) to the program hosts' watchdog.
/// Without the flag, `KILOBEE_CALL_TIMEOUT` is checked before the run.
pub fn set_call_timeout(seconds: Option<&str>) -> anyhow::Result<()> {
    use kilobee_run::host;
    let limit = match seconds {
        Some(s) => host::parse_call_timeout("--call-timeout", s),
        None => host::call_timeout(),
    };
    host::set_call_timeout(limit.map_err(|e| bad(e.to_string()))?);
    Ok(())
}

/// Applies `--threads` to rayon's global pool (default: all cores).
pub fn set_threads(threads: Option<usize>) -> anyhow::Result<()> {
    let limit = thread_limit();
    match threads {
        None => Ok(()),
        Some(n) if n == 0 || n > limit => {
            Err(bad(format!("--threads = {n}: allowed 1 to {limit} (4 x the machine's cores, at most {MAX_THREADS})")))
        }
        Some(n) => {
            use anyhow::Context;
            rayon::ThreadPoolBuilder::new().num_threads(n).build_global().context("starting worker threads")
        }
    }
}

/// Most worker threads `--threads` may ask for, whatever the machine.
const MAX_THREADS: usize = 1024;

/// `--threads` at most 4 x the cores (a thread per core is the most that
/// helps; more only costs memory and start-up), and [`MAX_THREADS`].
fn thread_limit() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    (4 * cores).min(MAX_THREADS)
}

/// A robot program that crashed, exited or hung: exit code 3.
fn is_program_fault(e: &anyhow::Error) -> bool {
    use kilobee_run::{RunError, sweep::SweepError};
    matches!(e.downcast_ref::<RunError>(), Some(RunError::ProgramCrashed { .. }))
        || matches!(e.downcast_ref::<SweepError>(), Some(SweepError::Run(RunError::ProgramCrashed { .. })))
}

fn is_bad_input(e: &anyhow::Error) -> bool {
    e.downcast_ref::<BadInput>().is_some()
        || e.downcast_ref::<kilobee_run::ScenarioError>().is_some()
        || e.downcast_ref::<kilobee_model::ParamError>().is_some()
        // A configuration that cannot be placed: the density is the user's.
        || matches!(e.downcast_ref::<kilobee_run::RunError>(), Some(kilobee_run::RunError::Placement(_)))
}

/// Restores the default action of SIGPIPE (Rust ignores it), so that
/// `kilobee ... | head` ends quietly when the reader goes away instead of
/// panicking on a failed print.
#[cfg(unix)]
fn reset_sigpipe() {
    unsafe extern "C" {
        fn signal(signum: i32, handler: usize) -> usize;
    }
    const SIGPIPE: i32 = 13;
    const SIG_DFL: usize = 0;
    // SAFETY: setting a signal's disposition to its default is always sound.
    unsafe {
        signal(SIGPIPE, SIG_DFL);
    }
}

#[cfg(not(unix))]
fn reset_sigpipe() {}

/// The hidden subcommand a program host runs as (`kilobee_run::host`).
pub const PROGRAM_HOST: &str = "__program-host";

/// Serves the parent process as a program host (the hidden
/// [`PROGRAM_HOST`] subcommand); returns the exit status.
pub fn serve_program_host() -> u8 {
    kilobee_run::host::serve().clamp(0, 255) as u8
}

/// Registers `executable args...` as the command that starts a program host
/// for C replicates, unless `KILOBEE_PROGRAM_HOST=off` asks for them
/// in-process (to debug a program with gdb or valgrind: a crash then ends
/// kilobee). The binary registers itself with [`PROGRAM_HOST`]; the Python
/// package registers its interpreter.
pub fn register_program_host(executable: std::path::PathBuf, args: &[&str]) {
    if std::env::var_os("KILOBEE_PROGRAM_HOST").is_some_and(|v| v == "off") {
        return;
    }
    kilobee_run::host::set_command(executable, args.iter().copied());
}

/// The `kilobee` command: parses `args` (the program name first, as
/// `std::env::args_os` gives them), runs the subcommand and prints its error
/// as one line; returns the exit status (0 done, 1 failed, 2 bad input, 3 a
/// robot program crashed, hung or exited; clap's own 0 or 2 for help and
/// usage errors, 130 or 143 when interrupted). The program host must be
/// registered first ([`register_program_host`]).
pub fn cli_main<I, T>(args: I) -> u8
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    reset_sigpipe();
    #[cfg(unix)]
    interrupt::install();
    let cli = Cli::parse_from(args);
    let result = match cli.command {
        Command::Run(args) => run::run(args),
        Command::MeanField(cmd) => mean_field::run(cmd),
        Command::Percolation(args) => percolation::run_percolation(args),
        Command::Sweep(args) => sweep::sweep(args),
        Command::Merge(args) => sweep::merge_shards(args),
        Command::Analyse(args) => analyse::run(args),
        Command::Count(args) => count::run(args),
        Command::Render(args) => render::run(args),
        Command::View(args) => view::run(args),
        Command::Debug(args) => debug::run(args),
        Command::Plot(args) => plot::run(args),
        Command::Reproduce(args) => reproduce::run(args),
        Command::Calibrate(args) => calibrate::run(args),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            // One line: the chain joined, most specific last.
            // A cause already quoted by the message before it is left out.
            let mut msg: Vec<String> = Vec::new();
            for c in e.chain().map(|c| c.to_string()) {
                if !msg.last().is_some_and(|m| m.ends_with(&c)) {
                    msg.push(c);
                }
            }
            eprintln!("error: {}", msg.join(": "));
            if is_program_fault(&e) {
                3
            } else if is_bad_input(&e) {
                2
            } else {
                1
            }
        }
    }
}
pub use run::write_run_dir;
