//! Section 8: the stationary state does not depend on the initial condition.

use std::fmt::Write as _;

use kilobee_plot::{Series, lighten, state_colour};

use super::{
    Cell, Out, ReproduceError, Rows, Study, figure, int, names, simulate_all, stationary_cells, stationary_names,
};

/// Initial (uncommitted, site 1, site 2) counts of 35 robots.
const INITIAL: [[u64; 3]; 4] = [[35, 0, 0], [5, 15, 15], [5, 30, 0], [5, 0, 30]];
const LEVELS: [&str; 2] = ["well-mixed", "kilobots"];

pub(crate) fn initial_conditions(out: &mut Out, study: Study) -> Result<(), ReproduceError> {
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
    let sims = simulate_all(&scenarios, false)?;
    let more = stationary_names(2);
    let mut rows = Rows::new(&names(&["level", "initial", "index", "replicates"], &more));
    let mut series = Vec::new();
    let lambda = sims[0].scenario.model().lambda();
    let shown: Vec<String> =
        INITIAL.iter().enumerate().map(|(i, c)| format!("{}: {}/{}/{}", i + 1, c[0], c[1], c[2])).collect();
    let mut caption = format!(
        "stationary <f_1> (green) and <f_2> (blue) at lambda = {lambda}, symmetric discovery, from four initial conditions ({}), bars one standard error; largest difference in combined standard errors:",
        shown.join(", ")
    );
    for (l, level) in LEVELS.iter().enumerate() {
        let mut pts = [Vec::new(), Vec::new()];
        let mut worst: f64 = 0.0;
        for (i, init) in INITIAL.iter().enumerate() {
            let a = &sims[l * INITIAL.len() + i].analysis;
            let shown = format!("{}/{}/{}", init[0], init[1], init[2]);
            let mut row: Vec<Cell> = vec![(*level).into(), shown.into(), (i + 1).into(), a.replicates.into()];
            row.extend(stationary_cells(a));
            rows.push(row);
            let sem = a.stationary.sem.clone().unwrap_or_else(|| vec![0.0; 3]);
            for j in 0..2 {
                pts[j].push(((i + 1) as f64, a.stationary.mean[j + 1], sem[j + 1]));
            }
            for b in &sims[l * INITIAL.len()..l * INITIAL.len() + i] {
                let (ma, sa) = (&a.stationary.mean, &sem);
                let mb = &b.analysis.stationary.mean;
                let sb = b.analysis.stationary.sem.clone().unwrap_or_else(|| vec![0.0; 3]);
                for j in 1..3 {
                    let se = (sa[j] * sa[j] + sb[j] * sb[j]).sqrt();
                    if se > 0.0 {
                        worst = worst.max((ma[j] - mb[j]).abs() / se);
                    }
                }
            }
        }
        let _ = write!(caption, " {level} {worst:.1}");
        for (j, p) in pts.into_iter().enumerate() {
            series.push(Series::new(format!("f_{}, {level}", j + 1), lighten(state_colour(j + 1), 0.4 * l as f64), p));
        }
    }
    caption.push_str(" (about 3 or less is what chance gives)");
    out.csv(
        "8_initial_conditions",
        &format!(
            "stationary state from four initial conditions, well mixed and emulated, lambda = {lambda}, symmetric"
        ),
        &rows,
    )?;
    out.figure(
        "8_initial_conditions",
        &caption,
        &figure("Independence of the initial condition", "initial condition", "stationary fraction", series),
    )?;
    Ok(())
}
