//! Sections 5 (quenched fractions against lambda for several r_int), 6
//! (f_2 and Q against N, r_int and eta / eta*) and 7 (robots detected).

use kilobee_meanfield::stationary::stationary;
use kilobee_model::stats::Moments;
use kilobee_model::{Dance, Model};
use kilobee_plot::{Series, Style, lighten, state_colour};
use kilobee_space::Arena;
use rayon::prelude::*;

use super::levels::lambdas;
use super::networks::{Thresholds, quenched};
use super::{
    Cell, Out, ReproduceError, Rows, Sim, Study, f, figure, int, level_colour, names, shade, simulate_all,
    stationary_cells, stationary_names, study_initial,
};

fn radii(study: Study) -> Vec<f64> {
    (3..=12).step_by(study.pick(1, 3)).map(|r| r as f64).collect()
}

fn symmetric_model(lambda: f64) -> Model {
    super::study_model("symmetric", lambda, Dance::Fixed)
}

/// Section 5.
pub(crate) fn quenched_radii(out: &mut Out, study: Study) -> Result<(), ReproduceError> {
    let mut keys = Vec::new();
    let mut scenarios = Vec::new();
    for &r in &radii(study) {
        for &lambda in &lambdas(study) {
            let tag = 5000 + 100 * r as u64 + (lambda * 10.0).round() as u64;
            scenarios.push(study.scenario(
                "scenarios/quenched-symmetric.toml",
                &[("network.r_int", f(r)), ("model.lambda", f(lambda))],
                tag,
            )?);
            keys.push((r, lambda));
        }
    }
    let sims = simulate_all(&scenarios, false)?;
    let more = stationary_names(2);
    let mut extra = more.clone();
    extra.extend(["mean_field_f_1", "mean_field_f_2", "isolated_f_1", "isolated_f_2"].map(String::from));
    let mut rows = Rows::new(&names(&["r_int", "lambda", "replicates"], &extra));
    for (&(r, lambda), sim) in keys.iter().zip(&sims) {
        let model = symmetric_model(lambda);
        let (mf, iso) = (stationary(&model), model.isolated_stationary());
        let mut row: Vec<Cell> = vec![r.into(), lambda.into(), sim.analysis.replicates.into()];
        row.extend(stationary_cells(&sim.analysis));
        row.extend([mf.f[1].into(), mf.f[2].into(), iso[1].into(), iso[2].into()]);
        rows.push(row);
    }
    let (n, big_r) = (sims[0].scenario.swarm().n(), sims[0].scenario.arena().radius());
    out.csv("5_quenched_vs_lambda", &format!("quenched configurations (N = {n}, R = {big_r} cm, symmetric discovery): stationary fractions and Q per r_int and lambda, with the mean-field and isolated-agent values"), &rows)?;
    let grid: Vec<f64> = (0..=90).map(|i| i as f64 / 100.0).collect();
    let rs = radii(study);
    for j in [1usize, 2] {
        let mut series = Vec::new();
        for (i, &r) in rs.iter().enumerate() {
            let pts = keys
                .iter()
                .zip(&sims)
                .filter(|((kr, _), _)| *kr == r)
                .map(|((_, l), s)| {
                    (*l, s.analysis.stationary.mean[j], s.analysis.stationary.sem.as_ref().map_or(0.0, |e| e[j]))
                })
                .collect();
            series.push(Series::new(format!("r_int = {r} cm"), lighten(state_colour(j), shade(i, rs.len())), pts));
        }
        series.push(
            Series::new(
                "mean field",
                (0, 0, 0),
                grid.iter().map(|&l| (l, stationary(&symmetric_model(l)).f[j], 0.0)).collect(),
            )
            .with_style(Style::Dashed),
        );
        series.push(
            Series::new(
                "isolated agents",
                (130, 130, 130),
                grid.iter().map(|&l| (l, symmetric_model(l).isolated_stationary()[j], 0.0)).collect(),
            )
            .with_style(Style::Dashed),
        );
        out.figure(
            &format!("5_f{j}_vs_lambda"),
            &format!("quenched, N = {n}, symmetric discovery: stationary <f_{j}> against lambda for r_int = {} cm (lighter: larger r_int; bars one standard error), between the isolated-agent (grey) and mean-field (black) limits", super::list(&rs)),
            &figure(&format!("Quenched <f_{j}> against lambda"), "interdependence lambda", &format!("stationary f_{j}"), series),
        )?;
    }
    Ok(())
}

