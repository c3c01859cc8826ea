//! Section 1 (emulated robots over time, stationary P(f_j)) and section 2
//! (well-mixed runs against the ODE, phase diagrams, lambda* against pi).

use kilobee_meanfield::phase::{Family, crossover_curve, grid, linspace};
use kilobee_meanfield::{Dopri5, integrate};
use kilobee_model::Dance;
use kilobee_model::stats::Moments;
use kilobee_plot::{Heatmap, Scale, Series, Style, lighten, state_colour};

use super::levels::LevelRuns;
use super::{DISCOVERY, Out, ReproduceError, Rows, Study, figure, shade, simulate_all, study_model};

/// Lambda values shown over time.
const SHOWN: [f64; 4] = [0.0, 0.3, 0.6, 0.9];

fn is_shown(lambda: f64) -> bool {
    SHOWN.iter().any(|&l| (l - lambda).abs() < 1e-9)
}

/// Mean and standard deviation over replicates at each time point.
fn mean_std(reps: &[Vec<Vec<f64>>], t: usize, j: usize) -> (f64, f64) {
    let m = Moments::of(reps.iter().filter_map(|r| r.get(t).map(|f| f[j])));
    (m.mean, m.std())
}

/// Section 1 from the kilobots runs of the level comparison.
pub(crate) fn kilobot_dynamics(out: &mut Out, runs: &LevelRuns) -> Result<(), ReproduceError> {
    let mut ts = Rows::new(&[
        "discovery",
        "lambda",
        "window",
        "f_0_mean",
        "f_0_std",
        "f_1_mean",
        "f_1_std",
        "f_2_mean",
        "f_2_std",
        "f_0_run0",
        "f_1_run0",
        "f_2_run0",
    ]);
    let mut dist = Rows::new(&["discovery", "lambda", "f", "p_0", "p_1", "p_2"]);
    for discovery in DISCOVERY {
        let shown: Vec<_> = runs.select(discovery, "kilobots").filter(|r| is_shown(r.lambda)).collect();
        let mut hist_series = Vec::new();
        for (i, r) in shown.iter().enumerate() {
            let reps = &r.sim.series.replicates;
            let mut series: Vec<Series> = Vec::new();
            let mut mean_lines = vec![Vec::new(); 3];
            let mut run0 = vec![Vec::new(); 3];
            for t in 0..reps[0].len() {
                let mut row = vec![discovery.into(), r.lambda.into(), t.into()];
                for j in 0..3 {
                    let (m, s) = mean_std(reps, t, j);
                    row.extend([m.into(), s.into()]);
                    mean_lines[j].push((t as f64, m, 0.0));
                    run0[j].push((t as f64, reps[0][t][j], 0.0));
                }
                row.extend((0..3).map(|j| reps[0][t][j].into()));
                ts.push(row);
            }
            for j in 0..3 {
                series.push(
                    Series::new(format!("f_{j}, run 0"), lighten(state_colour(j), 0.5), run0[j].clone())
                        .with_style(Style::Points),
                );
                series.push(
                    Series::new(format!("f_{j}, mean of {} runs", reps.len()), state_colour(j), mean_lines[j].clone())
                        .with_style(Style::Line),
                );
            }
            let s = &r.sim.scenario;
            let window = s.kilobots().decision.window;
            let x_label =
                format!("decision window ({window} loops = {:.2} s)", window as f64 * s.kilobots().robot.loop_s);
            out.figure(
                &format!("1_timeseries_{discovery}_lambda{}", r.lambda),
                &format!("emulated robots, N = {}, {discovery} discovery, lambda = {}: fractions uncommitted (red), site 1 (green), site 2 (blue) per decision window; dots one run, lines the mean of {}", s.swarm().n(), r.lambda, reps.len()),
                &figure(&format!("Emulated robots, {discovery}, lambda = {}", r.lambda), &x_label, "fraction of robots", series),
            )?;
            let (centres, p) = &r.sim.analysis.histograms;
            for (b, &c) in centres.iter().enumerate() {
                dist.push(vec![
                    discovery.into(),
                    r.lambda.into(),
                    c.into(),
                    p[0][b].into(),
                    p[1][b].into(),
                    p[2][b].into(),
                ]);
            }
            for j in [1, 2] {
                let pts = centres.iter().zip(&p[j]).map(|(&c, &q)| (c, q, 0.0)).collect();
                hist_series.push(Series::new(
                    format!("P(f_{j}), lambda = {}", r.lambda),
                    lighten(state_colour(j), shade(i, shown.len())),
                    pts,
                ));
            }
        }
        let transient = shown.first().map_or(0, |r| r.sim.analysis.transient);
        out.figure(
            &format!("1_distribution_{discovery}"),
            &format!("emulated robots, {discovery} discovery: stationary P(f_1) (greens) and P(f_2) (blues) after a transient of {transient} windows, lighter for larger lambda"),
            &figure(&format!("Stationary distributions, emulated robots, {discovery}"), "fraction f_j", "probability P(f_j)", hist_series),
        )?;
    }
    out.csv(
        "1_kilobots_timeseries",
        "per window: mean and standard deviation over runs of f_0, f_1, f_2, and run 0 itself",
        &ts,
    )?;
    let n = runs.select("symmetric", "kilobots").next().map_or(0, |r| r.sim.scenario.swarm().n());
    out.csv("1_kilobots_distributions", &format!("stationary P(f_j) on the bins k/{n}, after the transient"), &dist)?;
    Ok(())
}

