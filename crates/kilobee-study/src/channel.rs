//! Section 11: the study's emulated swarm over lambda under both channel
//! models (docs/channel.md): the robot model, fitted to real Kilobots' logs,
//! against the ideal one kilobee was checked against Kilombo with. The
//! receivers' long distance estimates hide neighbours behind the 7 cm
//! filter, so uncommitted bees detect fewer robots per window.

use kilobee_plot::{Series, Style, state_colour};
use kilobee_run::scenario::{Overrides, Scenario};

use super::{Columns, Out, ReproduceError, Sim, f, figure, simulate_all, stationary_cells};

/// The study's emulated swarm (35 Rust bees, symmetric discovery).
const SWARM: &str = include_str!("../../../scenarios/kilobots.toml");

/// The lambdas of the comparison.
pub(crate) const LAMBDAS: [f64; 4] = [0.0, 0.3, 0.6, 0.9];

/// Replicates per model and lambda: 30 for the time of `kilobee reproduce`
/// (40 gave standard errors about 1.15 times smaller).
const REPLICATES: u64 = 30;

/// The models, as `ir.model` names them.
pub(crate) const MODELS: [&str; 2] = ["robot", "ideal"];

/// Section 11: stationary fractions, Q and detections per window against
/// lambda under both models.
pub(crate) fn models(out: &mut Out, study: super::Study) -> Result<(), ReproduceError> {
    let mut scenarios = Vec::new();
    for l in 0..LAMBDAS.len() {
        for model in MODELS {
            scenarios.push(swarm(study, l, model, study.pick(REPLICATES, 2))?);
        }
    }
    let sims = simulate_all(&scenarios, true)?;
    let k = 2;
    let mut rows = Columns::new(&["model", "lambda", "replicates"])
        .stationary(k)
        .then(&["detected_mean", "detected_std", "detections"])
        .rows();
    for (s, sim) in scenarios.iter().zip(&sims) {
        let d = super::setup::detected(sim);
        let mut row = vec![
            model_of(s).as_str().into(),
            s.model().expect("the study's swarm has a model").lambda().into(),
            (sim.series.replicates.len() as u64).into(),
        ];
        row.extend(stationary_cells(&sim.analysis));
        row.extend([d.0.into(), d.1.into(), d.2.into()]);
        rows.push(row);
    }
    out.csv(
        "11_channel",
        "the study's emulated swarm (35 Rust bees, R = 20 cm, symmetric discovery, q = 7 and 10) against lambda under the robot channel model (fitted to real Kilobots' logs) and the ideal one (Kilombo's): stationary fractions and Q from the transient on, and distinct robots an uncommitted bee detected per window; both models of a lambda share a seed",
        &rows,
    )?;
    out.figure(
        "11_channel",
        "stationary fractions against lambda, robot channel model (solid) and ideal (dashed), with standard errors; uncommitted red, site 1 green, site 2 blue",
        &figure("Stationary fractions under both channel models", "lambda", "stationary fraction", fraction_series(&scenarios, &sims)),
    )?;
    out.figure(
        "11_channel_detected",
        "distinct robots an uncommitted bee detected per window against lambda (mean and its standard error over detections), robot channel model (solid) and ideal (dashed)",
        &figure("Detections per window under both channel models", "lambda", "robots detected per window", detected_series(&scenarios, &sims)),
    )
}

/// The study's swarm at `LAMBDAS[l]` under `model` with `replicates`
/// replicates (cut in quick mode).
pub(crate) fn swarm(study: super::Study, l: usize, model: &str, replicates: u64) -> Result<Scenario, ReproduceError> {
    let base = Scenario::from_toml(SWARM, "scenarios/kilobots.toml", &Overrides::default())?;
    // One seed per lambda, the same for both models (common random numbers).
    let seed = kilobee_random::stream::point_seed(base.seed(), 11_000 + l as u64);
    let edits = vec![
        ("ir.model", toml::Value::String(model.into())),
        ("model.lambda", f(LAMBDAS[l])),
        ("replicates", super::int(replicates)),
    ];
    let mut s = base.edit(edits)?.with_seed(seed);
    if study.quick {
        s = s.edit(super::quick_edits(&s))?;
    }
    Ok(s)
}

/// `ir.model` of a scenario of this section, as written in its table.
pub(crate) fn model_of(s: &Scenario) -> String {
    let table = s.to_table();
    let ir = table.get("ir").and_then(|t| t.get("model")).and_then(|m| m.as_str());
    ir.unwrap_or("ideal").to_string()
}

pub(crate) fn style_of(model: &str) -> Style {
    if model == "robot" { Style::Line } else { Style::Dashed }
}

fn fraction_series(scenarios: &[Scenario], sims: &[Sim]) -> Vec<Series> {
    let mut series = Vec::new();
    for model in MODELS {
        for j in 0..3 {
            let points = scenarios
                .iter()
                .zip(sims)
                .filter(|(s, _)| model_of(s) == model)
                .map(|(s, sim)| {
                    let st = &sim.analysis.stationary;
                    let sem = st.sem.as_ref().map_or(0.0, |e| e[j]);
                    (s.model().expect("a model").lambda(), st.mean[j], sem)
                })
                .collect();
            series.push(Series::new(format!("f_{j}, {model}"), state_colour(j), points).with_style(style_of(model)));
        }
    }
    series
}

fn detected_series(scenarios: &[Scenario], sims: &[Sim]) -> Vec<Series> {
    MODELS
        .iter()
        .map(|&model| {
            let points = scenarios
                .iter()
                .zip(sims)
                .filter(|(s, _)| model_of(s) == model)
                .map(|(s, sim)| {
                    let (mean, std, count) = super::setup::detected(sim);
                    (s.model().expect("a model").lambda(), mean, std / (count.max(1) as f64).sqrt())
                })
                .collect();
            Series::new(model, (20, 20, 20), points).with_style(style_of(model))
        })
        .collect()
}
