#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

mod channel;
mod columns;
mod detected;
mod dynamics;
mod heard;
mod initial;
mod levels;
mod look;
mod networks;
mod out;
mod phase;
mod setup;
mod sim;
mod space;
mod video;

pub(crate) use columns::{Columns, mean_std_cells, stationary_cells};
pub(crate) use look::{figure, level_colour, list, shade};
pub(crate) use out::{Cell, Drawn, Out, Rows};
pub(crate) use sim::{Sim, simulate, simulate_all};

use std::fs;
use std::io;
use std::path::Path;
use std::time::Instant;

use kilobee_plot::PlotError;
use kilobee_random::stream;
use thiserror::Error;

use kilobee_run::run::RunError;
use kilobee_run::scenario::{Overrides, Scenario, ScenarioError};

/// Why the reproduction stopped.
#[derive(Debug, Error)]
pub enum ReproduceError {
    /// A shipped scenario file that does not load, or an edit of it (a swept
    /// value, or quick mode's cuts) that does not apply.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A simulation run of a scenario failed.
    #[error(transparent)]
    Run(#[from] RunError),
    /// A figure could not be drawn or saved.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The output directory or a file in it (a table, the index, a figure
    /// renamed into place) could not be written.
    #[error("{0}")]
    Io(#[from] io::Error),
    /// Integrating the mean-field ODE (section 2, against the well-mixed
    /// runs) failed.
    #[error(transparent)]
    MeanField(#[from] kilobee_meanfield::IntegrateError),
    /// An arena built for quenched networks (sections 4, 6, 8) has an
    /// invalid radius, density or robot diameter.
    #[error(transparent)]
    Param(#[from] kilobee_model::ParamError),
    /// Quenched configurations could not be placed in their arena without
    /// overlap.
    #[error(transparent)]
    Placement(#[from] kilobee_space::PlacementError),
    /// A step outside the scenario and run APIs failed: today only section 9,
    /// with `file` `"frame"`, when its camera, acceptance rule or frame
    /// counting cannot be set up or run.
    #[error("{file}: {message}")]
    Shipped {
        /// What failed (`"frame"`: section 9's rendered camera frames).
        file: &'static str,
        /// Why, as the underlying error displays it.
        message: String,
    },
    /// The quenched percolation found no threshold for this swarm size.
    #[error("no quenched percolation threshold at N = {0}")]
    NoThreshold(u64),
    /// Runs that an analysis reads were made without the recording it needs.
    #[error("{0} were not recorded")]
    Missing(&'static str),
}

/// A shipped scenario file: its path in this crate and its text.
#[derive(Debug, Clone, Copy)]
pub struct Shipped {
    /// Path relative to this crate's directory, for example
    /// `scenarios/symmetric.toml`: the name analyses look the file up by and
    /// the one scenario errors cite.
    pub path: &'static str,
    /// The file's TOML text, compiled in.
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
    /// Quick mode: every analysis and every file, but at most 8 replicates
    /// per scenario (2 for emulated robots), emulated runs cut to a
    /// `time.transient` of at most 20 and at most 40 steps after it, at most
    /// 60 quenched percolation configurations, and coarser grids (lambda,
    /// discovery, r_int, N); for CI and smoke tests, not for conclusions.
    /// `false` runs the shipped parameters.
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
        let mut scenario = Scenario::from_toml(s.text, s.path, &Overrides::default())?.edit(edits.iter().cloned())?;
        if self.quick {
            scenario = scenario.edit(quick_edits(&scenario))?;
        }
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

/// What a reproduction wrote.
#[derive(Debug, Clone)]
pub struct Report {
    /// Files relative to the output directory, `index.html` first.
    pub files: Vec<String>,
    /// `(section, title, seconds)` per analysis.
    pub timings: Vec<(usize, String, f64)>,
    /// Wall-clock seconds of every analysis together (the index is written
    /// after).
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
        detected::detections(out, &over_n)
    })?;
    step(&mut out, 8, "Scaling, degrees, JSD, outcomes, initial conditions", &mut |out| {
        networks::scaling_and_degrees(out, study, &thresholds)?;
        levels::divergence_and_outcomes(out, runs.as_ref().expect("run in section 3"))?;
        initial::initial_conditions(out, study)
    })?;
    step(&mut out, 9, "LEDs counted in rendered camera frames against the emulator", &mut |out| {
        video::counting(out, study)
    })?;
    step(&mut out, 10, "The real set-up: a beacon and relays as robot groups against one program", &mut |out| {
        setup::beacon_and_relays(out, study)
    })?;
    step(
        &mut out,
        11,
        "The robot channel model against the ideal one: fractions and detections against lambda, heard networks",
        &mut |out| {
            channel::models(out, study)?;
            heard::percolation(out, study)
        },
    )?;
    let total = start.elapsed().as_secs_f64();
    out.sections.sort_by_key(|s| s.number);
    out.write_index(study, total)?;
    Ok(Report {
        files: out.files(),
        timings: out.sections.iter().map(|s| (s.number, s.title.clone(), s.seconds)).collect(),
        seconds: total,
    })
}