/// Section 2.
pub(crate) fn well_mixed_and_mean_field(out: &mut Out, study: Study) -> Result<(), ReproduceError> {
    // Well-mixed realisations against the ODE (geometric dances, as in Galla's equations).
    let scenarios: Vec<_> = DISCOVERY
        .iter()
        .enumerate()
        .map(|(d, disc)| study.scenario(&format!("scenarios/{disc}.toml"), &[], 2000 + d as u64))
        .collect::<Result<_, _>>()?;
    let sims = simulate_all(&scenarios, false)?;
    let mut rows = Rows::new(&[
        "discovery",
        "step",
        "f_0_mean",
        "f_0_std",
        "f_1_mean",
        "f_1_std",
        "f_2_mean",
        "f_2_std",
        "ode_f_0",
        "ode_f_1",
        "ode_f_2",
        "replicates",
    ]);
    for ((discovery, scenario), sim) in DISCOVERY.iter().zip(&scenarios).zip(&sims) {
        let reps = &sim.series.replicates;
        let times: Vec<f64> = (0..reps[0].len()).map(|t| t as f64).collect();
        let ode = integrate(scenario.model(), &scenario.swarm().initial_fractions(), &times, &Dopri5::default())?;
        let mut series = Vec::new();
        let mut stoch = vec![Vec::new(); 3];
        for (t, y) in ode.iter().enumerate() {
            let mut row = vec![(*discovery).into(), t.into()];
            for (j, line) in stoch.iter_mut().enumerate() {
                let (m, s) = mean_std(reps, t, j);
                row.extend([m.into(), s.into()]);
                line.push((t as f64, m, if t % 10 == 0 { s } else { 0.0 }));
            }
            row.extend(y.iter().map(|&v| v.into()));
            row.push(reps.len().into());
            rows.push(row);
        }
        for (j, line) in stoch.into_iter().enumerate() {
            series.push(
                Series::new(format!("f_{j}, mean of {} runs", reps.len()), lighten(state_colour(j), 0.35), line)
                    .with_style(Style::Points),
            );
            let curve = ode.iter().enumerate().map(|(t, y)| (t as f64, y[j], 0.0)).collect();
            series.push(Series::new(format!("f_{j}, ODE"), state_colour(j), curve).with_style(Style::Line));
        }
        out.figure(
            &format!("2_well_mixed_vs_ode_{discovery}"),
            &format!("well-mixed swarm of {}, lambda = {}, {discovery} discovery (geometric dances): mean of {} realisations (dots; bars one standard deviation every 10 steps) against the integrated mean-field ODE (lines)", scenario.swarm().n(), scenario.model().lambda(), reps.len()),
            &figure(&format!("Well mixed against the ODE, {discovery}"), "time step", "fraction of agents", series),
        )?;
    }
    out.csv(
        "2_well_mixed_vs_ode",
        "per step: mean and standard deviation over realisations, and the ODE solution from the same initial fractions",
        &rows,
    )?;

    // Phase diagrams over the symmetric plane (pi_1 = pi_2 = s) and the
    // asymmetric one (pi_1 = 2 s, pi_2 = s).
    let cells = study.pick(51, 21);
    let lambdas = linspace(0.0, 0.98, study.pick(50, 20));
    for discovery in DISCOVERY {
        let (family, s_max, x_label) = if discovery == "asymmetric" {
            (Family { offset: vec![0.0, 0.0], weights: vec![2.0, 1.0] }, 1.0 / 3.0, "pi_2 (with pi_1 = 2 pi_2)")
        } else {
            (Family::symmetric(2), 0.5, "pi_1 = pi_2")
        };
        let s = linspace(0.0, s_max, cells);
        let model = study_model(discovery, 0.6, Dance::Geometric);
        let points = grid(&model, &family, &s, &lambdas)?;
        let mut rows = Rows::new(&["s", "pi_1", "pi_2", "lambda", "f_0", "f_1", "f_2", "q", "stable"]);
        for p in &points {
            let st = &p.stationary;
            rows.push(vec![
                p.s.into(),
                p.discovery[0].into(),
                p.discovery[1].into(),
                p.lambda.into(),
                st.f[0].into(),
                st.f[1].into(),
                st.f[2].into(),
                st.consensus.into(),
                (st.stable as u64).into(),
            ]);
        }
        out.csv(
            &format!("2_phase_{discovery}"),
            &format!("mean-field stationary state over the {discovery} plane (q_1 = 7, q_2 = 10)"),
            &rows,
        )?;
        let curve = crossover_curve(&model, 1, &[7.0], &family, &s)?;
        let star: Vec<(f64, f64, f64)> =
            curve.iter().filter_map(|c| c.crossover.lambda_star().map(|l| (c.s, l, 0.0))).collect();
        // `grid` is s-major: point (ix, iy) is ix * lambdas + iy.
        let at = |ix: usize, iy: usize| &points[ix * lambdas.len() + iy].stationary;
        for (what, label, scale) in
            [("f2", "stationary f_2", Scale::Sequential), ("q", "stationary Q", Scale::Diverging)]
        {
            let v = |st: &kilobee_meanfield::Stationary| if what == "q" { st.consensus } else { st.f[2] };
            let values: Vec<Vec<f64>> =
                (0..lambdas.len()).map(|iy| (0..s.len()).map(|ix| v(at(ix, iy))).collect()).collect();
            let map = Heatmap {
                title: format!("Mean field: {label}, {discovery} plane"),
                x_label: x_label.into(),
                y_label: "interdependence lambda".into(),
                value_label: label.into(),
                x: s.clone(),
                y: lambdas.clone(),
                values,
                scale,
                overlay: vec![Series::new("lambda* (Q = 0)", (0, 0, 0), star.clone()).with_style(Style::Line)],
            };
            out.heatmap(
                &format!("2_phase_{what}_{discovery}"),
                &format!("mean field over the {discovery} plane (q_1 = 7, q_2 = 10): {label}; black line the crossover lambda* above which Q > 0"),
                &map,
            )?;
        }
    }

    // lambda* against pi for several q_1 (q_2 = 10), symmetric discovery.
    let qualities = [2.0, 4.0, 6.0, 7.0, 8.0, 9.0];
    let s = linspace(0.0, 0.5, study.pick(101, 26));
    let model = study_model("symmetric", 0.6, Dance::Geometric);
    let curve = crossover_curve(&model, 1, &qualities, &Family::symmetric(2), &s)?;
    let mut rows = Rows::new(&["q_1", "pi", "lambda_star", "regime"]);
    let mut series = Vec::new();
    for (i, &q) in qualities.iter().enumerate() {
        let pts: Vec<(f64, f64, f64)> = curve
            .iter()
            .filter(|c| c.quality == q)
            .map(|c| {
                rows.push(vec![
                    q.into(),
                    c.s.into(),
                    c.crossover.lambda_star().unwrap_or(f64::NAN).into(),
                    c.crossover.regime().name().into(),
                ]);
                (c.s, c.crossover.lambda_star().unwrap_or(f64::NAN), 0.0)
            })
            .collect();
        let colour = Scale::Sequential.colour(i as f64, 0.0, (qualities.len() - 1) as f64);
        series.push(Series::new(format!("q_1 = {q}"), colour, pts).with_style(Style::Line));
    }
    out.csv(
        "2_crossover_curves",
        "mean-field lambda* against pi_1 = pi_2 for several q_1 with q_2 = 10 (NaN: no crossover, see regime)",
        &rows,
    )?;
    out.figure(
        "2_crossover_curves",
        "mean field: the crossover lambda* against pi_1 = pi_2 for q_1 = 2..9 and q_2 = 10; above a curve the swarm reaches strong consensus; for q_1 = 2 and 4 it is strong at every lambda once pi > 0 (regime always-strong in the CSV), so only their pi = 0 point lambda* = r_2 = 0.1 is drawn",
        &figure("Crossover lambda* against discovery", "pi_1 = pi_2", "lambda*", series),
    )?;
    Ok(())
}
