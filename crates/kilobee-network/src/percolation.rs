//! Percolation of proximity networks averaged over many configurations: the
//! observables against `r_int`, the threshold `r*` where the averaged `<S>`
//! peaks, and the cluster-size and degree distributions there.
//!
//! Configurations come from a [`Source`], so quenched positions, snapshots or
//! time-integrated contact networks of emulated robots all go through the same
//! analysis.

use kilobee_model::stats::Moments;
use rand::Rng;
use rayon::prelude::*;

use crate::{Growing, sweep};

/// Where configurations come from: weighted edge lists (edge present at radius
/// r when its length is below r).
pub trait Source: Sync {
    /// Why a configuration could not be made.
    type Error: std::error::Error + Send;

    /// Nodes per configuration.
    fn n(&self) -> usize;

    /// System radius R used for the coverage `eta = N r^2 / R^2`.
    fn radius(&self) -> f64;

    /// Every edge of configuration `index` shorter than `r_max`, with its length.
    ///
    /// # Errors
    ///
    /// When the configuration cannot be made (for example, too dense to place).
    fn edges(&self, index: u64, r_max: f64) -> Result<Vec<(u32, u32, f64)>, Self::Error>;
}

/// Mean and standard error over configurations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Mean over configurations.
    pub mean: f64,
    /// Standard error of the mean (0 with a single configuration).
    pub se: f64,
}

fn estimate(values: impl Iterator<Item = f64>) -> Estimate {
    let m = Moments::of(values);
    Estimate { mean: m.mean, se: m.sem().unwrap_or(0.0) }
}

/// Averaged observables at one radius.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Interaction radius `r_int` (the source's length unit, cm for arenas).
    pub r_int: f64,
    /// `eta = N r_int^2 / R^2`.
    pub eta: f64,
    /// Mean cluster size excluding the largest cluster, `<S>`.
    pub mean_size: Estimate,
    /// `S_max / N`.
    pub largest_fraction: Estimate,
    /// Mean degree `<k>`.
    pub mean_degree: Estimate,
}

/// The percolation threshold: where the configuration-averaged `<S>` peaks.
#[derive(Debug, Clone, PartialEq)]
pub struct Threshold {
    /// `r*`: the radius of the grid where the averaged `<S>` is largest (the
    /// first on ties).
    pub r_star: f64,
    /// Combined uncertainty `sqrt(grid^2 + bootstrap^2)`.
    pub r_star_err: f64,
    /// Half the grid spacing at the peak.
    pub grid_err: f64,
    /// Standard deviation of the peak over bootstrap resamples of configurations.
    pub bootstrap_err: f64,
    /// `eta* = N r*^2 / R^2`.
    pub eta_star: f64,
}

/// A distribution as counts per value: `(value, count, probability)`.
pub type Distribution = Vec<(usize, u64, f64)>;

/// The whole analysis of one source.
#[derive(Debug, Clone, PartialEq)]
pub struct Percolation {
    /// Nodes per configuration `N`.
    pub n: usize,
    /// System radius `R` of the source.
    pub radius: f64,
    /// Number of configurations averaged.
    pub configs: u64,
    /// The averaged observables at each radius of the grid, ascending.
    pub points: Vec<Point>,
    /// Where `<S>` peaks, with its uncertainties.
    pub threshold: Threshold,
    /// Cluster-size distribution `P(s) = n(s) / n_total` at `r*`, over all configurations.
    pub cluster_sizes: Distribution,
    /// Degree distribution `P(k)` at `r*`, over all nodes of all configurations.
    pub degrees: Distribution,
}

/// Index of the largest value (the first on ties).
fn argmax(values: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in values.iter().enumerate() {
        if v > values[best] {
            best = i;
        }
    }
    best
}

fn distribution(counts: &[u64]) -> Distribution {
    let total: u64 = counts.iter().sum();
    counts.iter().enumerate().filter(|&(_, &c)| c > 0).map(|(v, &c)| (v, c, c as f64 / total.max(1) as f64)).collect()
}

/// Runs `configs` configurations of `source` over the ascending `radii`, with
/// `bootstrap` resamples (drawn from `rng`) for the threshold's uncertainty.
/// Configurations run in parallel and are combined in index order, so the result
/// does not depend on the thread count.
///
/// # Errors
///
/// The first configuration error of the source.
///
/// # Panics
///
/// When `radii` is empty or not ascending, or `configs` is 0.
///
/// # Complexity
///
/// Per configuration O(E log E + radii) for the sweep and O(N + E) for the
/// distributions; memory O(configs x radii + N + E).
pub fn analyse<S: Source, R: Rng + ?Sized>(
    source: &S,
    configs: u64,
    radii: &[f64],
    bootstrap: usize,
    rng: &mut R,
) -> Result<Percolation, S::Error> {
    assert!(!radii.is_empty() && configs > 0);
    let r_max = *radii.last().expect("non-empty");
    let n = source.n();
    let per_config: Vec<Vec<crate::Clusters>> = (0..configs)
        .into_par_iter()
        .map(|c| Ok(sweep(n, &source.edges(c, r_max)?, radii)))
        .collect::<Result<_, S::Error>>()?;
    let r2 = source.radius().powi(2);
    // eta = N r^2 / R^2, in this order of operations (values are pinned).
    let eta = |r: f64| n as f64 * r * r / r2;
    let points = averages(&per_config, radii, eta);
    let threshold = threshold(&per_config, &points, radii, bootstrap, rng, eta);
    let (sizes, degrees) = distributions_at(source, configs, r_max, threshold.r_star)?;
    Ok(Percolation {
        n,
        radius: source.radius(),
        configs,
        points,
        threshold,
        cluster_sizes: distribution(&sizes),
        degrees: distribution(&degrees),
    })
}