/// The radius within which an agent hears others: the quenched level's
/// r_int, the robots' acceptance distance.
fn interaction_radius(s: &kilobee_run::Scenario) -> f64 {
    match s.level() {
        kilobee_run::Level::Kilobots => s.kilobots().decision.max_distance,
        _ => s.r_int(),
    }
}

/// Levels and lambdas of section 6.
const LEVELS6: [&str; 2] = ["quenched", "kilobots"];
const LAMBDAS6: [f64; 3] = [0.3, 0.6, 0.9];
/// The IR range of section 6's emulated runs over r_int: beyond every radius, so
/// the channel never cuts one off.
const IR_RANGE6: f64 = 13.0;

fn sizes(study: Study) -> Vec<u64> {
    (5..=35).step_by(study.pick(5, 15)).collect()
}

/// One point of section 6.
struct Point6 {
    level: &'static str,
    lambda: f64,
    x: f64,
    eta_ratio: f64,
    sim: Sim,
}

/// Section 6; returns the emulated runs over N at lambda = 0.6 (with
/// detections) for section 7.
pub(crate) fn density_and_range(
    out: &mut Out,
    study: Study,
    t: &Thresholds,
) -> Result<Vec<(u64, Sim)>, ReproduceError> {
    // r*(N) of quenched configurations in the fixed arena R = 20 cm.
    let fixed_r: Vec<(u64, f64)> = sizes(study)
        .par_iter()
        .map(|&n| {
            let arena = Arena::new(20.0, 3.3)?;
            Ok((n, quenched(study, n, arena)?.threshold.r_star))
        })
        .collect::<Result<_, ReproduceError>>()?;
    let r_star_35 = t.quenched_r_star(35).ok_or(ReproduceError::NoThreshold(35))?;
    // Against N.
    let mut keys = Vec::new();
    let mut scenarios = Vec::new();
    for (l, &level) in LEVELS6.iter().enumerate() {
        for &lambda in &LAMBDAS6 {
            for &(n, r_star) in &fixed_r {
                let edits = [("model.lambda", f(lambda)), ("swarm.n", int(n)), ("swarm.initial", study_initial(n))];
                let tag = 6000 + 1000 * l as u64 + 100 * (lambda * 10.0).round() as u64 + n;
                let s = study.scenario(&format!("scenarios/{level}-symmetric.toml"), &edits, tag)?;
                keys.push((level, lambda, n as f64, (interaction_radius(&s) / r_star).powi(2)));
                scenarios.push(s);
            }
        }
    }
    let by_n: Vec<Point6> = scenarios
        .par_iter()
        .zip(keys.par_iter())
        .map(|(s, &(level, lambda, x, eta_ratio))| {
            let sim = super::simulate(s, level == "kilobots" && (lambda - 0.6).abs() < 1e-9)?;
            Ok(Point6 { level, lambda, x, eta_ratio, sim })
        })
        .collect::<Result<_, ReproduceError>>()?;
    // Against r_int (the robots' acceptance distance; the IR range is 13 cm so
    // the channel never cuts a radius off).
    let mut keys = Vec::new();
    let mut scenarios = Vec::new();
    for (l, &level) in LEVELS6.iter().enumerate() {
        for &lambda in &LAMBDAS6 {
            for &r in &radii(study) {
                let mut edits = vec![("model.lambda", f(lambda))];
                if level == "kilobots" {
                    edits.extend([("decision.max_distance", f(r)), ("ir.range", f(IR_RANGE6))]);
                } else {
                    edits.push(("network.r_int", f(r)));
                }
                let tag = 6500 + 1000 * l as u64 + 100 * (lambda * 10.0).round() as u64 + r as u64;
                scenarios.push(study.scenario(&format!("scenarios/{level}-symmetric.toml"), &edits, tag)?);
                keys.push((level, lambda, r, (r / r_star_35).powi(2)));
            }
        }
    }
    let sims = simulate_all(&scenarios, false)?;
    let by_r: Vec<Point6> = keys
        .into_iter()
        .zip(sims)
        .map(|((level, lambda, x, eta_ratio), sim)| Point6 { level, lambda, x, eta_ratio, sim })
        .collect();
    let q6 = by_n.iter().find(|p| p.level == "quenched").map(|p| &p.sim.scenario);
    let (big_r, r_int) = q6.map_or((f64::NAN, f64::NAN), |s| (s.arena().radius(), s.r_int()));
    let n_r = by_r.first().map_or(0, |p| p.sim.scenario.swarm().n());
    let more = stationary_names(2);
    for (name, x_name, points, caption) in [
        (
            "6_vs_n",
            "n",
            &by_n,
            format!(
                "stationary state against N in a fixed arena (R = {big_r} cm, r_int = {r_int} cm), symmetric discovery; eta_over_eta_star = ({r_int} / r*(N))^2 with r*(N) of quenched configurations in the same arena"
            ),
        ),
        (
            "6_vs_r_int",
            "r_int",
            &by_r,
            format!(
                "stationary state against r_int at N = {n_r} (quenched: network radius; emulated: acceptance distance, IR range {IR_RANGE6} cm), symmetric discovery; eta_over_eta_star = (r_int / r*)^2"
            ),
        ),
    ] {
        let mut rows = Rows::new(&names(&["level", "lambda", x_name, "eta_over_eta_star", "replicates"], &more));
        for p in points {
            let mut row: Vec<Cell> =
                vec![p.level.into(), p.lambda.into(), p.x.into(), p.eta_ratio.into(), p.sim.analysis.replicates.into()];
            row.extend(stationary_cells(&p.sim.analysis));
            rows.push(row);
        }
        out.csv(name, &caption, &rows)?;
    }
    let value = |p: &Point6, what: &str| -> (f64, f64) {
        let a = &p.sim.analysis;
        if what == "q" {
            (a.consensus.mean, a.consensus.sem.unwrap_or(0.0))
        } else {
            (a.stationary.mean[2], a.stationary.sem.as_ref().map_or(0.0, |e| e[2]))
        }
    };
    let series_of = |points: &[Point6], what: &str, use_eta: bool, style: Style, suffix: &str| -> Vec<Series> {
        let mut out = Vec::new();
        for level in LEVELS6 {
            for (i, &lambda) in LAMBDAS6.iter().enumerate() {
                let pts = points
                    .iter()
                    .filter(|p| p.level == level && p.lambda == lambda)
                    .map(|p| {
                        let (y, e) = value(p, what);
                        (if use_eta { p.eta_ratio } else { p.x }, y, e)
                    })
                    .collect();
                out.push(
                    Series::new(
                        format!("{level}, lambda = {lambda}{suffix}"),
                        lighten(level_colour(level), shade(2 - i, 3)),
                        pts,
                    )
                    .with_style(style),
                );
            }
        }
        out
    };
    for (what, y_label) in [("f2", "stationary f_2"), ("q", "stationary Q = f_2 - 2 f_1")] {
        out.figure(
            &format!("6_{what}_vs_n"),
            &format!("{y_label} against N in a fixed arena of R = {big_r} cm, quenched (purple, r_int = {r_int} cm) and emulated robots (black), lambda = {} (darker: larger); bars one standard error", super::list(&LAMBDAS6)),
            &figure(&format!("{y_label} against N"), &format!("robots N (R = {big_r} cm)"), y_label, series_of(&by_n, what, false, Style::LinePoints, "")),
        )?;
        out.figure(
            &format!("6_{what}_vs_r_int"),
            &format!(
                "{y_label} against r_int at N = 35, quenched (network radius) and emulated robots (acceptance distance)"
            ),
            &figure(
                &format!("{y_label} against r_int"),
                "interaction radius r_int (cm)",
                y_label,
                series_of(&by_r, what, false, Style::LinePoints, ""),
            ),
        )?;
        let mut s = series_of(&by_r, what, true, Style::LinePoints, ", vary r_int");
        s.extend(series_of(&by_n, what, true, Style::Points, ", vary N"));
        out.figure(
            &format!("6_{what}_vs_eta"),
            &format!("{y_label} against the coverage eta / eta* (from varying r_int at N = {n_r}: lines; from varying N at R = {big_r} cm: dots); eta* from quenched percolation"),
            &figure(&format!("{y_label} against eta / eta*"), "eta / eta*", y_label, s),
        )?;
    }
    Ok(by_n
        .into_iter()
        .filter(|p| p.level == "kilobots" && (p.lambda - 0.6).abs() < 1e-9)
        .map(|p| (p.x as u64, p.sim))
        .collect())
}

