//! One run of a scenario: every replicate, recorded as it runs, and the
//! stationary statistics.
//!
//! [`run_with`] is the one driver: replicates run in parallel in chunks of
//! [`CHUNK`], each into its own [`Recorder`], and are handed back in
//! replicate order, so what is written or kept is the same for any thread
//! count. [`run`] keeps every replicate in memory as typed [`Replicate`]s;
//! [`crate::files::write`] streams them to CSV files in bounded memory.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};

use kilobee_meanfield::{Dopri5, integrate_with};
use kilobee_model::stats::{Moments, StationaryStats};
use kilobee_random::stream;
use kilobee_space::Csr;
use kilobee_swarm::Engine;
use kilobee_swarm::quenched::Quenched;
use kilobee_swarm::well_mixed::WellMixed;
use rayon::prelude::*;
use serde::Serialize;

pub use crate::error::RunError;
use crate::kilobots;
use crate::record::{Discard, Pose, Recorder, Replicate, ReplicateStats, Tally, Wants};
use crate::scenario::{Level, Scenario};
use kilobee_kilobots::controller::Led;

/// Replicates simulated between two hand-overs; bounds the replicates in
/// flight (and so memory) whatever the thread count.
pub const CHUNK: usize = 64;

/// Mean, standard deviation and standard error of a set of quantities.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spread<T> {
    /// Mean.
    pub mean: T,
    /// Standard deviation over the pooled time points.
    pub std: T,
    /// Standard error of the mean from the spread of replicate time averages;
    /// `null` with a single replicate.
    pub sem: Option<T>,
}

impl Spread<Vec<f64>> {
    /// The stationary fractions of `stats`.
    pub fn fractions(stats: &StationaryStats) -> Self {
        Spread { mean: stats.mean(), std: stats.std(), sem: stats.sem() }
    }
}

impl Spread<f64> {
    /// The stationary consensus of `stats`.
    pub fn consensus(stats: &StationaryStats) -> Self {
        Spread { mean: stats.consensus.mean, std: stats.consensus.std(), sem: stats.consensus_sem() }
    }
}

/// Frequency of each outcome class, by name.
pub fn outcome_frequencies(stats: &StationaryStats) -> BTreeMap<String, f64> {
    stats.outcome_frequencies().into_iter().map(|(o, f)| (o.to_string(), f)).collect()
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The level's name.
    pub level: &'static str,
    /// The kilobee that ran it.
    pub kilobee_version: &'static str,
    /// The scenario's seed.
    pub seed: u64,
    /// Replicates run.
    pub replicates: u64,
    /// Agents (robots) per replicate.
    pub n: u64,
    /// Steps (windows at the kilobots level) after the initial state.
    pub steps: u64,
    /// Steps left out of the stationary statistics.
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
    /// Mean distinct robots detected.
    pub mean: f64,
    /// Their standard deviation.
    pub std: f64,
    /// Detections (uncommitted robot x window) counted.
    pub count: u64,
}

impl Summary {
    fn new(scenario: &Scenario, stats: &StationaryStats, detected: &Moments) -> Self {
        Summary {
            level: scenario.level().name(),
            kilobee_version: crate::VERSION,
            seed: scenario.seed(),
            replicates: stats.replicates(),
            n: scenario.swarm().n(),
            steps: scenario.steps(),
            transient: scenario.transient(),
            samples: stats.samples(),
            stationary: Spread::fractions(stats),
            consensus: Spread::consensus(stats),
            outcomes: outcome_frequencies(stats),
            detected: (scenario.level() == Level::Kilobots).then(|| Detected {
                mean: detected.mean,
                std: detected.std(),
                count: detected.count,
            }),
        }
    }
}

/// The statistics of one replicate of `scenario` in front of `recorder`.
fn tally<'a, R: Recorder>(scenario: &Scenario, recorder: &'a mut R, wants: Wants) -> Tally<'a, R> {
    let model = scenario.rule();
    Tally::new(recorder, model.k(), model.best_site(), scenario.transient(), wants)
}

