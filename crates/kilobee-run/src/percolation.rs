//! Percolation analyses of quenched configurations and their output files.
//!
//! Configuration `c` of seed `s` is placed from `stream::rng(s, c, PLACEMENT)`,
//! exactly like replicate `c` of a quenched run with the same seed, so a run and
//! its network analysis see the same configurations.

use std::io::{self, Write};

use kilobee_model::ParamError;
use kilobee_network::percolation::{Distribution, Percolation, PowerLaw, Source, analyse, fit_power_law};
use kilobee_random::stream;
use kilobee_space::{Arena, PlacementError};
use serde::Serialize;

use crate::output::{OutputDir, Row};

/// Random non-overlapping configurations of `n` discs in `arena`.
#[derive(Debug, Clone)]
pub struct QuenchedSource {
    /// The arena the discs are placed in.
    pub arena: Arena,
    /// Discs per configuration.
    pub n: u64,
    /// Configuration `c` is placed from `(seed, c, PLACEMENT)`, as replicate `c` of a quenched run.
    pub seed: u64,
}

impl Source for QuenchedSource {
    type Error = PlacementError;

    fn n(&self) -> usize {
        self.n as usize
    }

    fn radius(&self) -> f64 {
        self.arena.radius()
    }

    fn edges(&self, index: u64, r_max: f64) -> Result<Vec<(u32, u32, f64)>, PlacementError> {
        let points = self.arena.place(self.n, &mut stream::rng(self.seed, index, stream::PLACEMENT))?;
        Ok(kilobee_network::candidate_edges(&points, r_max))
    }
}

/// Most radii a percolation grid may have.
const MAX_RADII: f64 = 1e6;

/// The radii of a percolation analysis, `r_min, r_min + r_step, ..` up to
/// `r_max`, checked: what `kilobee percolation` and the Python package take.
///
/// # Errors
///
/// A [`ParamError`] on `r_min` unless `0 <= r_min < r_max`, both finite,
/// on `r_step` unless it is finite and positive, on `r_max` when the range
/// holds more than 10^6 steps.
pub fn radii(r_min: f64, r_max: f64, r_step: f64) -> Result<Vec<f64>, ParamError> {
    if !(r_min.is_finite() && r_min >= 0.0 && r_max.is_finite() && r_max > r_min) {
        return Err(ParamError::new("r_min", r_min, format!("[0, r_max = {r_max}), both finite")));
    }
    if !(r_step.is_finite() && r_step > 0.0) {
        return Err(ParamError::new("r_step", r_step, "a finite number > 0"));
    }
    if (r_max - r_min) / r_step > MAX_RADII {
        // The range set the count: name its end, with the step it was set against.
        return Err(ParamError::new(
            "r_max",
            r_max,
            format!(
                "at most {} (10^6 radii of r_step = {r_step} from r_min = {r_min}), or a larger r_step",
                r_min + MAX_RADII * r_step
            ),
        ));
    }
    Ok(kilobee_network::percolation::radius_grid(r_min, r_max, r_step))
}

/// Checks a configuration count.
///
/// # Errors
///
/// A [`ParamError`] on `configs` when it is 0.
pub fn check_configs(configs: u64) -> Result<u64, ParamError> {
    if configs == 0 { Err(ParamError::new("configs", 0, "an integer >= 1")) } else { Ok(configs) }
}

/// Analyses `configs` configurations of `source` with `bootstrap` resamples
/// seeded from `seed` (and the source's N, so sizes of a scaling run differ).
///
/// # Errors
///
/// The source's error for a configuration that cannot be made.
pub fn run<S: Source>(
    source: &S,
    configs: u64,
    radii: &[f64],
    bootstrap: usize,
    seed: u64,
) -> Result<Percolation, S::Error> {
    let mut rng = stream::rng(seed, source.n() as u64, stream::BOOTSTRAP);
    analyse(source, configs, radii, bootstrap, &mut rng)
}

/// `threshold.json` and the JSON printed by `kilobee percolation`.
#[derive(Debug, Clone, Serialize)]
pub struct ThresholdJson {
    /// The threshold r*, cm: where `<S>` peaks.
    pub r_star: f64,
    /// Its uncertainty, cm: the grid and bootstrap errors combined.
    pub r_star_err: f64,
    /// The coverage at the threshold, N r*^2 / R^2.
    pub eta_star: f64,
    /// Half the grid spacing at r*, cm.
    pub grid_err: f64,
    /// Standard deviation of r* over resampled configurations, cm.
    pub bootstrap_err: f64,
    /// Agents per configuration.
    pub n: usize,
    /// Arena radius, cm.
    pub radius: f64,
    /// Configurations analysed.
    pub configs: u64,
}

