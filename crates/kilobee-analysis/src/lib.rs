#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

use rand::{Rng, RngExt};

/// Counts of a fraction in [0, 1] over bins.
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram {
    counts: Vec<u64>,
    /// Swarm binning: bin k holds f = k / N (rounded); else uniform bins.
    swarm: Option<u64>,
}

impl Histogram {
    /// `N + 1` bins, bin `k` for `f = k / N` (values are rounded to the nearest
    /// `k / N`): the exact binning for fractions of a swarm of N.
    ///
    /// # Panics
    ///
    /// When `n` is 0.
    pub fn swarm(n: u64) -> Self {
        assert!(n > 0);
        Histogram { counts: vec![0; n as usize + 1], swarm: Some(n) }
    }

    /// `bins` equal bins: bin `i` covers `[i / B, (i + 1) / B)`, the last one
    /// also holds 1. For continuous fractions (mean field, mixtures of N).
    ///
    /// # Panics
    ///
    /// When `bins` is 0.
    pub fn uniform(bins: usize) -> Self {
        assert!(bins > 0);
        Histogram { counts: vec![0; bins], swarm: None }
    }

    /// Adds one value (clamped into [0, 1]; NaN is ignored).
    pub fn add(&mut self, f: f64) {
        if f.is_nan() {
            return;
        }
        let f = f.clamp(0.0, 1.0);
        let bins = self.counts.len();
        let i = match self.swarm {
            Some(n) => (f * n as f64).round() as usize,
            None => ((f * bins as f64) as usize).min(bins - 1),
        };
        self.counts[i.min(bins - 1)] += 1;
    }

    /// Adds the counts of `other`.
    ///
    /// # Panics
    ///
    /// When the binnings differ.
    pub fn merge(&mut self, other: &Histogram) {
        assert!(self.swarm == other.swarm && self.counts.len() == other.counts.len(), "histograms with different bins");
        for (c, &o) in self.counts.iter_mut().zip(&other.counts) {
            *c += o;
        }
    }

    /// Number of values added to each bin, in bin order (see [`Histogram::centres`]).
    pub fn counts(&self) -> &[u64] {
        &self.counts
    }

    /// Number of values added (NaN excluded).
    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// The centre of each bin (`k / N` for swarm binning).
    pub fn centres(&self) -> Vec<f64> {
        let bins = self.counts.len();
        match self.swarm {
            Some(n) => (0..bins).map(|k| k as f64 / n as f64).collect(),
            None => (0..bins).map(|i| (i as f64 + 0.5) / bins as f64).collect(),
        }
    }

    /// Probabilities `P(f)` per bin (all zero when empty).
    pub fn probabilities(&self) -> Vec<f64> {
        let total = self.total().max(1) as f64;
        self.counts.iter().map(|&c| c as f64 / total).collect()
    }
}

/// Jensen–Shannon divergence between two histograms with the same bins, in
/// nats: `JSD = (KL(P || M) + KL(Q || M)) / 2` with `M = (P + Q) / 2`; 0 for
/// identical distributions, ln 2 for disjoint ones.
///
/// # Panics
///
/// When the histograms have different bins.
pub fn jensen_shannon(p: &Histogram, q: &Histogram) -> f64 {
    assert_eq!(p.counts.len(), q.counts.len(), "histograms with different bins");
    let (p, q) = (p.probabilities(), q.probabilities());
    let kl = |a: &[f64], m: &[f64]| -> f64 {
        a.iter().zip(m).filter(|(x, _)| **x > 0.0).map(|(x, y)| x * (x / y).ln()).sum()
    };
    let m: Vec<f64> = p.iter().zip(&q).map(|(a, b)| 0.5 * (a + b)).collect();
    (0.5 * kl(&p, &m) + 0.5 * kl(&q, &m)).max(0.0)
}

/// The Kolmogorov–Smirnov statistic of `sample` against a continuous model
/// CDF: `sup_x |F_n(x) - F(x)|`, the largest distance between the empirical
/// distribution function and `cdf`. Sorts `sample`.
///
/// # Complexity
///
/// O(n log n).
pub fn kolmogorov_smirnov(sample: &mut [f64], cdf: impl Fn(f64) -> f64) -> f64 {
    sample.sort_by(f64::total_cmp);
    let n = sample.len() as f64;
    sample.iter().enumerate().fold(0.0, |d, (i, &x)| {
        let f = cdf(x);
        d.max((i + 1) as f64 / n - f).max(f - i as f64 / n)
    })
}

/// The asymptotic critical value of the Kolmogorov–Smirnov statistic for `n`
/// samples at level `alpha`: `sqrt(-ln(alpha / 2) / 2) / sqrt(n)` (1.63 /
/// sqrt(n) at alpha = 0.01). Conservative for a discrete model.
pub fn ks_critical(n: usize, alpha: f64) -> f64 {
    (-(alpha / 2.0).ln() / 2.0).sqrt() / (n as f64).sqrt()
}

/// The bootstrap distribution of a statistic of `n` items, sorted: each of
/// `resamples` resamples draws `n` indices with replacement
/// (`rng.random_range(0..n)`, in order) and `statistic` maps them to a value.
/// Empty when `n` is 0.
///
/// # Complexity
///
/// O(resamples x (n + cost of `statistic`) + resamples log resamples).
pub fn bootstrap<R, F>(n: usize, resamples: usize, rng: &mut R, mut statistic: F) -> Vec<f64>
where
    R: Rng + ?Sized,
    F: FnMut(&[usize]) -> f64,
{
    if n == 0 {
        return Vec::new();
    }
    let mut pick = vec![0; n];
    let mut values: Vec<f64> = (0..resamples)
        .map(|_| {
            pick.iter_mut().for_each(|i| *i = rng.random_range(0..n));
            statistic(&pick)
        })
        .collect();
    values.sort_by(f64::total_cmp);
    values
}

