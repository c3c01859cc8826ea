//! Section 4 (clusters against r_int, quenched and emulated) and the network
//! parts of section 8 (finite-size scaling of the threshold, degrees).

use kilobee_network::percolation::{Percolation, PowerLaw, fit_power_law, radius_grid};
use kilobee_plot::{Series, Style, lighten, state_colour};
use kilobee_random::stream;
use kilobee_space::Arena;
use rayon::prelude::*;

use super::{Cell, Columns, Drawn, Out, ReproduceError, Rows, Study, f, figure, int, level_colour};
use kilobee_run::percolation::{QuenchedSource, kilobot_sources, run};

/// The study's density: 35 robots in R = 20 cm.
pub(crate) fn study_density() -> f64 {
    35.0 / (std::f64::consts::PI * 400.0)
}

/// Integration windows of the emulated contact networks (loops).
const DELTA_T: [u64; 3] = [0, 400, 800];

/// The analyses later sections build on.
#[derive(Debug, Clone, Default)]
pub(crate) struct Thresholds {
    /// Quenched configurations at the study's density, by N.
    pub quenched: Vec<(u64, Percolation)>,
    /// Emulated robots: (N, Delta_t, analysis).
    pub kilobots: Vec<(u64, u64, Percolation)>,
}

impl Thresholds {
    /// r* of quenched configurations of `n` at the study's density.
    pub fn quenched_r_star(&self, n: u64) -> Option<f64> {
        self.quenched.iter().find(|(m, _)| *m == n).map(|(_, p)| p.threshold.r_star)
    }

    /// Every network: the quenched ones, then the emulated ones.
    fn networks(&self) -> Vec<Network<'_>> {
        let quenched = self.quenched.iter().map(|(_, p)| (None, p));
        quenched.chain(self.kilobots.iter().map(|(_, dt, p)| (Some(*dt), p))).collect()
    }
}

pub(crate) fn radii(study: Study) -> Vec<f64> {
    radius_grid(2.0, 12.0, study.pick(0.05, 0.2))
}

/// Quenched percolation of `n` discs at the study's density.
pub(crate) fn quenched(study: Study, n: u64, arena: Arena) -> Result<Percolation, ReproduceError> {
    let seed = stream::point_seed(23, n);
    let src = QuenchedSource { arena, n, seed };
    Ok(run(&src, study.configs(1000), &radii(study), study.pick(200, 20), seed)?)
}

/// The label of a network in figures.
fn network_name(delta_t: Option<u64>) -> String {
    delta_t.map_or("quenched".to_string(), |d| format!("kilobots, dt = {d}"))
}

/// The `network` column of tables (with `delta_t` beside it).
fn network_kind(delta_t: Option<u64>) -> &'static str {
    if delta_t.is_some() { "kilobots" } else { "quenched" }
}

fn dt_colour(i: usize) -> kilobee_plot::Colour {
    lighten(state_colour(3), 0.25 * i as f64)
}

/// `P(s)` averaged over logarithmic bins `[2^(i/2), 2^((i+1)/2))` (per unit
/// of s, at the bins' geometric centres): the tail of single counts becomes
/// readable on a log-log plot. Empty bins are left out.
fn log_binned(sizes: &[(usize, u64, f64)]) -> Vec<(f64, f64)> {
    let edge = |i: usize| 2f64.powf(i as f64 / 2.0);
    let mut out = Vec::new();
    let mut i = 0;
    let mut k = 0;
    while k < sizes.len() {
        let (lo, hi) = (edge(i), edge(i + 1));
        // Whole numbers s with lo <= s < hi.
        let width = (hi.ceil() - lo.ceil()).max(0.0);
        let mut sum = 0.0;
        while k < sizes.len() && (sizes[k].0 as f64) < hi {
            sum += sizes[k].2;
            k += 1;
        }
        if width > 0.0 && sum > 0.0 {
            // A bin of one whole number sits on it, a wider one at its geometric centre.
            let centre = if width == 1.0 { lo.ceil() } else { (lo * hi).sqrt() };
            out.push((centre, sum / width));
        }
        i += 1;
    }
    out
}