impl From<&Percolation> for ThresholdJson {
    fn from(p: &Percolation) -> Self {
        let t = &p.threshold;
        ThresholdJson {
            r_star: t.r_star,
            r_star_err: t.r_star_err,
            eta_star: t.eta_star,
            grid_err: t.grid_err,
            bootstrap_err: t.bootstrap_err,
            n: p.n,
            radius: p.radius,
            configs: p.configs,
        }
    }
}

/// Header of the observables table.
pub use kilobee_format::columns::PERCOLATION_HEADER as TABLE_HEADER;

fn table(p: &Percolation) -> String {
    let mut s = format!("{TABLE_HEADER}\n");
    for q in &p.points {
        let values = [
            q.r_int,
            q.eta,
            q.mean_size.mean,
            q.mean_size.se,
            q.largest_fraction.mean,
            q.largest_fraction.se,
            q.mean_degree.mean,
            q.mean_degree.se,
        ];
        Row::new().floats(&values).append_to(&mut s);
    }
    s
}

fn distribution_csv(name: &str, d: &Distribution) -> String {
    let mut s = format!("{name},count,p\n");
    for &(v, c, p) in d {
        Row::new().int(v).int(c).float(p).append_to(&mut s);
    }
    s
}

fn write(out: &mut OutputDir, name: &str, text: &str) -> io::Result<()> {
    let mut w = out.file(name)?;
    w.write_all(text.as_bytes())?;
    w.flush()
}

/// Writes `percolation{suffix}.csv`, `cluster_sizes{suffix}.csv`,
/// `degrees{suffix}.csv` and `threshold{suffix}.json`.
///
/// # Errors
///
/// When a file cannot be written.
pub fn write_analysis(out: &mut OutputDir, p: &Percolation, suffix: &str) -> io::Result<()> {
    write(out, &format!("percolation{suffix}.csv"), &table(p))?;
    write(out, &format!("cluster_sizes{suffix}.csv"), &distribution_csv("s", &p.cluster_sizes))?;
    write(out, &format!("degrees{suffix}.csv"), &distribution_csv("k", &p.degrees))?;
    let json = serde_json::to_string_pretty(&ThresholdJson::from(p)).expect("serialisable") + "\n";
    write(out, &format!("threshold{suffix}.json"), &json)
}

/// Finite-size scaling: `r*^2` against N.
#[derive(Debug, Clone, Serialize)]
pub struct ScalingJson {
    /// Exponent b of `r*^2 = A N^b`.
    pub exponent: f64,
    /// Its standard error from the fit residuals (`null` with two sizes).
    pub exponent_err: Option<f64>,
    /// Prefactor A of `r*^2 = A N^b`, cm^2.
    pub prefactor: f64,
    /// The threshold of each size, in the order given.
    pub points: Vec<ThresholdJson>,
}

