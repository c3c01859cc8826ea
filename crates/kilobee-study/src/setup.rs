//! Section 10: the study's swarm as the real experiment was set up (a still
//! beacon at the centre and two still relays keeping the windows in step,
//! uncounted, beside 35 bees that follow the beacon's window number) against
//! the same 35 bees on one program, each keeping windows by its own clock.
//! Both run the robots' own C programs (`robots/`), written into the output
//! directory so that the run can be repeated from it.

use std::fs;
use std::path::Path;

use kilobee_plot::{Series, Style, state_colour};
use kilobee_run::program;
use kilobee_run::scenario::{Overrides, Scenario};

use super::{Columns, Out, ReproduceError, Sim, figure, simulate, stationary_cells};

/// The robots' programs, compiled in: what the section writes and runs.
const PROGRAMS: [(&str, &str); 7] = [
    ("bee.c", include_str!("../../../robots/bee.c")),
    ("beacon.c", include_str!("../../../robots/beacon.c")),
    ("relay.c", include_str!("../../../robots/relay.c")),
    ("beacon.h", include_str!("../../../robots/beacon.h")),
    ("check.h", include_str!("../../../robots/check.h")),
    ("walk.h", include_str!("../../../robots/walk.h")),
    ("walk.c", include_str!("../../../robots/walk.c")),
];

/// The two set-ups, as shipped (`scenarios/`), their programs beside them.
const SETUPS: [(&str, &str, &str); 2] = [
    ("beacon", "study-setup.toml", include_str!("../../../scenarios/study-setup.toml")),
    ("one program", "kilobots-c.toml", include_str!("../../../scenarios/kilobots-c.toml")),
];

/// Section 10: both set-ups, their stationary statistics and detections, and
/// their fractions and detections per window side by side.
pub(crate) fn beacon_and_relays(out: &mut Out, study: super::Study) -> Result<(), ReproduceError> {
    let dir = out.dir.join("10_programs");
    let scenarios = write_setups(&dir)?;
    out.listed(
        "10_programs",
        "the robots' programs and both scenarios as run (kilobee run 10_programs/scenarios/study-setup.toml repeats the set-up with the beacon, at the shipped replicates)",
    );
    let mut sims = Vec::new();
    for (name, scenario) in scenarios {
        let mut s = scenario;
        if study.quick {
            s = s.edit(super::quick_edits(&s))?;
        }
        // One seed for both set-ups, the study's own for this section.
        let s = program::load(s.with_seed(kilobee_random::stream::point_seed(s.seed(), 10_000)))?;
        sims.push((name, simulate(&s, true)?));
    }
    let k = 2;
    let mut rows = Columns::new(&["setup", "robots", "counted", "replicates"])
        .stationary(k)
        .then(&["detected_mean", "detected_std", "detections"])
        .rows();
    for (name, sim) in &sims {
        let d = detected(sim);
        let mut row = vec![
            (*name).into(),
            sim.scenario.robots().into(),
            sim.scenario.swarm().n().into(),
            (sim.series.replicates.len() as u64).into(),
        ];
        row.extend(stationary_cells(&sim.analysis));
        row.extend([d.0.into(), d.1.into(), d.2.into()]);
        rows.push(row);
    }
    out.csv(
        "10_setup",
        "the study's swarm (35 bees on robots/bee.c, lambda = 0.6, symmetric discovery) as the real experiment was set up (a still beacon at the centre and two still relays, uncounted, the bees' windows following the beacon) and on one program (each bee keeping windows by its own clock): stationary fractions and Q from the transient on, and distinct robots an uncommitted bee detected per window",
        &rows,
    )?;
    let window_rows = per_window_rows(&sims);
    out.csv(
        "10_setup_windows",
        "per window and set-up: the mean fractions over replicates and the mean distinct robots detected by uncommitted bees",
        &window_rows.0,
    )?;
    out.figure(
        "10_setup",
        "mean fractions per window over replicates: with the beacon and relays (solid) and on one program (dashed); uncommitted red, site 1 green, site 2 blue",
        &figure("The real set-up against one program", "decision window", "fraction of bees", window_rows.1),
    )
}

/// Writes the programs and both scenarios into `dir` and reads the scenarios back.
fn write_setups(dir: &Path) -> Result<Vec<(&'static str, Scenario)>, ReproduceError> {
    let robots = dir.join("robots");
    let scenarios = dir.join("scenarios");
    fs::create_dir_all(&robots)?;
    fs::create_dir_all(&scenarios)?;
    for (name, text) in PROGRAMS {
        fs::write(robots.join(name), text)?;
    }
    let mut read = Vec::new();
    for (name, file, text) in SETUPS {
        let path = scenarios.join(file);
        fs::write(&path, text)?;
        read.push((name, Scenario::from_toml(text, &path.display().to_string(), &Overrides::default())?));
    }
    Ok(read)
}

/// Mean and standard deviation of distinct robots detected from the
/// transient on, and the detections counted.
pub(crate) fn detected(sim: &Sim) -> (f64, f64, u64) {
    let mut m = kilobee_model::stats::Moments::default();
    let transient = sim.analysis.transient as u64;
    for (_, _, d) in sim.detections.iter().flatten().filter(|(_, _, d)| d.window >= transient) {
        m.push(f64::from(d.detected));
    }
    (m.mean, m.std(), m.count)
}

/// The per-window table and the figure's series.
fn per_window_rows(sims: &[(&str, Sim)]) -> (super::Rows, Vec<Series>) {
    let mut rows = super::Rows::new(&["setup", "window", "f_0", "f_1", "f_2", "detected_mean"]);
    let mut series = Vec::new();
    for (name, sim) in sims {
        let reps = &sim.series.replicates;
        let windows = reps.iter().map(Vec::len).min().unwrap_or(0);
        let mut detected = vec![kilobee_model::stats::Moments::default(); windows];
        for (_, _, d) in sim.detections.iter().flatten() {
            if let Some(m) = detected.get_mut(d.window as usize) {
                m.push(f64::from(d.detected));
            }
        }
        let mut points: Vec<Vec<(f64, f64, f64)>> = (0..3).map(|_| Vec::with_capacity(windows)).collect();
        for t in 0..windows {
            let mean: Vec<f64> =
                (0..3).map(|j| reps.iter().map(|r| r[t][j]).sum::<f64>() / reps.len() as f64).collect();
            let d = if detected[t].count > 0 { detected[t].mean } else { f64::NAN };
            rows.push(vec![
                (*name).into(),
                (t as u64).into(),
                mean[0].into(),
                mean[1].into(),
                mean[2].into(),
                d.into(),
            ]);
            for j in 0..3 {
                points[j].push((t as f64, mean[j], 0.0));
            }
        }
        let style = if *name == "beacon" { Style::Line } else { Style::Dashed };
        for (j, pts) in points.into_iter().enumerate() {
            series.push(Series::new(format!("f_{j}, {name}"), state_colour(j), pts).with_style(style));
        }
    }
    (rows, series)
}