/// Section 4.
pub(crate) fn percolation(out: &mut Out, study: Study) -> Result<Thresholds, ReproduceError> {
    let t = percolation_runs(study)?;
    let all = t.networks();
    let (curves, thresholds, sizes) = percolation_rows(&all);
    out.csv("4_percolation", "mean cluster size <S> (largest excluded), S_max/N and <k> against r_int, mean and standard error over configurations (delta_t NaN: quenched)", &curves)?;
    out.csv(
        "4_thresholds",
        "percolation threshold r* (peak of <S>) with its error (grid and bootstrap) and eta* = N r*^2 / R^2",
        &thresholds,
    )?;
    out.csv("4_cluster_sizes", "cluster-size distribution P(s) at each network's threshold", &sizes)?;
    for n in SIZES4 {
        let of_n: Vec<Network> = all.iter().filter(|(_, p)| p.n as u64 == n).copied().collect();
        out.figures(&percolation_figures(n, &of_n))?;
    }
    Ok(t)
}

/// Swarm sizes of section 4.
const SIZES4: [u64; 2] = [35, 492];

/// A network analysed: `None` for quenched configurations, else the
/// emulated robots' integration window Delta_t.
type Network<'a> = (Option<u64>, &'a Percolation);

/// Quenched configurations and emulated robots' contact networks at the
/// study's density, N = 35 and 492.
fn percolation_runs(study: Study) -> Result<Thresholds, ReproduceError> {
    let quenched_runs: Vec<(u64, Percolation)> = SIZES4
        .par_iter()
        .map(|&n| {
            let arena = Arena::with_density(n, study_density(), 3.3)?;
            Ok((n, quenched(study, n, arena)?))
        })
        .collect::<Result<_, ReproduceError>>()?;
    let mut kilobots = Vec::new();
    for (i, &n) in SIZES4.iter().enumerate() {
        let radius = (n as f64 / (std::f64::consts::PI * study_density())).sqrt();
        let mut edits = vec![
            ("swarm.n", int(n)),
            ("swarm.initial", toml::Value::Array(vec![int(n), int(0), int(0)])),
            ("arena.radius", f(radius)),
        ];
        if n > 35 {
            edits.push(("replicates", int(3)));
        }
        let scenario = study.scenario("scenarios/walk.toml", &edits, 4000 + i as u64)?;
        let sources = kilobot_sources(&scenario, &DELTA_T)?;
        let analyses: Vec<(u64, u64, Percolation)> = DELTA_T
            .par_iter()
            .zip(sources.par_iter())
            .map(|(&dt, src)| {
                let Ok(p) = run(src, src.networks.len() as u64, &radii(study), study.pick(200, 20), scenario.seed());
                Ok((n, dt, p))
            })
            .collect::<Result<_, ReproduceError>>()?;
        kilobots.extend(analyses);
    }
    Ok(Thresholds { quenched: quenched_runs, kilobots })
}

/// The columns that name a network in tables.
const NETWORK: [&str; 3] = ["network", "n", "delta_t"];

/// The cells of [`NETWORK`] (`delta_t` NaN for quenched configurations).
fn network_cells((dt, p): Network) -> Vec<Cell> {
    vec![network_kind(dt).into(), p.n.into(), dt.map_or(f64::NAN, |d| d as f64).into()]
}

/// Appends `p`'s rows after the cells `key` naming its network: one to
/// `curves` per radius (`r, eta`, then `<S>`, `S_max / N` and `<k>` with
/// their standard errors), one to `thresholds` (`configs, r*, its error,
/// eta*`).
pub(crate) fn push_percolation(curves: &mut Rows, thresholds: &mut Rows, key: &[Cell], p: &Percolation) {
    for q in &p.points {
        let mut row = key.to_vec();
        row.extend([q.r_int.into(), q.eta.into(), q.mean_size.mean.into(), q.mean_size.se.into()]);
        row.extend([q.largest_fraction.mean.into(), q.largest_fraction.se.into()]);
        row.extend([q.mean_degree.mean.into(), q.mean_degree.se.into()]);
        curves.push(row);
    }
    let t = &p.threshold;
    let mut row = key.to_vec();
    row.extend([p.configs.into(), t.r_star.into(), t.r_star_err.into(), t.eta_star.into()]);
    thresholds.push(row);
}