/// The averages over configurations at each radius.
fn averages(per_config: &[Vec<crate::Clusters>], radii: &[f64], eta: impl Fn(f64) -> f64) -> Vec<Point> {
    radii
        .iter()
        .enumerate()
        .map(|(i, &r)| Point {
            r_int: r,
            eta: eta(r),
            mean_size: estimate(per_config.iter().map(|c| c[i].mean_size())),
            largest_fraction: estimate(per_config.iter().map(|c| c[i].largest_fraction())),
            mean_degree: estimate(per_config.iter().map(|c| c[i].mean_degree())),
        })
        .collect()
}

/// r* where <S> peaks, with its grid and bootstrap uncertainties.
fn threshold<R: Rng + ?Sized>(
    per_config: &[Vec<crate::Clusters>],
    points: &[Point],
    radii: &[f64],
    bootstrap: usize,
    rng: &mut R,
    eta: impl Fn(f64) -> f64,
) -> Threshold {
    let means: Vec<f64> = points.iter().map(|p| p.mean_size.mean).collect();
    let peak = argmax(&means);
    let spacing = |i: usize| {
        let left = if i > 0 { radii[i] - radii[i - 1] } else { 0.0 };
        let right = if i + 1 < radii.len() { radii[i + 1] - radii[i] } else { 0.0 };
        0.5 * left.max(right)
    };
    // The spread of the peak's radius over resampled configurations.
    let mut sums = vec![0.0; radii.len()];
    let peaks = kilobee_analysis::bootstrap(per_config.len(), bootstrap, rng, |pick| {
        sums.fill(0.0);
        for &c in pick {
            for (s, cl) in sums.iter_mut().zip(&per_config[c]) {
                *s += cl.mean_size();
            }
        }
        radii[argmax(&sums)]
    });
    let bootstrap_err = Moments::of(peaks.iter().copied()).std();
    let r_star = radii[peak];
    let grid_err = spacing(peak);
    Threshold { r_star, r_star_err: grid_err.hypot(bootstrap_err), grid_err, bootstrap_err, eta_star: eta(r_star) }
}

/// Cluster-size and degree counts over all configurations, each graph
/// rebuilt up to `r_star`.
fn distributions_at<S: Source>(
    source: &S,
    configs: u64,
    r_max: f64,
    r_star: f64,
) -> Result<(Vec<u64>, Vec<u64>), S::Error> {
    let n = source.n();
    Ok((0..configs)
        .into_par_iter()
        .map(|c| {
            let edges = source.edges(c, r_max)?;
            let mut g = Growing::new(n);
            let mut degree = vec![0usize; n];
            for &(a, b, d) in &edges {
                if d < r_star {
                    g.add(a, b);
                    degree[a as usize] += 1;
                    degree[b as usize] += 1;
                }
            }
            let mut size_counts = vec![0u64; n + 1];
            for (_, size) in g.roots() {
                size_counts[size] += 1;
            }
            let mut degree_counts = vec![0u64; n];
            for d in degree {
                degree_counts[d] += 1;
            }
            Ok((size_counts, degree_counts))
        })
        .collect::<Result<Vec<_>, S::Error>>()?
        .into_iter()
        .fold((vec![0u64; n + 1], vec![0u64; n.max(1)]), |(mut s, mut d), (cs, cd)| {
            s.iter_mut().zip(cs).for_each(|(a, b)| *a += b);
            d.iter_mut().zip(cd).for_each(|(a, b)| *a += b);
            (s, d)
        }))
}

/// A power law `y = prefactor * x^exponent` fitted by least squares on logs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerLaw {
    /// Exponent `b`: the slope of `log y` against `log x`.
    pub exponent: f64,
    /// Standard error of the exponent from the fit residuals (NaN with 2 points).
    pub exponent_err: f64,
    /// Prefactor `A = exp(intercept)`.
    pub prefactor: f64,
}

