//! Section 3 (stationary state against lambda at every level) and the JSD
//! and outcome parts of section 8, from one set of runs that section 1 also
//! reads.

use kilobee_analysis::{Histogram, bootstrap, jensen_shannon, percentile};
use kilobee_meanfield::stationary::stationary;
use kilobee_model::Outcome;
use kilobee_plot::{Series, Style, lighten, state_colour};
use kilobee_random::stream;

use super::{
    Columns, DISCOVERY, Drawn, Out, ReproduceError, Rows, Sim, Study, discovery_edits, f, figure, level_colour,
    simulate_all, stationary_cells,
};

/// The levels compared, with their shipped files.
pub(crate) const LEVELS: [&str; 3] = ["kilobots", "well-mixed", "quenched"];

/// One run of the comparison.
pub(crate) struct LevelRun {
    pub discovery: &'static str,
    pub level: &'static str,
    pub lambda: f64,
    pub sim: Sim,
}

pub(crate) struct LevelRuns {
    pub runs: Vec<LevelRun>,
}

impl LevelRuns {
    pub fn select<'a>(&'a self, discovery: &'a str, level: &'a str) -> impl Iterator<Item = &'a LevelRun> + 'a {
        self.runs.iter().filter(move |r| r.discovery == discovery && r.level == level)
    }
}

/// Lambda values of the comparison: 0, 0.1, .., 0.9 (quick: 0, 0.3, 0.6, 0.9).
pub(crate) fn lambdas(study: Study) -> Vec<f64> {
    let step = study.pick(1, 3);
    (0..10).step_by(step).map(|i| i as f64 / 10.0).collect()
}

/// Runs both discovery scenarios at the three levels over lambda.
pub(crate) fn run_levels(study: Study) -> Result<LevelRuns, ReproduceError> {
    let mut keys = Vec::new();
    let mut scenarios = Vec::new();
    for (d, &discovery) in DISCOVERY.iter().enumerate() {
        for (l, &level) in LEVELS.iter().enumerate() {
            for &lambda in &lambdas(study) {
                let mut edits = discovery_edits(discovery);
                edits.push(("model.lambda", f(lambda)));
                let file = format!("scenarios/{level}-{discovery}.toml");
                let tag = 3000 + 100 * (3 * d + l) as u64 + (lambda * 10.0).round() as u64;
                scenarios.push(study.scenario(&file, &edits, tag)?);
                keys.push((discovery, level, lambda));
            }
        }
    }
    let sims = simulate_all(&scenarios, false)?;
    let runs = keys
        .into_iter()
        .zip(sims)
        .map(|((discovery, level, lambda), sim)| LevelRun { discovery, level, lambda, sim })
        .collect();
    Ok(LevelRuns { runs })
}

fn mean_field(discovery: &str, lambda: f64) -> kilobee_meanfield::stationary::Stationary {
    stationary(&super::study_model(discovery, lambda, kilobee_model::Dance::Fixed))
}

/// Section 3: `3_levels_vs_lambda.csv` and its figures.
pub(crate) fn levels_vs_lambda(out: &mut Out, runs: &LevelRuns) -> Result<(), ReproduceError> {
    out.csv(
        "3_levels_vs_lambda",
        "stationary mean, standard deviation (over stationary windows) and standard error (over replicates) of f_0, f_1, f_2 and Q per level and lambda, with the mean field",
        &level_rows(runs),
    )?;
    out.figures(&level_figures(runs))
}

fn level_rows(runs: &LevelRuns) -> Rows {
    let columns = Columns::new(&["discovery", "level", "lambda", "replicates", "samples"]).stationary(2);
    let mut rows = columns.fractions("mean_field_", 1..=2).then(&["mean_field_q"]).rows();
    for r in &runs.runs {
        let a = &r.sim.analysis;
        let mf = mean_field(r.discovery, r.lambda);
        let mut row = vec![r.discovery.into(), r.level.into(), r.lambda.into(), a.replicates.into(), a.samples.into()];
        row.extend(stationary_cells(a));
        row.extend([mf.f[1].into(), mf.f[2].into(), mf.consensus.into()]);
        rows.push(row);
    }
    rows
}