/// The curves against r_int, the thresholds and the cluster sizes of every network.
fn percolation_rows(all: &[Network]) -> (Rows, Rows, Rows) {
    let curves = Columns::new(&NETWORK).then(&["r_int", "eta", "mean_size", "mean_size_se"]);
    let curves = curves.then(&["largest_fraction", "largest_fraction_se", "mean_degree", "mean_degree_se"]);
    let mut curves = curves.rows();
    let mut thresholds = Columns::new(&NETWORK).then(&["configs", "r_star", "r_star_err", "eta_star"]).rows();
    let mut sizes = Columns::new(&NETWORK).then(&["s", "count", "p"]).rows();
    for &network in all {
        let p = network.1;
        push_percolation(&mut curves, &mut thresholds, &network_cells(network), p);
        for &(s, c, prob) in &p.cluster_sizes {
            let mut row = network_cells(network);
            row.extend([s.into(), c.into(), prob.into()]);
            sizes.push(row);
        }
    }
    (curves, thresholds, sizes)
}

/// The colour of a network: quenched purple, emulated in shades by Delta_t.
fn network_colour(dt: Option<u64>) -> kilobee_plot::Colour {
    match dt {
        None => level_colour("quenched"),
        Some(d) => dt_colour(DELTA_T.iter().position(|&x| x == d).unwrap_or(0)),
    }
}

/// `y(point)` with its error against r_int, drawn as a line.
fn against_r_int(
    label: String,
    (dt, p): Network,
    y: impl Fn(&kilobee_network::percolation::Point) -> (f64, f64),
) -> Series {
    let pts = p
        .points
        .iter()
        .map(|q| {
            let (v, e) = y(q);
            (q.r_int, v, e)
        })
        .collect();
    Series::new(label, network_colour(dt), pts).with_style(Style::Line)
}

/// `<S>`, `S_max / N` and `P(s)` at the threshold of the networks of `n` robots.
fn percolation_figures(n: u64, of_n: &[Network]) -> Vec<Drawn> {
    let mut s_series = Vec::new();
    let mut m_series = Vec::new();
    let mut p_series = Vec::new();
    for &(dt, p) in of_n {
        let label =
            format!("{} (r* = {:.2} +- {:.2} cm)", network_name(dt), p.threshold.r_star, p.threshold.r_star_err);
        s_series.push(against_r_int(label, (dt, p), |q| (q.mean_size.mean, q.mean_size.se)));
        m_series.push(against_r_int(network_name(dt), (dt, p), |q| (q.largest_fraction.mean, q.largest_fraction.se)));
        let pts = log_binned(&p.cluster_sizes).into_iter().map(|(s, prob)| (s.log10(), prob.log10(), 0.0)).collect();
        p_series.push(Series::new(network_name(dt), network_colour(dt), pts).with_style(Style::Points));
    }
    // The continuum law P(s) ~ s^(-187/91), through the quenched P(1).
    if let Some(&(_, p)) = of_n.iter().find(|(dt, _)| dt.is_none()) {
        let p1 = p.cluster_sizes.iter().find(|c| c.0 == 1).map_or(1.0, |c| c.2);
        let s_max = p.cluster_sizes.iter().map(|c| c.0).max().unwrap_or(1).max(2) as f64;
        let law = (0..=20)
            .map(|i| {
                let ls = s_max.log10() * i as f64 / 20.0;
                (ls, p1.log10() - 187.0 / 91.0 * ls, 0.0)
            })
            .collect();
        p_series.push(Series::new("s^(-187/91)", (0, 0, 0), law).with_style(Style::Dashed));
    }
    let r = (n as f64 / (std::f64::consts::PI * study_density())).sqrt();
    vec![
        Drawn::new(
            format!("4_mean_size_n{n}"),
            format!(
                "N = {n} in R = {r:.1} cm (n = {:.3} per cm^2): mean cluster size <S> against r_int, quenched and emulated robots integrated over delta_t = {} loops; bars one standard error; the peak is r*",
                study_density(),
                super::list(&DELTA_T)
            ),
            figure(
                &format!("Mean cluster size, N = {n}"),
                "interaction radius r_int (cm)",
                "<S> (largest cluster excluded)",
                s_series,
            ),
        ),
        Drawn::new(
            format!("4_largest_n{n}"),
            format!("N = {n}: largest cluster S_max / N against r_int for the same networks"),
            figure(&format!("Largest cluster, N = {n}"), "interaction radius r_int (cm)", "S_max / N", m_series),
        ),
        Drawn::new(
            format!("4_cluster_sizes_n{n}"),
            format!(
                "N = {n}: cluster-size distribution P(s) at each threshold (log-log, averaged over bins of width 2^(1/2); raw counts in the CSV) against the 2D percolation law s^(-187/91) (dashed)"
            ),
            figure(&format!("Cluster sizes at r*, N = {n}"), "log10 cluster size s", "log10 P(s)", p_series),
        ),
    ]
}