/// Section 7 from the emulated runs over N at lambda = 0.6.
pub(crate) fn detections(out: &mut Out, runs: &[(u64, Sim)]) -> Result<(), ReproduceError> {
    let mut dist = Rows::new(&["n", "detected", "count", "p"]);
    let mut summary =
        Rows::new(&["n", "count", "mean", "std", "site_1_fraction", "site_2_fraction", "f_1_mean", "f_2_mean"]);
    let (mut d_series, mut mean_pts, mut frac_pts, mut f_pts) =
        (Vec::new(), Vec::new(), [Vec::new(), Vec::new()], [Vec::new(), Vec::new()]);
    for (i, (n, sim)) in runs.iter().enumerate() {
        let found = sim.detections.as_deref().ok_or(ReproduceError::Missing("detections"))?;
        let transient = sim.analysis.transient as u64;
        let mut counts: Vec<u64> = Vec::new();
        let (mut moments, mut heard, mut per_site) = (Moments::default(), 0u64, [0u64; 2]);
        for (_, _, d) in found.iter().filter(|(_, _, d)| d.window >= transient) {
            let k = d.detected as usize;
            if counts.len() <= k {
                counts.resize(k + 1, 0);
            }
            counts[k] += 1;
            moments.push(d.detected as f64);
            heard += u64::from(d.detected);
            per_site[0] += u64::from(d.per_site[0]);
            per_site[1] += u64::from(d.per_site[1]);
        }
        let (total, mean, std) = (moments.count, moments.mean, moments.std());
        let heard = (heard as f64).max(1.0);
        let frac = [per_site[0] as f64 / heard, per_site[1] as f64 / heard];
        let fm = &sim.analysis.stationary.mean;
        summary.push(vec![
            (*n).into(),
            total.into(),
            mean.into(),
            std.into(),
            frac[0].into(),
            frac[1].into(),
            fm[1].into(),
            fm[2].into(),
        ]);
        let mut pts = Vec::new();
        for (d, &c) in counts.iter().enumerate() {
            let p = c as f64 / total.max(1) as f64;
            dist.push(vec![(*n).into(), d.into(), c.into(), p.into()]);
            pts.push((d as f64, p, 0.0));
        }
        d_series.push(Series::new(
            format!("N = {n}"),
            lighten(level_colour("kilobots"), shade(runs.len() - 1 - i, runs.len())),
            pts,
        ));
        mean_pts.push((*n as f64, mean, std));
        for j in 0..2 {
            frac_pts[j].push((*n as f64, frac[j], 0.0));
            f_pts[j].push((*n as f64, fm[j + 1], 0.0));
        }
    }
    let s7 = runs.first().map(|(_, sim)| &sim.scenario);
    let (big_r, lambda) = s7.map_or((f64::NAN, f64::NAN), |s| (s.arena().radius(), s.model().lambda()));
    out.csv("7_detected_distribution", &format!("distinct robots detected per window by uncommitted robots (after the transient), emulated robots at R = {big_r} cm, lambda = {lambda}"), &dist)?;
    out.csv("7_detected_vs_n", "per N: detections counted, mean and standard deviation of distinct robots detected, the fraction of them dancing for each site, and the stationary f_j of the swarm", &summary)?;
    out.figure(
        "7_detected_distribution",
        &format!("distribution of the distinct robots an uncommitted robot detects in one window, N = {} in R = {big_r} cm (darker: larger N), lambda = {lambda}", super::list(&runs.iter().map(|r| r.0).collect::<Vec<_>>())),
        &figure("Robots detected per window", "distinct robots detected", "probability", d_series),
    )?;
    out.figure(
        "7_detected_vs_n",
        "mean distinct robots detected per window against N (bars one standard deviation)",
        &figure(
            "Robots detected against N",
            &format!("robots N (R = {big_r} cm)"),
            "distinct robots detected per window",
            vec![Series::new("emulated robots", level_colour("kilobots"), mean_pts)],
        ),
    )?;
    let mut s = Vec::new();
    for j in 0..2 {
        s.push(Series::new(format!("detected dancing for site {}", j + 1), state_colour(j + 1), frac_pts[j].clone()));
        s.push(
            Series::new(format!("f_{} of the swarm", j + 1), state_colour(j + 1), f_pts[j].clone())
                .with_style(Style::Dashed),
        );
    }
    out.figure(
        "7_detected_fraction_vs_n",
        "fraction of the robots detected that danced for site 1 (green) and site 2 (blue) against N, with the swarm's stationary f_j (dashed)",
        &figure("Detected fraction per site", &format!("robots N (R = {big_r} cm)"), "fraction", s),
    )?;
    Ok(())
}