/// Per discovery: stationary f_1 and f_2, then Q, against lambda at each level.
fn level_figures(runs: &LevelRuns) -> Vec<Drawn> {
    let mut drawn = Vec::new();
    for discovery in DISCOVERY {
        let mut fs = Vec::new();
        let mut qs = Vec::new();
        for (l, level) in LEVELS.iter().enumerate() {
            let pts = |j: usize| -> Vec<(f64, f64, f64)> {
                runs.select(discovery, level)
                    .map(|r| {
                        let a = &r.sim.analysis;
                        // Levels side by side so their bars do not hide each other.
                        let x = r.lambda + 0.008 * (l as f64 - 1.0);
                        if j == 3 {
                            (x, a.consensus.mean, a.consensus.std)
                        } else {
                            (x, a.stationary.mean[j], a.stationary.std[j])
                        }
                    })
                    .collect()
            };
            for j in [1, 2] {
                fs.push(Series::new(format!("f_{j}, {level}"), lighten(state_colour(j), 0.3 * l as f64), pts(j)));
            }
            qs.push(Series::new(format!("Q, {level}"), level_colour(level), pts(3)));
        }
        let grid: Vec<f64> = (0..=90).map(|i| i as f64 / 100.0).collect();
        for j in [1, 2] {
            let line = grid.iter().map(|&l| (l, mean_field(discovery, l).f[j], 0.0)).collect();
            fs.push(Series::new(format!("f_{j}, mean field"), state_colour(j), line).with_style(Style::Dashed));
        }
        let q_line = grid.iter().map(|&l| (l, mean_field(discovery, l).consensus, 0.0)).collect();
        qs.push(Series::new("Q, mean field", level_colour("mean-field"), q_line).with_style(Style::Dashed));
        let quenched = runs.select(discovery, "quenched").next().map(|r| &r.sim.scenario);
        let (r_int, n) = quenched.map_or((f64::NAN, 0), |s| (s.r_int(), s.swarm().n()));
        drawn.push(Drawn::new(
            format!("3_f_vs_lambda_{discovery}"),
            format!("{discovery} discovery: stationary <f_1> (green) and <f_2> (blue) against lambda for emulated robots, well-mixed and quenched (r_int = {r_int} cm) swarms of {n}, bars one standard deviation; dashed: mean field"),
            figure(&format!("Stationary fractions, {discovery} discovery"), "interdependence lambda", "stationary fraction of robots", fs),
        ));
        drawn.push(Drawn::new(
            format!("3_q_vs_lambda_{discovery}"),
            format!("{discovery} discovery: stationary consensus <Q> = <f_2 - 2 f_1> against lambda at each level, bars one standard deviation; dashed: mean field (Q > 0 is strong consensus)"),
            figure(&format!("Consensus, {discovery} discovery"), "interdependence lambda", "consensus Q = f_2 - 2 f_1", qs),
        ));
    }
    drawn
}

/// Stationary histograms of f_1 and f_2 per replicate (swarm binning).
fn replicate_histograms(sim: &Sim, n: u64, transient: usize) -> Vec<[Histogram; 2]> {
    sim.series
        .replicates
        .iter()
        .map(|rep| {
            let mut h = [Histogram::swarm(n), Histogram::swarm(n)];
            for f in rep.iter().skip(transient) {
                h[0].add(f[1]);
                h[1].add(f[2]);
            }
            h
        })
        .collect()
}

fn pooled(hists: &[[Histogram; 2]], pick: &[usize], n: u64) -> [Histogram; 2] {
    let mut h = [Histogram::swarm(n), Histogram::swarm(n)];
    for &i in pick {
        h[0].merge(&hists[i][0]);
        h[1].merge(&hists[i][1]);
    }
    h
}

/// JSD of the pooled histograms with a 95% bootstrap interval over replicates.
fn jsd_with_interval(sim: &Sim, n: u64, transient: usize, seed: u64) -> (f64, f64, f64) {
    let hists = replicate_histograms(sim, n, transient);
    let all: Vec<usize> = (0..hists.len()).collect();
    let [p, q] = pooled(&hists, &all, n);
    let jsd = jensen_shannon(&p, &q);
    if hists.len() < 2 {
        return (jsd, f64::NAN, f64::NAN);
    }
    let mut rng = stream::rng(seed, 0, stream::BOOTSTRAP);
    let boot = bootstrap(hists.len(), 200, &mut rng, |pick| {
        let [p, q] = pooled(&hists, pick, n);
        jensen_shannon(&p, &q)
    });
    (jsd, percentile(&boot, 0.025), percentile(&boot, 0.975))
}

