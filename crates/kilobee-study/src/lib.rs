//! The study: every analysis of the honeybee-rule Kilobot study (SPEC
//! section 7) with the study's own parameters, written as data (CSV) and
//! figures (SVG + PNG) with an `index.html` that shows them all. This is
//! `kilobee reproduce`.
//!
//! The parameter sets are this crate's `scenarios/` files, compiled in
//! ([`SHIPPED`]) so the binary reproduces the study from any directory. Each
//! analysis varies them along its axes (lambda, N, r_int, ...) and runs them
//! through `kilobee-run`'s public API, in memory; every point runs with the
//! seed `stream::point_seed(file seed, tag)`, `tag` fixed per analysis and
//! point, so each file is reproducible on its own. [`Study::quick`] keeps every
//! analysis and every file but runs few replicates and short runs (for CI and
//! smoke tests).
//!
//! One file per group of analyses: `dynamics` (1, 2), `levels` (3 and the
//! JSD and outcome parts of 8), `networks` (4 and the network parts of 8),
//! `space` (5, 6, 7), `initial` (the initial-condition part of 8), `video`
//! (9: LEDs counted in rendered frames); `out` writes the files and the index.
//!
//! # Example
//!
//! ```
//! use kilobee_run::{Overrides, Scenario, Wants, run::run};
//! use kilobee_study::SHIPPED;
//!
//! // The study's well-mixed swarm, as shipped: 35 agents, 100 replicates.
//! let file = SHIPPED.iter().find(|s| s.path == "scenarios/well-mixed-symmetric.toml").unwrap();
//! let scenario = Scenario::from_toml(file.text, file.path, &Overrides { replicates: Some(4), ..Overrides::default() })?;
//! assert_eq!(scenario.swarm.n(), 35);
//! let result = run(&scenario, Wants::default(), &|| {})?;
//! assert_eq!(result.replicates.len(), 4);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The whole study (`no_run`: minutes on two cores):
//!
//! ```no_run
//! use kilobee_study::{Study, reproduce};
//!
//! let report = reproduce("study".as_ref(), Study { quick: false }, &|line| eprintln!("{line}"))?;
//! println!("{} files in {:.0} s", report.files.len(), report.seconds);
//! # Ok::<(), kilobee_study::ReproduceError>(())
//! ```

mod dynamics;
mod initial;
mod levels;
mod networks;
mod out;
mod space;
mod video;

pub(crate) use out::{Cell, Out, Rows};

use std::fs;
use std::io;
use std::path::Path;
use std::time::Instant;

use kilobee_plot::{Colour, Figure, PlotError, Series};
use kilobee_random::stream;
use rayon::prelude::*;
use thiserror::Error;

use kilobee_run::analyse::{Analysis, Series as TimeSeries, analyse};
use kilobee_run::record::{Detection, Wants};
use kilobee_run::run::{RunError, run};
use kilobee_run::scenario::{Overrides, Scenario, ScenarioError};

