//! Sections 5 (quenched fractions against lambda for several r_int) and 6
//! (f_2 and Q against N, r_int and eta / eta*); section 7 reads the runs of
//! 6 (`detected`).

use kilobee_meanfield::stationary::stationary;
use kilobee_model::{Dance, Model};
use kilobee_plot::{Series, Style, lighten, state_colour};
use kilobee_space::Arena;
use rayon::prelude::*;

use super::levels::lambdas;
use super::networks::{Thresholds, quenched};
use super::{
    Cell, Columns, Drawn, Out, ReproduceError, Rows, Sim, Study, f, figure, int, level_colour, shade, simulate_all,
    stationary_cells, study_initial,
};

fn radii(study: Study) -> Vec<f64> {
    (3..=12).step_by(study.pick(1, 3)).map(|r| r as f64).collect()
}

fn symmetric_model(lambda: f64) -> Model {
    super::study_model("symmetric", lambda, Dance::Fixed)
}

/// A run of section 5: quenched configurations at one r_int and lambda.
struct RadiusRun {
    r: f64,
    lambda: f64,
    sim: Sim,
}

/// Section 5.
pub(crate) fn quenched_radii(out: &mut Out, study: Study) -> Result<(), ReproduceError> {
    let runs = radius_runs(study)?;
    let s = &runs[0].sim.scenario;
    let (n, big_r) = (s.swarm().n(), s.arena().radius());
    out.csv("5_quenched_vs_lambda", &format!("quenched configurations (N = {n}, R = {big_r} cm, symmetric discovery): stationary fractions and Q per r_int and lambda, with the mean-field and isolated-agent values"), &radius_rows(&runs))?;
    out.figures(&radius_figures(&radii(study), n, &runs))
}

fn radius_runs(study: Study) -> Result<Vec<RadiusRun>, ReproduceError> {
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
    Ok(keys.into_iter().zip(sims).map(|((r, lambda), sim)| RadiusRun { r, lambda, sim }).collect())
}

fn radius_rows(runs: &[RadiusRun]) -> Rows {
    let columns = Columns::new(&["r_int", "lambda", "replicates"]).stationary(2);
    let mut rows = columns.fractions("mean_field_", 1..=2).fractions("isolated_", 1..=2).rows();
    for run in runs {
        let model = symmetric_model(run.lambda);
        let (mf, iso) = (stationary(&model), model.isolated_stationary());
        let mut row: Vec<Cell> = vec![run.r.into(), run.lambda.into(), run.sim.analysis.replicates.into()];
        row.extend(stationary_cells(&run.sim.analysis));
        row.extend([mf.f[1].into(), mf.f[2].into(), iso[1].into(), iso[2].into()]);
        rows.push(row);
    }
    rows
}

