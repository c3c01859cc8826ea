//! One run of a scenario: every replicate, its time series and the stationary
//! statistics.
//!
//! Replicates run in parallel in chunks; each chunk's results are written and
//! merged in replicate order, so the bytes of `timeseries.csv` and the summary
//! are the same for any thread count, and memory stays bounded by one chunk.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::{self, Write};

use kilobee_meanfield::{Dopri5, integrate};
use kilobee_model::stats::StationaryStats;
use kilobee_model::{Model, Outcome};
use kilobee_space::{Csr, PlacementError};
use kilobee_swarm::quenched::Quenched;
use kilobee_swarm::well_mixed::WellMixed;
use kilobee_swarm::{Engine, stream};
use rayon::prelude::*;
use serde::Serialize;
use thiserror::Error;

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

/// One replicate's CSV rows and stationary statistics.
struct Replicate {
    csv: String,
    stats: StationaryStats,
}

fn push_row(csv: &mut String, replicate: u64, step: u64, f: &[f64]) {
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
    Ok(Replicate { csv, stats })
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
    Ok(Replicate { csv, stats })
}

/// Runs every replicate of `scenario`, writes `timeseries.csv` rows (header
/// first) to `timeseries`, calls `progress` after each replicate, and returns
/// the summary.
///
/// # Errors
///
/// [`RunError`] when writing fails or the mean-field integration fails.
///
/// # Complexity
///
/// Replicates x steps x (engine cost per step); memory O([`CHUNK`] x steps).
pub fn run(scenario: &Scenario, timeseries: &mut dyn Write, progress: &(dyn Fn() + Sync)) -> Result<Summary, RunError> {
    writeln!(timeseries, "{}", timeseries_header(scenario.model.k()))?;
    let mut total = StationaryStats::new(scenario.model.k(), scenario.model.best_site());
    match scenario.level {
        Level::MeanField => {
            let r = mean_field_trajectory(scenario)?;
            timeseries.write_all(r.csv.as_bytes())?;
            total.merge(&r.stats);
            progress();
        }
        Level::WellMixed | Level::Quenched => {
            let simulate = if scenario.level == Level::Quenched { quenched_replicate } else { well_mixed_replicate };
            let ids: Vec<u64> = (0..scenario.replicates).collect();
            for chunk in ids.chunks(CHUNK) {
                let results: Vec<Result<Replicate, RunError>> = chunk
                    .par_iter()
                    .map(|&r| {
                        let out = simulate(scenario, r);
                        progress();
                        out
                    })
                    .collect();
                for r in results {
                    let r = r?;
                    timeseries.write_all(r.csv.as_bytes())?;
                    total.merge(&r.stats);
                }
            }
        }
    }
    timeseries.flush()?;
    Ok(Summary::new(scenario, &total))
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
        let s = run(&scenario(""), &mut buf, &|| {}).unwrap();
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
        let s = run(&scenario("level = \"mean-field\""), &mut buf, &|| {}).unwrap();
        assert_eq!(s.replicates, 1);
        assert_eq!(s.stationary.sem, None);
        assert_eq!(String::from_utf8(buf).unwrap().lines().count(), 22);
    }
}
