//! Section 1 (emulated robots over time, stationary P(f_j)) and the
//! well-mixed part of section 2 (realisations against the ODE); the
//! mean-field parts of section 2 are in `phase`.

use kilobee_meanfield::{Dopri5, integrate};
use kilobee_model::stats::Moments;
use kilobee_plot::{Series, Style, lighten, state_colour};

use super::levels::{LevelRun, LevelRuns};
use super::{
    Columns, DISCOVERY, Drawn, Out, ReproduceError, Rows, Sim, Study, figure, mean_std_cells, phase, shade,
    simulate_all,
};

/// Lambda values shown over time.
const SHOWN: [f64; 4] = [0.0, 0.3, 0.6, 0.9];

fn is_shown(lambda: f64) -> bool {
    SHOWN.iter().any(|&l| (l - lambda).abs() < 1e-9)
}

/// Per time point, the mean and standard deviation over replicates of f_0, f_1, f_2.
type Moments3 = Vec<[(f64, f64); 3]>;

/// [`Moments3`] of replicates' series, over the first replicate's length.
fn moments(reps: &[Vec<Vec<f64>>]) -> Moments3 {
    let at = |t: usize, j: usize| {
        let m = Moments::of(reps.iter().filter_map(|r| r.get(t).map(|f| f[j])));
        (m.mean, m.std())
    };
    (0..reps[0].len()).map(|t| [at(t, 0), at(t, 1), at(t, 2)]).collect()
}

/// The per-time mean and standard deviation columns.
fn mean_std_columns(fixed: &[&str]) -> Columns {
    Columns::new(fixed).states(2, &["mean", "std"])
}

/// A kilobots run of the level comparison shown over time.
struct Shown<'a> {
    run: &'a LevelRun,
    moments: Moments3,
}

/// Section 1 from the kilobots runs of the level comparison.
pub(crate) fn kilobot_dynamics(out: &mut Out, runs: &LevelRuns) -> Result<(), ReproduceError> {
    let shown = shown_runs(runs);
    let (series, distributions) = (timeseries_rows(&shown), distribution_rows(&shown));
    out.figures(&kilobot_figures(&shown))?;
    out.csv(
        "1_kilobots_timeseries",
        "per window: mean and standard deviation over runs of f_0, f_1, f_2, and run 0 itself",
        &series,
    )?;
    let n = runs.select("symmetric", "kilobots").next().map_or(0, |r| r.sim.scenario.swarm().n());
    out.csv(
        "1_kilobots_distributions",
        &format!("stationary P(f_j) on the bins k/{n}, after the transient"),
        &distributions,
    )?;
    Ok(())
}

/// The kilobots runs at the lambdas shown, discovery by discovery.
fn shown_runs(runs: &LevelRuns) -> Vec<Shown<'_>> {
    DISCOVERY
        .iter()
        .flat_map(|d| runs.select(d, "kilobots").filter(|r| is_shown(r.lambda)))
        .map(|run| Shown { run, moments: moments(&run.sim.series.replicates) })
        .collect()
}

fn timeseries_rows(shown: &[Shown]) -> Rows {
    let mut rows = mean_std_columns(&["discovery", "lambda", "window"]).states(2, &["run0"]).rows();
    for s in shown {
        let run0 = &s.run.sim.series.replicates[0];
        for (t, m) in s.moments.iter().enumerate() {
            let mut row = vec![s.run.discovery.into(), s.run.lambda.into(), t.into()];
            row.extend(mean_std_cells(m));
            row.extend((0..3).map(|j| run0[t][j].into()));
            rows.push(row);
        }
    }
    rows
}

fn distribution_rows(shown: &[Shown]) -> Rows {
    let mut rows = Rows::new(&["discovery", "lambda", "f", "p_0", "p_1", "p_2"]);
    for s in shown {
        let (centres, p) = &s.run.sim.analysis.histograms;
        for (b, &c) in centres.iter().enumerate() {
            let mut row = vec![s.run.discovery.into(), s.run.lambda.into(), c.into()];
            row.extend((0..3).map(|j| p[j][b].into()));
            rows.push(row);
        }
    }
    rows
}

/// Per discovery: each shown run over time, then the stationary distributions.
fn kilobot_figures(shown: &[Shown]) -> Vec<Drawn> {
    let mut drawn = Vec::new();
    for discovery in DISCOVERY {
        let of: Vec<&Shown> = shown.iter().filter(|s| s.run.discovery == discovery).collect();
        drawn.extend(of.iter().map(|s| timeseries_figure(s)));
        drawn.push(distribution_figure(discovery, &of));
    }
    drawn
}

fn timeseries_figure(shown: &Shown) -> Drawn {
    let (r, reps) = (shown.run, &shown.run.sim.series.replicates);
    let discovery = r.discovery;
    let mut series = Vec::new();
    for j in 0..3 {
        let run0 = reps[0].iter().enumerate().map(|(t, f)| (t as f64, f[j], 0.0));
        series.push(
            Series::new(format!("f_{j}, run 0"), lighten(state_colour(j), 0.5), run0.collect())
                .with_style(Style::Points),
        );
        let mean = shown.moments.iter().enumerate().map(|(t, m)| (t as f64, m[j].0, 0.0)).collect();
        series.push(
            Series::new(format!("f_{j}, mean of {} runs", reps.len()), state_colour(j), mean).with_style(Style::Line),
        );
    }
    let s = &r.sim.scenario;
    let window = s.kilobots().decision.window;
    let x_label = format!("decision window ({window} loops = {:.2} s)", window as f64 * s.kilobots().robot.loop_s);
    Drawn::new(
        format!("1_timeseries_{discovery}_lambda{}", r.lambda),
        format!(
            "emulated robots, N = {}, {discovery} discovery, lambda = {}: fractions uncommitted (red), site 1 (green), site 2 (blue) per decision window; dots one run, lines the mean of {}",
            s.swarm().n(),
            r.lambda,
            reps.len()
        ),
        figure(&format!("Emulated robots, {discovery}, lambda = {}", r.lambda), &x_label, "fraction of robots", series),
    )
}