/// Steps any stochastic engine, recording every step; `observe` sees the
/// engine at every step before it moves on.
fn stochastic<E: Engine, R: Recorder>(
    scenario: &Scenario,
    replicate: u64,
    mut engine: E,
    recorder: &mut R,
    mut observe: impl FnMut(u64, &E, &mut Tally<'_, R>) -> Result<(), RunError>,
) -> Result<ReplicateStats, RunError> {
    let mut rng = stream::rng(scenario.seed(), replicate, stream::DYNAMICS);
    let mut tally = tally(scenario, recorder, Wants::default());
    for step in 0..=scenario.steps() {
        tally.counts(step, engine.counts())?;
        observe(step, &engine, &mut tally)?;
        if step < scenario.steps() {
            engine.step(&mut rng);
        }
    }
    Ok(tally.finish())
}

/// The one mean-field trajectory, at every whole step.
fn mean_field<R: Recorder>(scenario: &Scenario, recorder: &mut R) -> Result<ReplicateStats, RunError> {
    let model = scenario.rule();
    let mut tally = tally(scenario, recorder, Wants::default());
    let mut failed = None;
    let times = (0..=scenario.steps()).map(|t| t as f64);
    // Every output time costs at least one step: the budget grows with them.
    let default = Dopri5::default();
    let solver = Dopri5 { max_steps: default.max_steps.max(4 * scenario.steps() as usize), ..default };
    integrate_with(model, &scenario.swarm().initial_fractions(), times, &solver, |t, f| {
        if failed.is_none()
            && let Err(e) = tally.fractions(t as u64, f)
        {
            failed = Some(e);
        }
    })?;
    if let Some(e) = failed {
        return Err(e.into());
    }
    Ok(tally.finish())
}

/// Runs replicate `replicate` of `scenario` into `recorder` (the mean field's
/// single trajectory for any replicate).
///
/// # Errors
///
/// As [`run_with`].
pub fn replicate<R: Recorder>(
    scenario: &Scenario,
    replicate: u64,
    wants: Wants,
    recorder: &mut R,
) -> Result<ReplicateStats, RunError> {
    match scenario.level() {
        Level::MeanField => mean_field(scenario, recorder),
        Level::WellMixed => {
            let engine = WellMixed::new(scenario.engine(), scenario.rule(), scenario.swarm())?;
            stochastic(scenario, replicate, engine, recorder, |_, _, _| Ok(()))
        }
        Level::Quenched => {
            let placed;
            let points = match &scenario.positions() {
                Some(given) => &given.points,
                None => {
                    let mut placement = stream::rng(scenario.seed(), replicate, stream::PLACEMENT);
                    placed = scenario.arena().place(scenario.swarm().n(), &mut placement)?;
                    &placed
                }
            };
            let engine = Quenched::new(scenario.rule(), scenario.swarm(), Csr::within(points, scenario.r_int()));
            let every = if wants.trajectory { scenario.record().trajectory_every } else { 0 };
            stochastic(scenario, replicate, engine, recorder, |step, engine, recorder| {
                if every > 0 && step.is_multiple_of(every) {
                    for (i, (p, &s)) in points.iter().zip(engine.states()).enumerate() {
                        let led = Led::of_state(s);
                        let pose = Pose { loop_index: step, robot: i as u32, x: p[0], y: p[1], heading: 0.0, led };
                        recorder.pose(&pose)?;
                    }
                }
                Ok(())
            })
        }
        Level::Kilobots => {
            let mut tally = tally(scenario, recorder, wants);
            #[cfg(unix)]
            if crate::host::isolates(scenario) {
                crate::host::replicate(scenario, replicate, wants, &mut tally)?;
                return Ok(tally.finish());
            }
            kilobots::replicate(scenario, replicate, wants, &mut tally)?;
            Ok(tally.finish())
        }
    }
}

/// The stationary statistics of replicate `replicate` alone, recording nothing.
///
/// # Errors
///
/// As [`run_with`].
pub fn replicate_stats(scenario: &Scenario, replicate: u64) -> Result<StationaryStats, RunError> {
    Ok(self::replicate(scenario, replicate, Wants::default(), &mut Discard)?.stationary)
}

/// Runs every replicate of `scenario`: replicate `r` records into `make(r)`;
/// `finish(r, recorder, stats)` receives them in replicate order, and
/// `progress` is called after each replicate. Returns the summary.
///
/// # Errors
///
/// [`RunError`] when a recorder or `finish` fails, the mean-field integration
/// fails, a configuration cannot be placed or a program misbehaves.
///
/// # Complexity
///
/// Replicates x steps x (engine cost per step); at most [`CHUNK`] recorders
/// alive at once.
pub fn run_with<R, M, F>(
    scenario: &Scenario,
    wants: Wants,
    make: M,
    mut finish: F,
    progress: &(dyn Fn() + Sync),
) -> Result<Summary, RunError>
where
    R: Recorder + Send,
    M: Fn(u64) -> Result<R, RunError> + Sync,
    F: FnMut(u64, R, &ReplicateStats) -> Result<(), RunError>,
{
    let k = scenario.states() - 1;
    let mut total = StationaryStats::new(k, scenario.rule().best_site());
    let mut detected = Moments::default();
    let ids: Vec<u64> = (0..scenario.effective_replicates()).collect();
    // The lowest replicate that failed so far: later ones are not started
    // (the error reported is the lowest replicate's, whatever the threads).
    let failed = AtomicU64::new(u64::MAX);
    for chunk in ids.chunks(CHUNK) {
        let results: Vec<Option<Result<(R, ReplicateStats), RunError>>> = chunk
            .par_iter()
            .map(|&r| {
                if r > failed.load(Ordering::Relaxed) {
                    return None;
                }
                let result = make(r).and_then(|mut recorder| {
                    let stats = replicate(scenario, r, wants, &mut recorder)?;
                    progress();
                    Ok((recorder, stats))
                });
                if result.is_err() {
                    failed.fetch_min(r, Ordering::Relaxed);
                }
                Some(result)
            })
            .collect();
        for (&r, result) in chunk.iter().zip(results) {
            // Skipped only after a lower replicate, whose error comes first.
            let Some(result) = result else { continue };
            let (recorder, stats) = result?;
            total.merge(&stats.stationary);
            detected.merge(&stats.detected);
            finish(r, recorder, &stats)?;
        }
    }
    Ok(Summary::new(scenario, &total, &detected))
}

/// A whole run held in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// What `summary.json` holds.
    pub summary: Summary,
    /// Every replicate in order (one for the mean field).
    pub replicates: Vec<Replicate>,
}