/// Stationary f_1, then f_2, against lambda: one line per radius of `rs`,
/// between the isolated-agent and mean-field limits.
fn radius_figures(rs: &[f64], n: u64, runs: &[RadiusRun]) -> Vec<Drawn> {
    let grid: Vec<f64> = (0..=90).map(|i| i as f64 / 100.0).collect();
    let limit = |label: &str, colour, y: &dyn Fn(f64) -> f64| {
        Series::new(label, colour, grid.iter().map(|&l| (l, y(l), 0.0)).collect()).with_style(Style::Dashed)
    };
    let mut drawn = Vec::new();
    for j in [1usize, 2] {
        let mut series = Vec::new();
        for (i, &r) in rs.iter().enumerate() {
            let pts = runs
                .iter()
                .filter(|run| run.r == r)
                .map(|run| {
                    let a = &run.sim.analysis;
                    (run.lambda, a.stationary.mean[j], a.stationary.sem.as_ref().map_or(0.0, |e| e[j]))
                })
                .collect();
            series.push(Series::new(format!("r_int = {r} cm"), lighten(state_colour(j), shade(i, rs.len())), pts));
        }
        series.push(limit("mean field", (0, 0, 0), &|l| stationary(&symmetric_model(l)).f[j]));
        series.push(limit("isolated agents", (130, 130, 130), &|l| symmetric_model(l).isolated_stationary()[j]));
        drawn.push(Drawn::new(
            format!("5_f{j}_vs_lambda"),
            format!("quenched, N = {n}, symmetric discovery: stationary <f_{j}> against lambda for r_int = {} cm (lighter: larger r_int; bars one standard error), between the isolated-agent (grey) and mean-field (black) limits", super::list(rs)),
            figure(&format!("Quenched <f_{j}> against lambda"), "interdependence lambda", &format!("stationary f_{j}"), series),
        ));
    }
    drawn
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

/// Replicates of section 6's emulated runs (the scenario files' 50 would
/// make the section half of the reproduction's time; standard errors grow
/// by sqrt(50 / 30) = 1.29).
const KILOBOTS_REPLICATES6: u64 = 30;

/// The edits of a section-6 point at `level`: the point's own, and the
/// emulated runs' replicates.
fn edits6(level: &str, mut edits: Vec<(&'static str, toml::Value)>) -> Vec<(&'static str, toml::Value)> {
    if level == "kilobots" {
        edits.push(("replicates", int(KILOBOTS_REPLICATES6)));
    }
    edits
}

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
    let fixed_r = fixed_arena_thresholds(study)?;
    let r_star_35 = t.quenched_r_star(35).ok_or(ReproduceError::NoThreshold(35))?;
    let by_n = runs_over_n(study, &fixed_r)?;
    let by_r = runs_over_r_int(study, r_star_35)?;
    let facts = Facts6::of(&by_n, &by_r);
    let Facts6 { big_r, r_int, n_r } = facts;
    out.csv(
        "6_vs_n",
        &format!("stationary state against N in a fixed arena (R = {big_r} cm, r_int = {r_int} cm), symmetric discovery; eta_over_eta_star = ({r_int} / r*(N))^2 with r*(N) of quenched configurations in the same arena"),
        &point_rows("n", &by_n),
    )?;
    out.csv(
        "6_vs_r_int",
        &format!("stationary state against r_int at N = {n_r} (quenched: network radius; emulated: acceptance distance, IR range {IR_RANGE6} cm), symmetric discovery; eta_over_eta_star = (r_int / r*)^2"),
        &point_rows("r_int", &by_r),
    )?;
    out.figures(&density_figures(facts, &by_n, &by_r))?;
    Ok(by_n
        .into_iter()
        .filter(|p| p.level == "kilobots" && (p.lambda - 0.6).abs() < 1e-9)
        .map(|p| (p.x as u64, p.sim))
        .collect())
}

/// r*(N) of quenched configurations in the fixed arena R = 20 cm.
fn fixed_arena_thresholds(study: Study) -> Result<Vec<(u64, f64)>, ReproduceError> {
    sizes(study)
        .par_iter()
        .map(|&n| {
            let arena = Arena::new(20.0, 3.3)?;
            Ok((n, quenched(study, n, arena)?.threshold.r_star))
        })
        .collect()
}

/// Against N in the fixed arena; the emulated runs at lambda = 0.6 record
/// their detections.
fn runs_over_n(study: Study, fixed_r: &[(u64, f64)]) -> Result<Vec<Point6>, ReproduceError> {
    let mut keys = Vec::new();
    let mut scenarios = Vec::new();
    for (l, &level) in LEVELS6.iter().enumerate() {
        for &lambda in &LAMBDAS6 {
            for &(n, r_star) in fixed_r {
                let edits = edits6(
                    level,
                    vec![("model.lambda", f(lambda)), ("swarm.n", int(n)), ("swarm.initial", study_initial(n))],
                );
                let tag = 6000 + 1000 * l as u64 + 100 * (lambda * 10.0).round() as u64 + n;
                let s = study.scenario(&format!("scenarios/{level}-symmetric.toml"), &edits, tag)?;
                keys.push((level, lambda, n as f64, (interaction_radius(&s) / r_star).powi(2)));
                scenarios.push(s);
            }
        }
    }
    scenarios
        .par_iter()
        .zip(keys.par_iter())
        .map(|(s, &(level, lambda, x, eta_ratio))| {
            let sim = super::simulate(s, level == "kilobots" && (lambda - 0.6).abs() < 1e-9)?;
            Ok(Point6 { level, lambda, x, eta_ratio, sim })
        })
        .collect()
}

/// Against r_int at N = 35: the quenched network radius, the robots'
/// acceptance distance (the IR range beyond every radius, so the channel
/// never cuts one off).
fn runs_over_r_int(study: Study, r_star_35: f64) -> Result<Vec<Point6>, ReproduceError> {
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
                let edits = edits6(level, edits);
                scenarios.push(study.scenario(&format!("scenarios/{level}-symmetric.toml"), &edits, tag)?);
                keys.push((level, lambda, r, (r / r_star_35).powi(2)));
            }
        }
    }
    let sims = simulate_all(&scenarios, false)?;
    Ok(keys
        .into_iter()
        .zip(sims)
        .map(|((level, lambda, x, eta_ratio), sim)| Point6 { level, lambda, x, eta_ratio, sim })
        .collect())
}