/// Section 8: finite-size scaling of the quenched threshold and degrees.
pub(crate) fn scaling_and_degrees(out: &mut Out, study: Study, t: &Thresholds) -> Result<(), ReproduceError> {
    finite_size_scaling(out, study, t)?;
    degrees(out, t)?;
    mean_degree(out, study, t)
}

/// Finite-size scaling of the quenched threshold r*^2 ~ N^b.
fn finite_size_scaling(out: &mut Out, study: Study, t: &Thresholds) -> Result<(), ReproduceError> {
    let analyses = scaling_runs(study, t)?;
    let fit = fit_power_law(&analyses.iter().map(|(n, p)| (*n as f64, p.threshold.r_star.powi(2))).collect::<Vec<_>>());
    let mut rows = Rows::new(&["n", "radius", "r_star", "r_star_err", "eta_star"]);
    for (n, p) in &analyses {
        let th = &p.threshold;
        rows.push(vec![(*n).into(), p.radius.into(), th.r_star.into(), th.r_star_err.into(), th.eta_star.into()]);
    }
    out.csv(
        "8_scaling",
        &format!(
            "quenched threshold r* against N at n = {:.3} per cm^2; fit r*^2 ~ N^b with b = {:.3} +- {:.3}",
            study_density(),
            fit.exponent,
            fit.exponent_err
        ),
        &rows,
    )?;
    out.figure(
        "8_scaling",
        &format!("finite-size scaling of the quenched threshold: log r*^2 against log N (bars one standard error), fit r*^2 ~ N^{:.3} (+- {:.3})", fit.exponent, fit.exponent_err),
        &scaling_figure(&analyses, &fit),
    )
}

/// Quenched percolation at the study's density for N = 35 to 492, by N
/// (those of section 4 reused).
fn scaling_runs(study: Study, t: &Thresholds) -> Result<Vec<(u64, Percolation)>, ReproduceError> {
    let sizes = [35u64, 70, 140, 280, 492];
    let mut analyses: Vec<(u64, Percolation)> = sizes
        .par_iter()
        .filter(|n| t.quenched.iter().all(|(m, _)| m != *n))
        .map(|&n| {
            let arena = Arena::with_density(n, study_density(), 3.3)?;
            Ok((n, quenched(study, n, arena)?))
        })
        .collect::<Result<_, ReproduceError>>()?;
    analyses.extend(t.quenched.iter().cloned());
    analyses.sort_by_key(|(n, _)| *n);
    Ok(analyses)
}

fn scaling_figure(analyses: &[(u64, Percolation)], fit: &PowerLaw) -> kilobee_plot::Figure {
    let ln10 = std::f64::consts::LN_10;
    let pts: Vec<(f64, f64, f64)> = analyses
        .iter()
        .map(|(n, p)| {
            let th = &p.threshold;
            ((*n as f64).log10(), (th.r_star * th.r_star).log10(), 2.0 * th.r_star_err / (th.r_star * ln10))
        })
        .collect();
    let line = pts.iter().map(|&(x, _, _)| (x, fit.prefactor.log10() + fit.exponent * x, 0.0)).collect();
    figure(
        "Finite-size scaling of r*",
        "log10 N",
        "log10 r*^2 (cm^2)",
        vec![
            Series::new("quenched", level_colour("quenched"), pts).with_style(Style::Points),
            Series::new(format!("fit, exponent {:.3}", fit.exponent), (0, 0, 0), line).with_style(Style::Line),
        ],
    )
}