/// Runs every replicate of `scenario` and keeps them in memory.
///
/// # Errors
///
/// As [`run_with`].
///
/// # Complexity
///
/// Memory O(replicates x time points x k), plus the recordings asked for.
pub fn run(scenario: &Scenario, wants: Wants, progress: &(dyn Fn() + Sync)) -> Result<Run, RunError> {
    let (k, best) = ((scenario.states() - 1), scenario.rule().best_site());
    let mut replicates = Vec::new();
    let summary = run_with(
        scenario,
        wants,
        |r| Ok(Replicate::new(r, k, best)),
        |_, mut rep, stats| {
            rep.stats = stats.clone();
            replicates.push(rep);
            Ok(())
        },
        progress,
    )?;
    Ok(Run { summary, replicates })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The example swarm at `level`, small: 5 replicates of 20 steps.
    pub(crate) fn scenario(level: &str) -> Scenario {
        let edits =
            [("seed", 3.into()), ("replicates", 5.into()), ("time.steps", 20.into()), ("time.transient", 5.into())];
        Scenario::example().edit(edits.into_iter().chain([("level", level.into())])).unwrap()
    }

    #[test]
    fn replicates_in_memory() {
        let r = run(&scenario("well-mixed"), Wants::default(), &|| {}).unwrap();
        assert_eq!(r.replicates.len(), 5);
        let first = &r.replicates[0];
        assert_eq!(first.series.len(), 21);
        assert_eq!(first.series[0], vec![5.0 / 35.0, 15.0 / 35.0, 15.0 / 35.0]);
        for rep in &r.replicates {
            for f in &rep.series {
                assert!((f.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            }
            assert_eq!(rep.stats.stationary.samples(), 16);
        }
        let s = &r.summary;
        assert_eq!((s.samples, s.replicates), (5 * 16, 5));
        assert!((s.outcomes.values().sum::<f64>() - 1.0).abs() < 1e-12);
        // The summary is the replicates' statistics merged in order.
        let mut merged = StationaryStats::new(2, 2);
        r.replicates.iter().for_each(|x| merged.merge(&x.stats.stationary));
        assert_eq!(s.stationary, Spread::fractions(&merged));
        assert_eq!(replicate_stats(&scenario("well-mixed"), 3).unwrap(), r.replicates[3].stats.stationary);
    }

    #[test]
    fn mean_field_runs_once() {
        let r = run(&scenario("mean-field"), Wants::default(), &|| {}).unwrap();
        assert_eq!(r.summary.replicates, 1);
        assert_eq!(r.summary.stationary.sem, None);
        assert_eq!(r.replicates.len(), 1);
        assert_eq!(r.replicates[0].series.len(), 21);
    }
}