/// Fits `r*^2 = A N^b` over the analyses and writes `scaling.csv` and `scaling.json`.
///
/// # Errors
///
/// When a file cannot be written.
///
/// # Panics
///
/// With fewer than two analyses.
pub fn write_scaling(out: &mut OutputDir, analyses: &[Percolation]) -> io::Result<ScalingJson> {
    let fit: PowerLaw =
        fit_power_law(&analyses.iter().map(|p| (p.n as f64, p.threshold.r_star.powi(2))).collect::<Vec<_>>());
    let mut csv = String::from("n,radius,r_star,r_star_err,eta_star\n");
    for p in analyses {
        let t = &p.threshold;
        Row::new().int(p.n).floats(&[p.radius, t.r_star, t.r_star_err, t.eta_star]).append_to(&mut csv);
    }
    write(out, "scaling.csv", &csv)?;
    let json = ScalingJson {
        exponent: fit.exponent,
        exponent_err: fit.exponent_err.is_finite().then_some(fit.exponent_err),
        prefactor: fit.prefactor,
        points: analyses.iter().map(ThresholdJson::from).collect(),
    };
    write(out, "scaling.json", &(serde_json::to_string_pretty(&json).expect("serialisable") + "\n"))?;
    Ok(json)
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobee_network::percolation::radius_grid;

    /// `<S>` of the network of `points` at radius `r`, from scratch: every pair
    /// tested, clusters by a plain union-find (no cell list, no sweep).
    fn mean_size_brute_force(points: &[[f64; 2]], r: f64) -> f64 {
        let n = points.len();
        let mut parent: Vec<usize> = (0..n).collect();
        fn root(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                i = parent[i];
            }
            i
        }
        for i in 0..n {
            for j in i + 1..n {
                if (points[i][0] - points[j][0]).hypot(points[i][1] - points[j][1]) < r {
                    let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                    parent[a] = b;
                }
            }
        }
        let mut size = vec![0usize; n];
        for i in 0..n {
            size[root(&mut parent, i)] += 1;
        }
        let mut sizes: Vec<usize> = size.into_iter().filter(|&s| s > 0).collect();
        sizes.sort_unstable();
        sizes.pop();
        let (s2, s1) = sizes.iter().fold((0.0, 0.0), |(a, b), &s| (a + (s * s) as f64, b + s as f64));
        if s1 == 0.0 { 0.0 } else { s2 / s1 }
    }

    #[test]
    fn study_arena_threshold_matches_a_brute_force_recomputation() {
        // The same 200 configurations (same placement streams), <S> recomputed
        // at every radius of the grid by brute force and averaged: the curve
        // agrees to rounding and its peak is the threshold the one-pass sweep
        // reports.
        let src = QuenchedSource { arena: Arena::new(20.0, 3.3).unwrap(), n: 35, seed: 1 };
        let radii = radius_grid(2.0, 12.0, 0.1);
        let configs = 200;
        let a = run(&src, configs, &radii, 50, 1).unwrap();
        let placed: Vec<Vec<[f64; 2]>> = (0..configs)
            .map(|c| src.arena.place(35, &mut stream::rng(src.seed, c, stream::PLACEMENT)).unwrap())
            .collect();
        let mut best = (f64::NEG_INFINITY, 0.0);
        for (point, &r) in a.points.iter().zip(&radii) {
            let mean = placed.iter().map(|p| mean_size_brute_force(p, r)).sum::<f64>() / configs as f64;
            assert!(
                (point.mean_size.mean - mean).abs() < 1e-9 * mean.max(1.0),
                "r = {r}: {} vs {mean}",
                point.mean_size.mean
            );
            if mean > best.0 + 1e-9 {
                best = (mean, r);
            }
        }
        assert_eq!(a.threshold.r_star, best.1);
    }

    #[test]
    fn study_arena_threshold_is_deterministic_and_plausible() {
        let src = QuenchedSource { arena: Arena::new(20.0, 3.3).unwrap(), n: 35, seed: 1 };
        let radii = radius_grid(2.0, 12.0, 0.1);
        let a = run(&src, 200, &radii, 50, 1).unwrap();
        let b = run(&src, 200, &radii, 50, 1).unwrap();
        assert_eq!(a, b);
        // At n = 0.028 / cm^2 the continuum threshold for point centres is
        // r_c = 2 sqrt(1.128 / (pi n)) = 7.16 cm; 35 discs in a closed arena peak
        // nearby (hard cores and the wall shift it).
        assert!(a.threshold.r_star > 5.0 && a.threshold.r_star < 10.0, "{:?}", a.threshold);
        assert!(a.threshold.r_star_err > 0.0);
    }
}

/// Contact networks recorded in advance (for example from emulated robots):
/// configuration `c` is the `c`-th network.
#[derive(Debug, Clone)]
pub struct Recorded {
    /// Robots per network.
    pub n: usize,
    /// Arena radius, cm (for the coverage eta).
    pub radius: f64,
    /// The networks, one per configuration.
    pub networks: Vec<kilobee_kilobots::contacts::Network>,
}

impl Source for Recorded {
    type Error = std::convert::Infallible;

    fn n(&self) -> usize {
        self.n
    }

    fn radius(&self) -> f64 {
        self.radius
    }

    fn edges(&self, index: u64, r_max: f64) -> Result<Vec<(u32, u32, f64)>, Self::Error> {
        Ok(self.networks[index as usize].iter().copied().filter(|e| e.2 < r_max).collect())
    }
}

/// The time-integrated contact networks of every replicate of a kilobots
/// scenario, one [`Recorded`] source per `delta_t`: configurations are the
/// windows from the transient on of replicate 0, then replicate 1, and so on.
///
/// # Errors
///
/// When a swarm cannot be built.
pub fn kilobot_sources(scenario: &crate::Scenario, delta_t: &[u64]) -> Result<Vec<Recorded>, crate::RunError> {
    use rayon::prelude::*;
    let per_replicate: Vec<Vec<Vec<kilobee_kilobots::contacts::Network>>> = (0..scenario.replicates())
        .into_par_iter()
        .map(|r| crate::kilobots::contact_networks(scenario, r, delta_t))
        .collect::<Result<_, _>>()?;
    Ok((0..delta_t.len())
        .map(|d| Recorded {
            n: scenario.swarm().n() as usize,
            radius: scenario.arena().radius(),
            networks: per_replicate.iter().flat_map(|rep| rep[d].iter().cloned()).collect(),
        })
        .collect())
}