/// Why the reproduction stopped.
#[derive(Debug, Error)]
pub enum ReproduceError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Run(#[from] RunError),
    #[error(transparent)]
    Plot(#[from] PlotError),
    #[error("{0}")]
    Io(#[from] io::Error),
    #[error(transparent)]
    MeanField(#[from] kilobee_meanfield::IntegrateError),
    #[error(transparent)]
    Param(#[from] kilobee_model::ParamError),
    #[error(transparent)]
    Placement(#[from] kilobee_space::PlacementError),
    /// A shipped scenario file that does not parse, or an edit that does not apply.
    #[error("{file}: {message}")]
    Shipped { file: &'static str, message: String },
    /// The quenched percolation found no threshold for this swarm size.
    #[error("no quenched percolation threshold at N = {0}")]
    NoThreshold(u64),
    /// Runs that an analysis reads were made without the recording it needs.
    #[error("{0} were not recorded")]
    Missing(&'static str),
}

/// A shipped scenario file: its path in the repository and its text.
#[derive(Debug, Clone, Copy)]
pub struct Shipped {
    pub path: &'static str,
    pub text: &'static str,
}

macro_rules! shipped {
    ($path:literal) => {
        Shipped { path: $path, text: include_str!(concat!("../", $path)) }
    };
}

/// Every scenario file the reproduction uses.
pub const SHIPPED: [Shipped; 9] = [
    shipped!("scenarios/symmetric.toml"),
    shipped!("scenarios/asymmetric.toml"),
    shipped!("scenarios/well-mixed-symmetric.toml"),
    shipped!("scenarios/well-mixed-asymmetric.toml"),
    shipped!("scenarios/quenched-symmetric.toml"),
    shipped!("scenarios/quenched-asymmetric.toml"),
    shipped!("scenarios/kilobots-symmetric.toml"),
    shipped!("scenarios/kilobots-asymmetric.toml"),
    shipped!("scenarios/walk.toml"),
];

pub(crate) fn shipped(path: &str) -> Shipped {
    *SHIPPED.iter().find(|s| s.path == path).expect("a shipped scenario")
}

/// The discovery scenarios of the study.
pub(crate) const DISCOVERY: [&str; 2] = ["symmetric", "asymmetric"];

/// Full or quick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Study {
    pub quick: bool,
}

impl Study {
    /// `file` with `edits` (dotted path, value) applied, its seed derived
    /// from `tag`; in quick mode with few replicates and short runs.
    pub(crate) fn scenario(
        &self,
        file: &str,
        edits: &[(&str, toml::Value)],
        tag: u64,
    ) -> Result<Scenario, ReproduceError> {
        let s = shipped(file);
        let scenario = Scenario::from_toml(s.text, s.path, &Overrides::default())?;
        let mut edits: Vec<(&str, toml::Value)> = edits.to_vec();
        if self.quick {
            edits.extend(quick_edits(&scenario.edit(edits.clone())?));
        }
        let scenario = scenario.edit(edits)?;
        Ok(scenario.with_seed(stream::point_seed(scenario.seed(), tag)))
    }

    /// Configurations of a percolation analysis.
    pub(crate) fn configs(&self, full: u64) -> u64 {
        if self.quick { full.min(60) } else { full }
    }

    /// `full` in a full run, `quick` in a quick one.
    pub(crate) fn pick<T>(&self, full: T, quick: T) -> T {
        if self.quick { quick } else { full }
    }
}

/// Quick mode: few replicates, and short kilobots runs.
fn quick_edits(s: &Scenario) -> Vec<(&'static str, toml::Value)> {
    let kilobots = s.level() == kilobee_run::Level::Kilobots;
    let mut edits = vec![("replicates", int(s.replicates().min(if kilobots { 2 } else { 8 })))];
    if kilobots {
        let transient = s.transient().min(20);
        edits.push(("time.transient", int(transient)));
        edits.push(("time.steps", int(s.steps().min(transient + 40))));
    }
    edits
}

/// A float as a TOML value.
pub(crate) fn f(x: f64) -> toml::Value {
    toml::Value::Float(x)
}

/// An integer as a TOML value.
pub(crate) fn int(x: u64) -> toml::Value {
    toml::Value::Integer(x as i64)
}

/// `(pi_1, pi_2)` of a discovery scenario of the study.
pub(crate) fn discovery(scenario: &str) -> (f64, f64) {
    if scenario == "asymmetric" { (0.4, 0.2) } else { (0.3, 0.3) }
}

/// The edits that make a scenario asymmetric (or keep it symmetric).
pub(crate) fn discovery_edits(scenario: &str) -> Vec<(&'static str, toml::Value)> {
    let (a, b) = discovery(scenario);
    vec![("model.sites.0.discovery", f(a)), ("model.sites.1.discovery", f(b))]
}

/// The study's model (q_1 = 7, q_2 = 10) for a discovery scenario.
pub(crate) fn study_model(scenario: &str, lambda: f64, dance: kilobee_model::Dance) -> kilobee_model::Model {
    let (a, b) = discovery(scenario);
    let sites = vec![kilobee_model::Site::new(7.0, a), kilobee_model::Site::new(10.0, b)];
    kilobee_model::Model::new(sites, lambda, dance).expect("the study's model")
}

/// The study's initial proportions at any N: 3/7 dancing for each site, the
/// rest uncommitted (15, 15, 5 at N = 35).
pub(crate) fn study_initial(n: u64) -> toml::Value {
    let d = n * 3 / 7;
    toml::Value::Array(vec![int(n - 2 * d), int(d), int(d)])
}

/// The runs of one scenario: every replicate's series, their analysis and,
/// at the kilobots level when asked, every detection `(replicate, robot,
/// detection)`.
#[derive(Debug, Clone)]
pub(crate) struct Sim {
    /// The scenario run: captions read their numbers from it.
    pub scenario: Scenario,
    pub series: TimeSeries,
    pub analysis: Analysis,
    pub detections: Option<Vec<(u64, u32, Detection)>>,
}

/// Runs every replicate of `scenario` in memory.
pub(crate) fn simulate(scenario: &Scenario, detections: bool) -> Result<Sim, ReproduceError> {
    let wants = Wants { detections, ..Wants::default() };
    let result = run(scenario, wants, &|| {})?;
    let mut series = Vec::with_capacity(result.replicates.len());
    let mut found = detections.then(Vec::new);
    for rep in result.replicates {
        if let Some(f) = found.as_mut() {
            f.extend(rep.detections.into_iter().map(|(robot, d)| (rep.replicate, robot, d)));
        }
        series.push(rep.series);
    }
    let series = TimeSeries { replicates: series, n: Some(scenario.swarm().n()), left_out: 0 };
    let analysis = analyse(&series, scenario.transient() as usize, scenario.model().best_site(), 20);
    Ok(Sim { scenario: scenario.clone(), series, analysis, detections: found })
}

/// Runs many scenarios in parallel, results in input order.
pub(crate) fn simulate_all(scenarios: &[Scenario], detections: bool) -> Result<Vec<Sim>, ReproduceError> {
    scenarios.par_iter().map(|s| simulate(s, detections)).collect()
}

/// Appends the stationary columns of an analysis: `f_j_mean, f_j_std,
/// f_j_sem` for each state, then the same for `q`.
pub(crate) fn stationary_names(k: usize) -> Vec<String> {
    let mut v = Vec::new();
    for j in 0..=k {
        for s in ["mean", "std", "sem"] {
            v.push(format!("f_{j}_{s}"));
        }
    }
    for s in ["mean", "std", "sem"] {
        v.push(format!("q_{s}"));
    }
    v
}

pub(crate) fn stationary_cells(a: &Analysis) -> Vec<Cell> {
    let mut v = Vec::new();
    let sem = a.stationary.sem.clone().unwrap_or_else(|| vec![f64::NAN; a.stationary.mean.len()]);
    for ((&m, &s), &e) in a.stationary.mean.iter().zip(&a.stationary.std).zip(&sem) {
        v.extend([Cell::F(m), Cell::F(s), Cell::F(e)]);
    }
    v.extend([Cell::F(a.consensus.mean), Cell::F(a.consensus.std), Cell::F(a.consensus.sem.unwrap_or(f64::NAN))]);
    v
}

/// Column names: fixed ones, then generated ones.
pub(crate) fn names<'a>(fixed: &[&'a str], more: &'a [String]) -> Vec<&'a str> {
    fixed.iter().copied().chain(more.iter().map(String::as_str)).collect()
}

/// A line figure.
pub(crate) fn figure(title: &str, x: &str, y: &str, series: Vec<Series>) -> Figure {
    Figure { title: title.into(), x_label: x.into(), y_label: y.into(), series }
}

/// Colours of the levels in figures that compare them.
pub(crate) fn level_colour(level: &str) -> Colour {
    match level {
        "kilobots" => (20, 20, 20),
        "well-mixed" => (255, 127, 14),
        "quenched" => (148, 103, 189),
        "mean-field" => (120, 120, 120),
        _ => (140, 86, 75),
    }
}

/// Numbers as a caption lists them: `0, 400, 800`.
pub(crate) fn list<T: std::fmt::Display>(values: &[T]) -> String {
    values.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(", ")
}

/// Lightening of the `i`-th of `n` shades (darkest first).
pub(crate) fn shade(i: usize, n: usize) -> f64 {
    if n <= 1 { 0.0 } else { 0.6 * i as f64 / (n - 1) as f64 }
}

/// What a reproduction wrote.
#[derive(Debug, Clone)]
pub struct Report {
    /// Files relative to the output directory, `index.html` first.
    pub files: Vec<String>,
    /// `(section, title, seconds)` per analysis.
    pub timings: Vec<(usize, String, f64)>,
    pub seconds: f64,
}

/// Runs every analysis into `dir`; `progress` is told when each starts and ends.
///
/// # Errors
///
/// When a run fails or a file cannot be written.
pub fn reproduce(dir: &Path, study: Study, progress: &dyn Fn(&str)) -> Result<Report, ReproduceError> {
    fs::create_dir_all(dir)?;
    let mut out = Out { dir: dir.to_path_buf(), sections: Vec::new() };
    let start = Instant::now();
    let step = |out: &mut Out,
                number: usize,
                title: &str,
                body: &mut dyn FnMut(&mut Out) -> Result<(), ReproduceError>|
     -> Result<(), ReproduceError> {
        progress(&format!("[{number}] {title} ..."));
        let t = Instant::now();
        out.section(number, title);
        body(out)?;
        let s = t.elapsed().as_secs_f64();
        out.current().seconds = s;
        progress(&format!("[{number}] {title}: {s:.1} s"));
        Ok(())
    };
    let mut thresholds = networks::Thresholds::default();
    let mut runs = None;
    // Section 3 runs first: its runs (every level over lambda) also feed
    // sections 1 and 8, and its time includes them.
    step(&mut out, 3, "Stationary fractions and consensus against lambda at every level", &mut |out| {
        runs = Some(levels::run_levels(study)?);
        levels::levels_vs_lambda(out, runs.as_ref().expect("just run"))
    })?;
    step(
        &mut out,
        1,
        "Emulated robots: fractions over time and stationary distributions (runs timed in 3)",
        &mut |out| dynamics::kilobot_dynamics(out, runs.as_ref().expect("run in section 3")),
    )?;
    step(&mut out, 2, "Well-mixed runs against the ODE; phase diagrams; lambda* against pi", &mut |out| {
        dynamics::well_mixed_and_mean_field(out, study)
    })?;
    step(&mut out, 4, "Clusters against r_int: quenched and emulated robots", &mut |out| {
        thresholds = networks::percolation(out, study)?;
        Ok(())
    })?;
    step(&mut out, 5, "Quenched stationary fractions against lambda for r_int from 3 to 12 cm", &mut |out| {
        space::quenched_radii(out, study)
    })?;
    let mut over_n = Vec::new();
    step(&mut out, 6, "Stationary f_2 and Q against N, r_int and eta / eta*", &mut |out| {
        over_n = space::density_and_range(out, study, &thresholds)?;
        Ok(())
    })?;
    // Section 7 reads the emulated runs of section 6 (whose time it shares).
    step(&mut out, 7, "Distinct robots detected per window (runs timed in 6)", &mut |out| {
        space::detections(out, &over_n)
    })?;
    step(&mut out, 8, "Scaling, degrees, JSD, outcomes, initial conditions", &mut |out| {
        networks::scaling_and_degrees(out, study, &thresholds)?;
        levels::divergence_and_outcomes(out, runs.as_ref().expect("run in section 3"))?;
        initial::initial_conditions(out, study)
    })?;
    step(&mut out, 9, "LEDs counted in rendered camera frames against the emulator", &mut |out| {
        video::counting(out, study)
    })?;
    let total = start.elapsed().as_secs_f64();
    out.sections.sort_by_key(|s| s.number);
    out.write_index(study, total)?;
    Ok(Report {
        files: out.files(),
        timings: out.sections.iter().map(|s| (s.number, s.title.clone(), s.seconds)).collect(),
        seconds: total,
    })
}