/// Degree distributions of quenched configurations at their threshold.
fn degrees(out: &mut Out, t: &Thresholds) -> Result<(), ReproduceError> {
    let mut rows = Rows::new(&["n", "k", "count", "p"]);
    let mut series = Vec::new();
    for (i, (n, p)) in t.quenched.iter().enumerate() {
        for &(k, c, prob) in &p.degrees {
            rows.push(vec![(*n).into(), k.into(), c.into(), prob.into()]);
        }
        let pts = p.degrees.iter().map(|&(k, _, prob)| (k as f64, prob, 0.0)).collect();
        series.push(Series::new(
            format!("N = {n}, r* = {:.2} cm", p.threshold.r_star),
            lighten(level_colour("quenched"), 0.4 * i as f64),
            pts,
        ));
    }
    out.csv("8_degrees", "degree distribution P(k) of quenched configurations at the threshold r*", &rows)?;
    out.figure(
        "8_degrees",
        "degree distribution P(k) of quenched configurations at their threshold r*, N = 35 and N = 492",
        &figure("Degrees at the threshold", "degree k", "P(k)", series),
    )
}

/// Mean degree against r_int at N = 35, against the bulk estimate n pi r^2.
fn mean_degree(out: &mut Out, study: Study, t: &Thresholds) -> Result<(), ReproduceError> {
    let of35: Vec<Network> = t.networks().into_iter().filter(|(_, p)| p.n == 35).collect();
    let density = study_density();
    let mut rows = Columns::new(&NETWORK).then(&["r_int", "mean_degree", "mean_degree_se", "bulk_estimate"]).rows();
    for &network in &of35 {
        for q in &network.1.points {
            let mut row = network_cells(network);
            let bulk = density * std::f64::consts::PI * q.r_int * q.r_int;
            row.extend([q.r_int.into(), q.mean_degree.mean.into(), q.mean_degree.se.into(), bulk.into()]);
            rows.push(row);
        }
    }
    let mut series: Vec<Series> = of35
        .iter()
        .map(|&(dt, p)| against_r_int(network_name(dt), (dt, p), |q| (q.mean_degree.mean, q.mean_degree.se)))
        .collect();
    let bulk = radii(study).iter().map(|&r| (r, density * std::f64::consts::PI * r * r, 0.0)).collect();
    series.push(Series::new("n pi r_int^2 (no wall, no hard core)", (0, 0, 0), bulk).with_style(Style::Dashed));
    out.csv(
        "8_mean_degree",
        "mean degree <k> against r_int for N = 35 (quenched and emulated), with the bulk estimate n pi r^2",
        &rows,
    )?;
    out.figure(
        "8_mean_degree",
        "N = 35: mean degree <k> against r_int, quenched and emulated contact networks; dashed the bulk estimate n pi r_int^2 (the wall lowers <k>, time integration raises it)",
        &figure("Mean degree, N = 35", "interaction radius r_int (cm)", "<k>", series),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_bins_average_per_unit_size() {
        // P(s) = 1/11 for s = 1..11, which fills the bins up to 2^(7/2) = 11.3 exactly.
        let sizes: Vec<(usize, u64, f64)> = (1..=11).map(|s| (s, 1, 1.0 / 11.0)).collect();
        let bins = log_binned(&sizes);
        assert!(bins.iter().all(|&(_, p)| (p - 1.0 / 11.0).abs() < 1e-12), "{bins:?}");
        // [1.41, 2) holds no whole number and is skipped; centres increase.
        assert_eq!(bins.len(), 6);
        assert!(bins.windows(2).all(|w| w[0].0 < w[1].0));
        // A lone count in a wide bin is spread over its width: s = 9 alone in [8, 11.3).
        let lone = log_binned(&[(9, 1, 1.0)]);
        assert_eq!(lone.len(), 1);
        assert!((lone[0].1 - 0.25).abs() < 1e-12, "{lone:?}");
    }
}