/// Fits `y = A x^b` to positive `(x, y)` pairs (at least two).
///
/// # Panics
///
/// With fewer than two points or a non-positive value.
pub fn fit_power_law(points: &[(f64, f64)]) -> PowerLaw {
    assert!(points.len() >= 2 && points.iter().all(|&(x, y)| x > 0.0 && y > 0.0));
    let m = points.len() as f64;
    let lx: Vec<f64> = points.iter().map(|p| p.0.ln()).collect();
    let ly: Vec<f64> = points.iter().map(|p| p.1.ln()).collect();
    let mx = lx.iter().sum::<f64>() / m;
    let my = ly.iter().sum::<f64>() / m;
    let sxx: f64 = lx.iter().map(|x| (x - mx).powi(2)).sum();
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let b = sxy / sxx;
    let a = my - b * mx;
    let rss: f64 = lx.iter().zip(&ly).map(|(x, y)| (y - a - b * x).powi(2)).sum();
    let err = if points.len() > 2 { (rss / (m - 2.0) / sxx).sqrt() } else { f64::NAN };
    PowerLaw { exponent: b, exponent_err: err, prefactor: a.exp() }
}

/// Radii `lo, lo + step, ..` up to `hi` (`hi` included when on the grid, within
/// 1e-9 of a step).
pub fn radius_grid(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let count = ((hi - lo) / step + 1e-9).floor() as usize + 1;
    (0..count).map(|i| lo + i as f64 * step).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn power_law_fit_recovers_exact_laws() {
        let pts: Vec<(f64, f64)> =
            [35.0, 70.0, 140.0, 280.0].iter().map(|&x| (x, 3.0 * f64::powf(x, -0.375))).collect();
        let fit = fit_power_law(&pts);
        assert!((fit.exponent + 0.375).abs() < 1e-12 && (fit.prefactor - 3.0).abs() < 1e-12);
        assert!(fit.exponent_err < 1e-12);
    }

    #[test]
    fn grid_includes_both_ends() {
        let g = radius_grid(2.0, 12.0, 0.05);
        assert_eq!(g.len(), 201);
        assert!((g[200] - 12.0).abs() < 1e-12);
    }

    /// Uniform points in a square, edges by a double loop over all pairs: a
    /// source independent of the cell list.
    struct Square {
        n: usize,
        side: f64,
    }

    impl Source for Square {
        type Error = std::convert::Infallible;
        fn n(&self) -> usize {
            self.n
        }
        fn radius(&self) -> f64 {
            self.side
        }
        fn edges(&self, index: u64, r_max: f64) -> Result<Vec<(u32, u32, f64)>, Self::Error> {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(index);
            let pts: Vec<[f64; 2]> =
                (0..self.n).map(|_| [rng.random::<f64>() * self.side, rng.random::<f64>() * self.side]).collect();
            let mut edges = Vec::new();
            for i in 0..pts.len() {
                for j in i + 1..pts.len() {
                    let (dx, dy) = (pts[i][0] - pts[j][0], pts[i][1] - pts[j][1]);
                    let d2 = dx * dx + dy * dy;
                    if d2 < r_max * r_max {
                        edges.push((i as u32, j as u32, d2.sqrt()));
                    }
                }
            }
            Ok(edges)
        }
    }

    #[test]
    fn threshold_and_distributions_are_consistent() {
        let src = Square { n: 200, side: 10.0 };
        let radii = radius_grid(0.2, 2.0, 0.02);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let p = analyse(&src, 50, &radii, 100, &mut rng).unwrap();
        let peak = p.points.iter().map(|q| q.mean_size.mean).fold(0.0, f64::max);
        let at = p.points.iter().find(|q| q.r_int == p.threshold.r_star).unwrap();
        assert_eq!(at.mean_size.mean, peak);
        assert!(p.threshold.r_star_err >= p.threshold.grid_err);
        // P(k) and P(s) are normalised; the degree distribution's mean is <k> at r*.
        assert!((p.degrees.iter().map(|d| d.2).sum::<f64>() - 1.0).abs() < 1e-12);
        assert!((p.cluster_sizes.iter().map(|d| d.2).sum::<f64>() - 1.0).abs() < 1e-12);
        let mean_k: f64 = p.degrees.iter().map(|&(k, _, pk)| k as f64 * pk).sum();
        assert!((mean_k - at.mean_degree.mean).abs() < 1e-9);
        // Nodes in clusters add up to N per configuration.
        let nodes: u64 = p.cluster_sizes.iter().map(|&(s, c, _)| s as u64 * c).sum();
        assert_eq!(nodes, 200 * 50);
    }

    #[test]
    fn continuum_percolation_threshold_of_discs() {
        // Poisson points in a square; discs of radius a = r/2 overlap when
        // centres are closer than r. The infinite-system threshold is a filling
        // eta_c = n pi a^2 = 1.128. The peak of <S> in a finite open square sits
        // a little above it (boundary nodes have fewer neighbours): at N = 5000
        // it is 1.151 for this seed; we accept +-5%.
        let n = 5000;
        let src = Square { n, side: 100.0 };
        let density = n as f64 / (100.0 * 100.0);
        let rc = 2.0 * (1.128 / (std::f64::consts::PI * density)).sqrt();
        let radii = radius_grid(0.7 * rc, 1.3 * rc, 0.005 * rc);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let p = analyse(&src, 40, &radii, 0, &mut rng).unwrap();
        let a = 0.5 * p.threshold.r_star;
        let filling = density * std::f64::consts::PI * a * a;
        assert!((filling - 1.128).abs() < 0.056, "filling at the <S> peak: {filling}");
    }
}