/// Section 8: JSD between P(f_1) and P(f_2), and outcome frequencies, against lambda.
pub(crate) fn divergence_and_outcomes(out: &mut Out, runs: &LevelRuns) -> Result<(), ReproduceError> {
    let divergences = divergences(runs);
    out.csv(
        "8_jsd_vs_lambda",
        "Jensen-Shannon divergence (nats) between the stationary P(f_1) and P(f_2) (bins k/35), with a 95% bootstrap interval over replicates",
        &divergence_rows(&divergences),
    )?;
    out.figures(&divergence_figures(&divergences))?;
    out.csv(
        "8_outcomes_vs_lambda",
        "frequency of each outcome class over stationary windows per level and lambda",
        &outcome_rows(runs),
    )?;
    out.figures(&outcome_figures(runs))
}

/// The JSD of one run with its 95% bootstrap interval.
struct Divergence<'a> {
    run: &'a LevelRun,
    jsd: f64,
    low: f64,
    high: f64,
}

/// Every run's divergence, by discovery, level and lambda.
fn divergences(runs: &LevelRuns) -> Vec<Divergence<'_>> {
    let mut v = Vec::new();
    for discovery in DISCOVERY {
        for level in LEVELS {
            for (i, run) in runs.select(discovery, level).enumerate() {
                let n = run.sim.series.n.unwrap_or(35);
                let (jsd, low, high) = jsd_with_interval(&run.sim, n, run.sim.analysis.transient, 8000 + i as u64);
                v.push(Divergence { run, jsd, low, high });
            }
        }
    }
    v
}

fn divergence_rows(divergences: &[Divergence]) -> Rows {
    let mut rows = Rows::new(&["discovery", "level", "lambda", "jsd", "jsd_low", "jsd_high"]);
    for d in divergences {
        let r = d.run;
        rows.push(vec![r.discovery.into(), r.level.into(), r.lambda.into(), d.jsd.into(), d.low.into(), d.high.into()]);
    }
    rows
}

fn divergence_figures(divergences: &[Divergence]) -> Vec<Drawn> {
    let mut drawn = Vec::new();
    for discovery in DISCOVERY {
        let mut s = Vec::new();
        for level in LEVELS {
            let of = divergences.iter().filter(|d| d.run.discovery == discovery && d.run.level == level);
            // Symmetric bar: half the interval's width.
            let pts = of.map(|d| (d.run.lambda, d.jsd, if d.high.is_finite() { 0.5 * (d.high - d.low) } else { 0.0 }));
            s.push(Series::new(level, level_colour(level), pts.collect()));
        }
        drawn.push(Drawn::new(
            format!("8_jsd_vs_lambda_{discovery}"),
            format!("{discovery} discovery: JSD between P(f_1) and P(f_2) against lambda per level (ln 2 = disjoint), bars half the 95% bootstrap interval"),
            figure(&format!("Divergence of P(f_1) and P(f_2), {discovery}"), "interdependence lambda", "JSD (nats)", s),
        ));
    }
    drawn
}

/// How often a run's stationary windows fall in outcome class `name`.
fn frequency(r: &LevelRun, name: &str) -> f64 {
    r.sim.analysis.outcomes.get(name).copied().unwrap_or(0.0)
}

fn outcome_rows(runs: &LevelRuns) -> Rows {
    let outcomes = Outcome::all(2);
    let mut rows = Rows::new(&["discovery", "level", "lambda", "outcome", "frequency"]);
    for r in &runs.runs {
        for o in &outcomes {
            let (name, freq) = (o.to_string(), frequency(r, &o.to_string()));
            rows.push(vec![r.discovery.into(), r.level.into(), r.lambda.into(), name.into(), freq.into()]);
        }
    }
    rows
}

fn outcome_figures(runs: &LevelRuns) -> Vec<Drawn> {
    let (s2, s1) = (Outcome::Strong(2).to_string(), Outcome::Strong(1).to_string());
    let mut drawn = Vec::new();
    for discovery in DISCOVERY {
        let mut s = Vec::new();
        for level in LEVELS {
            let pts = |name: &str| -> Vec<(f64, f64, f64)> {
                runs.select(discovery, level).map(|r| (r.lambda, frequency(r, name), 0.0)).collect()
            };
            s.push(Series::new(format!("strong for site 2, {level}"), level_colour(level), pts(&s2)));
            s.push(
                Series::new(format!("strong for site 1, {level}"), level_colour(level), pts(&s1))
                    .with_style(Style::Dashed),
            );
        }
        drawn.push(Drawn::new(
            format!("8_outcomes_vs_lambda_{discovery}"),
            format!("{discovery} discovery: how often the stationary swarm shows a strong consensus for the better site 2 (solid) or the worse site 1 (dashed), per level; all classes in the CSV"),
            figure(&format!("Outcomes, {discovery} discovery"), "interdependence lambda", "frequency over stationary windows", s),
        ));
    }
    drawn
}