/// Numbers the captions of section 6 quote.
#[derive(Debug, Clone, Copy)]
struct Facts6 {
    /// Arena radius and r_int of the quenched runs over N.
    big_r: f64,
    r_int: f64,
    /// Swarm size of the runs over r_int.
    n_r: u64,
}

impl Facts6 {
    fn of(by_n: &[Point6], by_r: &[Point6]) -> Self {
        let q6 = by_n.iter().find(|p| p.level == "quenched").map(|p| &p.sim.scenario);
        let (big_r, r_int) = q6.map_or((f64::NAN, f64::NAN), |s| (s.arena().radius(), s.r_int()));
        let n_r = by_r.first().map_or(0, |p| p.sim.scenario.swarm().n());
        Facts6 { big_r, r_int, n_r }
    }
}

/// A table of section 6 with the swept quantity in column `x_name`.
fn point_rows(x_name: &str, points: &[Point6]) -> Rows {
    let mut rows = Columns::new(&["level", "lambda", x_name, "eta_over_eta_star", "replicates"]).stationary(2).rows();
    for p in points {
        let mut row: Vec<Cell> =
            vec![p.level.into(), p.lambda.into(), p.x.into(), p.eta_ratio.into(), p.sim.analysis.replicates.into()];
        row.extend(stationary_cells(&p.sim.analysis));
        rows.push(row);
    }
    rows
}

/// Stationary f_2 (`what` = "f2") or Q ("q") with its standard error.
fn value(p: &Point6, what: &str) -> (f64, f64) {
    let a = &p.sim.analysis;
    if what == "q" {
        (a.consensus.mean, a.consensus.sem.unwrap_or(0.0))
    } else {
        (a.stationary.mean[2], a.stationary.sem.as_ref().map_or(0.0, |e| e[2]))
    }
}

/// One series per level and lambda, against the swept quantity or, with
/// `use_eta`, against eta / eta*.
fn series_of(points: &[Point6], what: &str, use_eta: bool, style: Style, suffix: &str) -> Vec<Series> {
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
            let colour = lighten(level_colour(level), shade(2 - i, 3));
            out.push(Series::new(format!("{level}, lambda = {lambda}{suffix}"), colour, pts).with_style(style));
        }
    }
    out
}

/// f_2, then Q: against N, against r_int, and both against eta / eta*.
fn density_figures(facts: Facts6, by_n: &[Point6], by_r: &[Point6]) -> Vec<Drawn> {
    let Facts6 { big_r, r_int, n_r } = facts;
    let mut drawn = Vec::new();
    for (what, y_label) in [("f2", "stationary f_2"), ("q", "stationary Q = f_2 - 2 f_1")] {
        drawn.push(Drawn::new(
            format!("6_{what}_vs_n"),
            format!("{y_label} against N in a fixed arena of R = {big_r} cm, quenched (purple, r_int = {r_int} cm) and emulated robots (black), lambda = {} (darker: larger); bars one standard error", super::list(&LAMBDAS6)),
            figure(&format!("{y_label} against N"), &format!("robots N (R = {big_r} cm)"), y_label, series_of(by_n, what, false, Style::LinePoints, "")),
        ));
        drawn.push(Drawn::new(
            format!("6_{what}_vs_r_int"),
            format!(
                "{y_label} against r_int at N = 35, quenched (network radius) and emulated robots (acceptance distance)"
            ),
            figure(
                &format!("{y_label} against r_int"),
                "interaction radius r_int (cm)",
                y_label,
                series_of(by_r, what, false, Style::LinePoints, ""),
            ),
        ));
        let mut s = series_of(by_r, what, true, Style::LinePoints, ", vary r_int");
        s.extend(series_of(by_n, what, true, Style::Points, ", vary N"));
        drawn.push(Drawn::new(
            format!("6_{what}_vs_eta"),
            format!("{y_label} against the coverage eta / eta* (from varying r_int at N = {n_r}: lines; from varying N at R = {big_r} cm: dots); eta* from quenched percolation"),
            figure(&format!("{y_label} against eta / eta*"), "eta / eta*", y_label, s),
        ));
    }
    drawn
}
