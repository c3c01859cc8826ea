//! Simulation: every replicate of a scenario run in memory, its series and
//! their analysis, one scenario or many in parallel.

use kilobee_run::analyse::{Analysis, Series as TimeSeries, analyse};
use kilobee_run::record::{Detection, Wants};
use kilobee_run::run::run;
use kilobee_run::scenario::Scenario;
use rayon::prelude::*;

use crate::ReproduceError;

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
    let analysis = analyse(
        &series,
        scenario.transient() as usize,
        scenario.model().expect("the study's scenarios have a model").best_site(),
        20,
    );
    Ok(Sim { scenario: scenario.clone(), series, analysis, detections: found })
}

/// Runs many scenarios in parallel, results in input order.
pub(crate) fn simulate_all(scenarios: &[Scenario], detections: bool) -> Result<Vec<Sim>, ReproduceError> {
    scenarios.par_iter().map(|s| simulate(s, detections)).collect()
}