fn distribution_figure(discovery: &str, shown: &[&Shown]) -> Drawn {
    let mut series = Vec::new();
    for (i, s) in shown.iter().enumerate() {
        let (centres, p) = &s.run.sim.analysis.histograms;
        for j in [1, 2] {
            let pts = centres.iter().zip(&p[j]).map(|(&c, &q)| (c, q, 0.0)).collect();
            series.push(Series::new(
                format!("P(f_{j}), lambda = {}", s.run.lambda),
                lighten(state_colour(j), shade(i, shown.len())),
                pts,
            ));
        }
    }
    let transient = shown.first().map_or(0, |s| s.run.sim.analysis.transient);
    Drawn::new(
        format!("1_distribution_{discovery}"),
        format!(
            "emulated robots, {discovery} discovery: stationary P(f_1) (greens) and P(f_2) (blues) after a transient of {transient} windows, lighter for larger lambda"
        ),
        figure(
            &format!("Stationary distributions, emulated robots, {discovery}"),
            "fraction f_j",
            "probability P(f_j)",
            series,
        ),
    )
}

/// Section 2: well-mixed runs against the ODE, phase diagrams, lambda* against pi.
pub(crate) fn well_mixed_and_mean_field(out: &mut Out, study: Study) -> Result<(), ReproduceError> {
    well_mixed_vs_ode(out, study)?;
    phase::phase_diagrams(out, study)?;
    phase::crossover_curves(out, study)
}

/// Well-mixed realisations of a discovery scenario and the ODE integrated
/// from the same initial fractions at every step.
struct OdeRun {
    discovery: &'static str,
    sim: Sim,
    moments: Moments3,
    ode: Vec<Vec<f64>>,
}

/// Well-mixed realisations against the ODE (geometric dances, as in Galla's equations).
fn well_mixed_vs_ode(out: &mut Out, study: Study) -> Result<(), ReproduceError> {
    let runs = ode_runs(study)?;
    out.figures(&runs.iter().map(ode_figure).collect::<Vec<_>>())?;
    out.csv(
        "2_well_mixed_vs_ode",
        "per step: mean and standard deviation over realisations, and the ODE solution from the same initial fractions",
        &ode_rows(&runs),
    )
}

fn ode_runs(study: Study) -> Result<Vec<OdeRun>, ReproduceError> {
    let scenarios: Vec<_> = DISCOVERY
        .iter()
        .enumerate()
        .map(|(d, disc)| study.scenario(&format!("scenarios/{disc}.toml"), &[], 2000 + d as u64))
        .collect::<Result<_, _>>()?;
    let sims = simulate_all(&scenarios, false)?;
    DISCOVERY
        .into_iter()
        .zip(sims)
        .map(|(discovery, sim)| {
            let (s, reps) = (&sim.scenario, &sim.series.replicates);
            let times: Vec<f64> = (0..reps[0].len()).map(|t| t as f64).collect();
            let ode = integrate(
                s.model().expect("the study's scenarios have a model"),
                &s.swarm().initial_fractions(),
                &times,
                &Dopri5::default(),
            )?;
            Ok(OdeRun { discovery, moments: moments(reps), sim, ode })
        })
        .collect()
}

fn ode_rows(runs: &[OdeRun]) -> Rows {
    let mut rows = mean_std_columns(&["discovery", "step"]).fractions("ode_", 0..=2).then(&["replicates"]).rows();
    for r in runs {
        for (t, (y, m)) in r.ode.iter().zip(&r.moments).enumerate() {
            let mut row = vec![r.discovery.into(), t.into()];
            row.extend(mean_std_cells(m));
            row.extend(y.iter().map(|&v| v.into()));
            row.push(r.sim.series.replicates.len().into());
            rows.push(row);
        }
    }
    rows
}

fn ode_figure(r: &OdeRun) -> Drawn {
    let (discovery, s, reps) = (r.discovery, &r.sim.scenario, r.sim.series.replicates.len());
    let mut series = Vec::new();
    for j in 0..3 {
        // Bars every 10 steps, so that they do not hide the mean.
        let mean =
            r.moments.iter().enumerate().map(|(t, m)| (t as f64, m[j].0, if t % 10 == 0 { m[j].1 } else { 0.0 }));
        series.push(
            Series::new(format!("f_{j}, mean of {reps} runs"), lighten(state_colour(j), 0.35), mean.collect())
                .with_style(Style::Points),
        );
        let curve = r.ode.iter().enumerate().map(|(t, y)| (t as f64, y[j], 0.0)).collect();
        series.push(Series::new(format!("f_{j}, ODE"), state_colour(j), curve).with_style(Style::Line));
    }
    Drawn::new(
        format!("2_well_mixed_vs_ode_{discovery}"),
        format!(
            "well-mixed swarm of {}, lambda = {}, {discovery} discovery (geometric dances): mean of {reps} realisations (dots; bars one standard deviation every 10 steps) against the integrated mean-field ODE (lines)",
            s.swarm().n(),
            s.model().expect("the study's scenarios have a model").lambda()
        ),
        figure(&format!("Well mixed against the ODE, {discovery}"), "time step", "fraction of agents", series),
    )
}
