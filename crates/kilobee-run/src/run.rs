//! One run of a scenario: every replicate, its time series and the stationary
//! statistics.
//!
//! Replicates run in parallel in chunks; each chunk's results are written and
//! merged in replicate order, so the bytes of `timeseries.csv` and the summary
//! are the same for any thread count, and memory stays bounded by one chunk.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::Path;

use kilobee_meanfield::{Dopri5, integrate};
use kilobee_model::stats::{Moments, StationaryStats};
use kilobee_model::{Model, Outcome};
use kilobee_random::stream;
use kilobee_space::{Csr, PlacementError};
use kilobee_swarm::Engine;
use kilobee_swarm::quenched::Quenched;
use kilobee_swarm::well_mixed::WellMixed;
use rayon::prelude::*;
use serde::Serialize;
use thiserror::Error;

use crate::kilobots::{self, Buffer, Wants};
use crate::output::push_f64;
use crate::scenario::{Level, Scenario};

/// Replicates simulated between two writes; bounds memory to this many time series.
pub const CHUNK: usize = 64;

/// Why a run failed after its scenario was accepted.
#[derive(Debug, Error)]
pub enum RunError {
    #[error("writing output: {0}")]
    Io(#[from] io::Error),
    #[error("mean-field integration failed: {0}")]
    MeanField(#[from] kilobee_meanfield::IntegrateError),
    #[error(transparent)]
    Param(#[from] kilobee_model::ParamError),
    #[error(transparent)]
    Placement(#[from] PlacementError),
}

/// Mean, standard deviation and standard error of a set of quantities.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spread<T> {
    pub mean: T,
    pub std: T,
    /// Standard error of the mean from the spread of replicate time averages;
    /// `null` with a single replicate.
    pub sem: Option<T>,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub level: &'static str,
    pub kilobee_version: &'static str,
    pub seed: u64,
    pub replicates: u64,
    pub n: u64,
    pub steps: u64,
    pub transient: u64,
    /// Stationary time points pooled over replicates.
    pub samples: u64,
    /// `f_0..f_k` over stationary time points and replicates.
    pub stationary: Spread<Vec<f64>>,
    /// The consensus `Q` for the best site.
    pub consensus: Spread<f64>,
    /// Frequency of each outcome class over stationary time points.
    pub outcomes: BTreeMap<String, f64>,
    /// Kilobots: distinct robots detected per uncommitted robot and window,
    /// over windows from the transient on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detected: Option<Detected>,
}

/// Mean and standard deviation of the distinct robots detected.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Detected {
    pub mean: f64,
    pub std: f64,
    /// Detections (uncommitted robot x window) counted.
    pub count: u64,
}

impl Summary {
    fn new(scenario: &Scenario, stats: &StationaryStats) -> Self {
        Summary {
            level: scenario.level.name(),
            kilobee_version: crate::VERSION,
            seed: scenario.seed,
            replicates: stats.replicates(),
            n: scenario.swarm.n(),
            steps: scenario.steps,
            transient: scenario.transient,
            samples: stats.samples(),
            stationary: Spread { mean: stats.mean(), std: stats.std(), sem: stats.sem() },
            consensus: Spread { mean: stats.consensus.mean, std: stats.consensus.std(), sem: stats.consensus_sem() },
            outcomes: stats.outcome_frequencies().into_iter().map(|(o, f)| (o.to_string(), f)).collect(),
            detected: None,
        }
    }
}

/// Header of `timeseries.csv`: `replicate,step,f_0,..,f_k`.
pub fn timeseries_header(k: usize) -> String {
    let mut h = String::from("replicate,step");
    for s in 0..=k {
        h.push_str(&format!(",f_{s}"));
    }
    h
}

/// One replicate's CSV rows, stationary statistics and recordings.
pub(crate) struct Replicate {
    pub(crate) csv: String,
    pub(crate) stats: StationaryStats,
    /// Distinct robots detected per uncommitted robot and window (kilobots).
    pub(crate) detected: Moments,
    pub(crate) detections: Option<Buffer>,
    pub(crate) trajectory: Option<Buffer>,
    pub(crate) contacts: Option<Buffer>,
}

impl Replicate {
    fn plain(csv: String, stats: StationaryStats) -> Self {
        Replicate { csv, stats, detected: Moments::default(), detections: None, trajectory: None, contacts: None }
    }
}

/// Where a run's files go. Every level writes `timeseries`; the kilobots
/// level also writes the others that are given.
pub struct Sinks<'a> {
    pub timeseries: &'a mut dyn Write,
    pub detections: Option<&'a mut dyn Write>,
    pub trajectory: Option<&'a mut dyn Write>,
    pub contacts: Option<&'a mut dyn Write>,
    /// Directory for per-replicate temporary files, so recordings are streamed
    /// to disk instead of held in memory; `None` keeps them in memory.
    pub spool: Option<&'a Path>,
}

impl<'a> Sinks<'a> {
    /// Only a time series.
    pub fn timeseries(timeseries: &'a mut dyn Write) -> Self {
        Sinks { timeseries, detections: None, trajectory: None, contacts: None, spool: None }
    }
}

pub(crate) fn push_row(csv: &mut String, replicate: u64, step: u64, f: &[f64]) {
    let _ = write!(csv, "{replicate},{step}");
    for &x in f {
        csv.push(',');
        push_f64(csv, x);
    }
    csv.push('\n');
}

fn well_mixed_replicate(scenario: &Scenario, replicate: u64) -> Result<Replicate, RunError> {
    let engine = WellMixed::new(scenario.engine, &scenario.model, &scenario.swarm)?;
    stochastic_replicate(scenario, replicate, engine)
}

/// Steps any stochastic engine, recording every step and the stationary statistics.
fn stochastic_replicate<E: Engine>(scenario: &Scenario, replicate: u64, mut engine: E) -> Result<Replicate, RunError> {
    let model = &scenario.model;
    let mut rng = stream::rng(scenario.seed, replicate, stream::DYNAMICS);
    let mut stats = StationaryStats::new(model.k(), model.best_site());
    let mut csv = String::new();
    let n = scenario.swarm.n() as f64;
    let mut f = vec![0.0; model.k() + 1];
    for step in 0..=scenario.steps {
        let counts = engine.counts();
        for (x, &c) in f.iter_mut().zip(counts) {
            *x = c as f64 / n;
        }
        push_row(&mut csv, replicate, step, &f);
        if step >= scenario.transient {
            stats.push(&f, Outcome::classify(&counts[1..]));
        }
        if step < scenario.steps {
            engine.step(&mut rng);
        }
    }
    stats.end_replicate();
    Ok(Replicate::plain(csv, stats))
}

fn quenched_replicate(scenario: &Scenario, replicate: u64) -> Result<Replicate, RunError> {
    let neighbours = match &scenario.positions {
        Some(given) => Csr::within(&given.points, scenario.r_int),
        None => {
            let mut placement = stream::rng(scenario.seed, replicate, stream::PLACEMENT);
            Csr::within(&scenario.arena.place(scenario.swarm.n(), &mut placement)?, scenario.r_int)
        }
    };
    let engine = Quenched::new(&scenario.model, &scenario.swarm, neighbours);
    stochastic_replicate(scenario, replicate, engine)
}

fn mean_field_trajectory(scenario: &Scenario) -> Result<Replicate, RunError> {
    let model: &Model = &scenario.model;
    let times: Vec<f64> = (0..=scenario.steps).map(|t| t as f64).collect();
    let traj = integrate(model, &scenario.swarm.initial_fractions(), &times, &Dopri5::default())?;
    let mut stats = StationaryStats::new(model.k(), model.best_site());
    let mut csv = String::new();
    for (step, f) in traj.iter().enumerate() {
        push_row(&mut csv, 0, step as u64, f);
        if step as u64 >= scenario.transient {
            stats.push(f, Outcome::classify(&f[1..]));
        }
    }
    stats.end_replicate();
    Ok(Replicate::plain(csv, stats))
}

/// One replicate of a stochastic level.
fn stochastic(scenario: &Scenario, replicate: u64, wants: Wants, spool: Option<&Path>) -> Result<Replicate, RunError> {
    match scenario.level {
        Level::Quenched => quenched_replicate(scenario, replicate),
        Level::Kilobots => kilobots::replicate(scenario, replicate, wants, spool),
        Level::WellMixed | Level::MeanField => well_mixed_replicate(scenario, replicate),
    }
}

/// The stationary statistics of replicate `replicate` alone (the mean field's
/// single trajectory for any replicate), without writing anything.
///
/// # Errors
///
/// As [`run`].
pub fn replicate_stats(scenario: &Scenario, replicate: u64) -> Result<StationaryStats, RunError> {
    let r = match scenario.level {
        Level::MeanField => mean_field_trajectory(scenario)?,
        _ => stochastic(scenario, replicate, Wants::default(), None)?,
    };
    Ok(r.stats)
}

/// Runs every replicate of `scenario`, writes the time series (header first)
/// and, at the kilobots level, the other given sinks; calls `progress` after
/// each replicate and returns the summary.
///
/// # Errors
///
/// [`RunError`] when writing fails, the mean-field integration fails, or a
/// configuration cannot be placed.
///
/// # Complexity
///
/// Replicates x steps x (engine cost per step); memory O([`CHUNK`] x steps)
/// plus, without a spool directory, the recordings of a chunk.
pub fn run(scenario: &Scenario, sinks: &mut Sinks, progress: &(dyn Fn() + Sync)) -> Result<Summary, RunError> {
    let k = scenario.model.k();
    writeln!(sinks.timeseries, "{}", timeseries_header(k))?;
    let wants = Wants {
        detections: sinks.detections.is_some(),
        trajectory: sinks.trajectory.is_some(),
        contacts: sinks.contacts.is_some(),
    };
    if let Some(w) = sinks.detections.as_mut() {
        writeln!(w, "{}", kilobots::detections_header(k))?;
    }
    if let Some(w) = sinks.trajectory.as_mut() {
        writeln!(w, "{}", kilobots::TRAJECTORY_HEADER)?;
    }
    if let Some(w) = sinks.contacts.as_mut() {
        writeln!(w, "{}", kilobots::CONTACTS_HEADER)?;
    }
    let mut total = StationaryStats::new(k, scenario.model.best_site());
    let mut detected = Moments::default();
    if scenario.level == Level::MeanField {
        let r = mean_field_trajectory(scenario)?;
        sinks.timeseries.write_all(r.csv.as_bytes())?;
        total.merge(&r.stats);
        progress();
    } else {
        let spool = sinks.spool;
        let simulate = |r: u64| stochastic(scenario, r, wants, spool);
        let ids: Vec<u64> = (0..scenario.replicates).collect();
        for chunk in ids.chunks(CHUNK) {
            let results: Vec<Result<Replicate, RunError>> = chunk
                .par_iter()
                .map(|&r| {
                    let out = simulate(r);
                    progress();
                    out
                })
                .collect();
            for r in results {
                let r = r?;
                sinks.timeseries.write_all(r.csv.as_bytes())?;
                total.merge(&r.stats);
                detected.merge(&r.detected);
                for (buffer, sink) in [
                    (r.detections, &mut sinks.detections),
                    (r.trajectory, &mut sinks.trajectory),
                    (r.contacts, &mut sinks.contacts),
                ] {
                    if let (Some(b), Some(s)) = (buffer, sink.as_mut()) {
                        b.drain_into(*s)?;
                    }
                }
            }
        }
    }
    sinks.timeseries.flush()?;
    for s in [&mut sinks.detections, &mut sinks.trajectory, &mut sinks.contacts].into_iter().flatten() {
        s.flush()?;
    }
    let mut summary = Summary::new(scenario, &total);
    if scenario.level == Level::Kilobots {
        summary.detected = Some(Detected { mean: detected.mean, std: detected.std(), count: detected.count });
    }
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Overrides;

    fn scenario(extra: &str) -> Scenario {
        let text = format!(
            "seed = 3\nreplicates = 5\n{extra}\n[model]\nlambda = 0.6\nsites = [{{ quality = 7, discovery = 0.3 }}, {{ quality = 10, discovery = 0.3 }}]\n[swarm]\ninitial = [5, 15, 15]\n[time]\nsteps = 20\ntransient = 5\n"
        );
        Scenario::from_toml(&text, "t.toml", &Overrides::default()).unwrap()
    }

    #[test]
    fn timeseries_shape() {
        let mut buf = Vec::new();
        let s = run(&scenario(""), &mut Sinks::timeseries(&mut buf), &|| {}).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "replicate,step,f_0,f_1,f_2");
        assert_eq!(lines.len(), 1 + 5 * 21);
        assert!(lines[1].starts_with("0,0,0.14285714285714285,0.42857142857142855,"));
        assert!(lines.last().unwrap().starts_with("4,20,"));
        for line in &lines[1..] {
            let f: f64 = line.split(',').skip(2).map(|x| x.parse::<f64>().unwrap()).sum();
            assert!((f - 1.0).abs() < 1e-12, "{line}");
        }
        assert_eq!(s.samples, 5 * 16);
        assert_eq!(s.replicates, 5);
        assert!((s.outcomes.values().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn mean_field_runs_once() {
        let mut buf = Vec::new();
        let s = run(&scenario("level = \"mean-field\""), &mut Sinks::timeseries(&mut buf), &|| {}).unwrap();
        assert_eq!(s.replicates, 1);
        assert_eq!(s.stationary.sem, None);
        assert_eq!(String::from_utf8(buf).unwrap().lines().count(), 22);
    }
}