/// The nearest-rank percentile of sorted values: the smallest value with at
/// least a fraction `q` of the values at or below it (index `ceil(q n) - 1`).
/// NaN when empty.
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = (q.clamp(0.0, 1.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.saturating_sub(1).min(sorted.len() - 1)]
}

/// Percentile-bootstrap confidence interval of the mean of `values` at
/// `level` (e.g. 0.95) from `resamples` resamples drawn with `rng`. Returns
/// `(low, high)`; `None` when `values` is empty.
///
/// # Complexity
///
/// O(resamples x values + resamples log resamples).
pub fn bootstrap_mean<R: Rng + ?Sized>(
    values: &[f64],
    resamples: usize,
    level: f64,
    rng: &mut R,
) -> Option<(f64, f64)> {
    if values.is_empty() || resamples == 0 {
        return None;
    }
    let n = values.len();
    let means = bootstrap(n, resamples, rng, |pick| pick.iter().map(|&i| values[i]).sum::<f64>() / n as f64);
    let alpha = (1.0 - level.clamp(0.0, 1.0)) / 2.0;
    Some((percentile(&means, alpha), percentile(&means, 1.0 - alpha)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn identical_histograms_have_zero_divergence_and_disjoint_ln2() {
        let mut p = Histogram::uniform(10);
        let mut q = Histogram::uniform(10);
        for f in [0.05, 0.15, 0.15, 0.95] {
            p.add(f);
            q.add(f);
        }
        assert_eq!(jensen_shannon(&p, &q), 0.0);
        let mut r = Histogram::uniform(10);
        r.add(0.55);
        r.add(0.65);
        assert!((jensen_shannon(&p, &r) - std::f64::consts::LN_2).abs() < 1e-12);
        // Symmetric and between the two.
        let mut s = Histogram::uniform(10);
        s.add(0.05);
        s.add(0.55);
        let (a, b) = (jensen_shannon(&p, &s), jensen_shannon(&s, &p));
        assert!((a - b).abs() < 1e-15 && a > 0.0 && a < std::f64::consts::LN_2);
    }

    #[test]
    fn swarm_binning_is_exact_on_k_over_n() {
        let mut h = Histogram::swarm(35);
        for k in 0..=35u64 {
            h.add(k as f64 / 35.0);
        }
        assert!(h.counts().iter().all(|&c| c == 1));
        assert_eq!(h.centres()[7], 0.2);
        let mut u = Histogram::uniform(4);
        u.add(1.0);
        u.add(0.25);
        assert_eq!(u.counts(), &[0, 1, 0, 1]);
        let mut v = Histogram::uniform(4);
        v.add(0.0);
        v.add(0.3);
        v.merge(&u);
        assert_eq!(v.counts(), &[1, 2, 0, 1]);
    }

    #[test]
    #[should_panic(expected = "different bins")]
    fn merging_different_bins_is_refused() {
        Histogram::swarm(35).merge(&Histogram::uniform(36));
    }

    #[test]
    fn bootstrap_interval_covers_the_mean() {
        let values: Vec<f64> = (0..200).map(|i| (i % 10) as f64).collect();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        let (lo, hi) = bootstrap_mean(&values, 2000, 0.95, &mut rng).unwrap();
        // Mean 4.5, standard error 2.87 / sqrt(200) = 0.203: the 95% interval is about +-0.4.
        assert!(lo < 4.5 && hi > 4.5 && hi - lo > 0.6 && hi - lo < 1.0, "({lo}, {hi})");
        assert_eq!(bootstrap_mean(&[], 10, 0.95, &mut rng), None);
    }

    #[test]
    fn kolmogorov_smirnov_of_uniform_samples() {
        // Evenly spread points are as close as n points can be: D = 1 / (2n).
        let mut even: Vec<f64> = (0..100).map(|i| (i as f64 + 0.5) / 100.0).collect();
        assert!((kolmogorov_smirnov(&mut even, |x| x) - 0.005).abs() < 1e-12);
        // All mass at one point against a uniform model: D = 1 - 0.3.
        let mut lump = vec![0.3; 10];
        assert!((kolmogorov_smirnov(&mut lump, |x| x) - 0.7).abs() < 1e-12);
        assert!((ks_critical(10_000, 0.01) - 0.016276).abs() < 1e-5);
    }

    #[test]
    fn percentiles_are_nearest_rank() {
        let v: Vec<f64> = (1..=200).map(f64::from).collect();
        assert_eq!((percentile(&v, 0.025), percentile(&v, 0.975)), (5.0, 195.0));
        assert_eq!((percentile(&v, 0.0), percentile(&v, 1.0)), (1.0, 200.0));
        assert_eq!(percentile(&[3.0], 0.5), 3.0);
        assert!(percentile(&[], 0.5).is_nan());
    }

    #[test]
    fn bootstrap_of_a_constant_is_the_constant_and_draws_in_order() {
        let mut a = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(4);
        let mut b = a.clone();
        let mut seen = Vec::new();
        let out = bootstrap(3, 2, &mut a, |p| {
            seen.extend_from_slice(p);
            7.0
        });
        assert_eq!(out, [7.0, 7.0]);
        let expect: Vec<usize> = (0..6).map(|_| b.random_range(0..3)).collect();
        assert_eq!(seen, expect);
    }
}
