//! Section 8: the stationary state does not depend on the initial condition.

use std::fmt::Write as _;

use kilobee_plot::{Figure, Series, lighten, state_colour};

use super::{Cell, Columns, Out, ReproduceError, Rows, Sim, Study, figure, int, simulate_all, stationary_cells};

/// Initial (uncommitted, site 1, site 2) counts of 35 robots.
const INITIAL: [[u64; 3]; 4] = [[35, 0, 0], [5, 15, 15], [5, 30, 0], [5, 0, 30]];
const LEVELS: [&str; 2] = ["well-mixed", "kilobots"];

/// An initial condition as tables and captions show it: `5/15/15`.
fn shown(init: &[u64; 3]) -> String {
    format!("{}/{}/{}", init[0], init[1], init[2])
}

pub(crate) fn initial_conditions(out: &mut Out, study: Study) -> Result<(), ReproduceError> {
    let sims = initial_runs(study)?;
    let lambda = sims[0].scenario.model().expect("the study's scenarios have a model").lambda();
    out.csv(
        "8_initial_conditions",
        &format!(
            "stationary state from four initial conditions, well mixed and emulated, lambda = {lambda}, symmetric"
        ),
        &initial_rows(&sims),
    )?;
    let (caption, fig) = initial_figure(&sims, lambda);
    out.figure("8_initial_conditions", &caption, &fig)
}

/// Every level from every initial condition: level-major, as [`INITIAL`].
fn initial_runs(study: Study) -> Result<Vec<Sim>, ReproduceError> {
    let mut scenarios = Vec::new();
    for (l, level) in LEVELS.iter().enumerate() {
        for (i, init) in INITIAL.iter().enumerate() {
            let value = toml::Value::Array(init.iter().map(|&c| int(c)).collect());
            let tag = 8100 + 10 * l as u64 + i as u64;
            scenarios.push(study.scenario(
                &format!("scenarios/{level}-symmetric.toml"),
                &[("swarm.initial", value)],
                tag,
            )?);
        }
    }
    simulate_all(&scenarios, false)
}

/// The runs of `LEVELS[l]`, in the order of [`INITIAL`].
fn of_level(sims: &[Sim], l: usize) -> &[Sim] {
    &sims[l * INITIAL.len()..(l + 1) * INITIAL.len()]
}

fn initial_rows(sims: &[Sim]) -> Rows {
    let mut rows = Columns::new(&["level", "initial", "index", "replicates"]).stationary(2).rows();
    for (l, level) in LEVELS.iter().enumerate() {
        for (i, (init, sim)) in INITIAL.iter().zip(of_level(sims, l)).enumerate() {
            let a = &sim.analysis;
            let mut row: Vec<Cell> = vec![(*level).into(), shown(init).into(), (i + 1).into(), a.replicates.into()];
            row.extend(stationary_cells(a));
            rows.push(row);
        }
    }
    rows
}

/// Standard errors of the stationary fractions (0 when there are none).
fn sem(sim: &Sim) -> Vec<f64> {
    sim.analysis.stationary.sem.clone().unwrap_or_else(|| vec![0.0; 3])
}

/// The largest difference of stationary f_1 or f_2 between two initial
/// conditions of `runs`, in combined standard errors.
fn largest_difference(runs: &[Sim]) -> f64 {
    let mut worst: f64 = 0.0;
    for (i, a) in runs.iter().enumerate() {
        let (ma, sa) = (&a.analysis.stationary.mean, sem(a));
        for b in &runs[..i] {
            let (mb, sb) = (&b.analysis.stationary.mean, sem(b));
            for j in 1..3 {
                let se = (sa[j] * sa[j] + sb[j] * sb[j]).sqrt();
                if se > 0.0 {
                    worst = worst.max((ma[j] - mb[j]).abs() / se);
                }
            }
        }
    }
    worst
}

/// Stationary f_1 and f_2 per initial condition and level, with a caption
/// that quotes each level's largest difference.
fn initial_figure(sims: &[Sim], lambda: f64) -> (String, Figure) {
    let mut caption = format!(
        "stationary <f_1> (green) and <f_2> (blue) at lambda = {lambda}, symmetric discovery, from four initial conditions ({}), bars one standard error; largest difference in combined standard errors:",
        INITIAL.iter().enumerate().map(|(i, c)| format!("{}: {}", i + 1, shown(c))).collect::<Vec<_>>().join(", ")
    );
    let mut series = Vec::new();
    for (l, level) in LEVELS.iter().enumerate() {
        let runs = of_level(sims, l);
        let _ = write!(caption, " {level} {:.1}", largest_difference(runs));
        for j in 1..3 {
            let pts = runs.iter().enumerate().map(|(i, s)| ((i + 1) as f64, s.analysis.stationary.mean[j], sem(s)[j]));
            series.push(Series::new(
                format!("f_{j}, {level}"),
                lighten(state_colour(j), 0.4 * l as f64),
                pts.collect(),
            ));
        }
    }
    caption.push_str(" (about 3 or less is what chance gives)");
    (caption, figure("Independence of the initial condition", "initial condition", "stationary fraction", series))
}
