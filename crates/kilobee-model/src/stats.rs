//! Stationary statistics: streaming mean and variance of each fraction and of
//! `Q`, and outcome frequencies, over time points and replicates.
//!
//! Accumulators are merged in a fixed order (replicate 0, 1, ...), so results do
//! not depend on which thread ran which replicate.

use crate::{Outcome, consensus};

/// Running mean and sum of squared deviations (Welford), mergeable (Chan et al.).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Moments {
    /// Number of samples pushed or merged in.
    pub count: u64,
    /// Running mean of the samples; 0 when `count` is 0.
    pub mean: f64,
    m2: f64,
}

impl Moments {
    /// Adds one sample `x` (Welford's update).
    pub fn push(&mut self, x: f64) {
        self.count += 1;
        let d = x - self.mean;
        self.mean += d / self.count as f64;
        self.m2 += d * (x - self.mean);
    }

    /// Combines another set of samples into these (Chan et al.), as if its
    /// samples had been pushed after ours.
    pub fn merge(&mut self, other: &Moments) {
        if other.count == 0 {
            return;
        }
        if self.count == 0 {
            *self = *other;
            return;
        }
        let n = (self.count + other.count) as f64;
        let d = other.mean - self.mean;
        self.mean += d * other.count as f64 / n;
        self.m2 += other.m2 + d * d * self.count as f64 * other.count as f64 / n;
        self.count += other.count;
    }

    /// Sample standard deviation (divisor `count - 1`); 0 for a single sample.
    pub fn std(&self) -> f64 {
        if self.count < 2 { 0.0 } else { (self.m2 / (self.count - 1) as f64).sqrt() }
    }

    /// Standard error of the mean, `std / sqrt(count)`; `None` with fewer than
    /// two samples.
    pub fn sem(&self) -> Option<f64> {
        (self.count >= 2).then(|| self.std() / (self.count as f64).sqrt())
    }

    /// The moments of `values`.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let mut m = Moments::default();
        values.into_iter().for_each(|x| m.push(x));
        m
    }
}

/// Stationary statistics of one or more replicates of a `k`-site run.
#[derive(Debug, Clone, PartialEq)]
pub struct StationaryStats {
    /// Moments of `f_0..f_k` over all time points and replicates.
    pub fractions: Vec<Moments>,
    /// Moments of the consensus `Q`.
    pub consensus: Moments,
    /// Per-replicate time averages of `f_0..f_k` (one sample per replicate),
    /// giving the standard error of the stationary mean.
    pub replicate_means: Vec<Moments>,
    /// Per-replicate time averages of `Q`.
    pub replicate_consensus: Moments,
    /// Time points per outcome class, indexed by [`Outcome::index`].
    pub outcomes: Vec<u64>,
    best: usize,
}

impl StationaryStats {
    /// Empty statistics for `k` sites whose best site is `best` (1-based).
    pub fn new(k: usize, best: usize) -> Self {
        StationaryStats {
            fractions: vec![Moments::default(); k + 1],
            consensus: Moments::default(),
            replicate_means: vec![Moments::default(); k + 1],
            replicate_consensus: Moments::default(),
            outcomes: vec![0; Outcome::all(k).len()],
            best,
        }
    }

    /// Number of sites `k` (the statistics cover `k + 1` fractions).
    pub fn k(&self) -> usize {
        self.fractions.len() - 1
    }

    /// Adds one stationary time point of a replicate: its fractions
    /// `[f_0..f_k]` and its outcome class (classify counts exactly where the
    /// level has counts).
    pub fn push(&mut self, fractions: &[f64], outcome: Outcome) {
        for (m, &f) in self.fractions.iter_mut().zip(fractions) {
            m.push(f);
        }
        self.consensus.push(consensus(fractions, self.best));
        let k = self.k();
        self.outcomes[outcome.index(k)] += 1;
    }

    /// Closes a single replicate's time points: records its time average as one
    /// replicate sample. Call once, after the last `push` of the replicate.
    pub fn end_replicate(&mut self) {
        for (r, m) in self.replicate_means.iter_mut().zip(&self.fractions) {
            r.push(m.mean);
        }
        self.replicate_consensus.push(self.consensus.mean);
    }

    /// Merges another replicate's (or group's) statistics after these.
    pub fn merge(&mut self, other: &StationaryStats) {
        for (a, b) in self.fractions.iter_mut().zip(&other.fractions) {
            a.merge(b);
        }
        self.consensus.merge(&other.consensus);
        for (a, b) in self.replicate_means.iter_mut().zip(&other.replicate_means) {
            a.merge(b);
        }
        self.replicate_consensus.merge(&other.replicate_consensus);
        for (a, b) in self.outcomes.iter_mut().zip(&other.outcomes) {
            *a += b;
        }
    }

    /// Number of stationary time points seen.
    pub fn samples(&self) -> u64 {
        self.consensus.count
    }

    /// Number of replicates closed with [`StationaryStats::end_replicate`].
    pub fn replicates(&self) -> u64 {
        self.replicate_consensus.count
    }

    /// Stationary mean of each fraction `f_0..f_k` over all time points and
    /// replicates.
    pub fn mean(&self) -> Vec<f64> {
        self.fractions.iter().map(|m| m.mean).collect()
    }

    /// Standard deviation of each fraction `f_0..f_k` over all time points
    /// and replicates (the spread of the stationary state, not an error bar).
    pub fn std(&self) -> Vec<f64> {
        self.fractions.iter().map(Moments::std).collect()
    }

    /// Standard error of the stationary mean of each fraction, from the spread of
    /// replicate time averages: `std(replicate means) / sqrt(replicates)`.
    /// `None` with fewer than two replicates.
    pub fn sem(&self) -> Option<Vec<f64>> {
        self.replicate_means.iter().map(Moments::sem).collect()
    }

    /// Standard error of the stationary mean of `Q` (see [`StationaryStats::sem`]).
    pub fn consensus_sem(&self) -> Option<f64> {
        self.replicate_consensus.sem()
    }

    /// Frequency of each outcome class, in the order of [`Outcome::all`].
    pub fn outcome_frequencies(&self) -> Vec<(Outcome, f64)> {
        let total = self.samples().max(1) as f64;
        Outcome::all(self.k()).into_iter().zip(&self.outcomes).map(|(o, &c)| (o, c as f64 / total)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn merged_moments_equal_one_pass(xs in prop::collection::vec(-10.0f64..10.0, 1..60), cut in 0usize..60) {
            let cut = cut.min(xs.len());
            let mut all = Moments::default();
            xs.iter().for_each(|&x| all.push(x));
            let (mut a, mut b) = (Moments::default(), Moments::default());
            xs[..cut].iter().for_each(|&x| a.push(x));
            xs[cut..].iter().for_each(|&x| b.push(x));
            a.merge(&b);
            prop_assert_eq!(a.count, all.count);
            prop_assert!((a.mean - all.mean).abs() < 1e-12);
            prop_assert!((a.std() - all.std()).abs() < 1e-9);
        }
    }

    #[test]
    fn moments_of_known_sample() {
        let mut m = Moments::default();
        [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0].iter().for_each(|&x| m.push(x));
        assert_eq!(m.mean, 5.0);
        assert!((m.std() - (32.0f64 / 7.0).sqrt()).abs() < 1e-14);
    }

    #[test]
    fn stats_count_outcomes_and_replicates() {
        let mut s = StationaryStats::new(2, 2);
        s.push(&[0.2, 0.2, 0.6], Outcome::Strong(2));
        s.push(&[0.2, 0.4, 0.4], Outcome::Draw);
        s.end_replicate();
        let mut t = StationaryStats::new(2, 2);
        t.push(&[0.0, 0.5, 0.5], Outcome::Draw);
        t.end_replicate();
        s.merge(&t);
        assert_eq!(s.samples(), 3);
        assert_eq!(s.replicates(), 2);
        let freq = s.outcome_frequencies();
        assert_eq!(freq[Outcome::Draw.index(2)], (Outcome::Draw, 2.0 / 3.0));
        assert!((s.mean()[1] - 1.1 / 3.0).abs() < 1e-15);
        // replicate means: 0.3 and 0.5 for f_1
        let sem = s.sem().unwrap();
        assert!((sem[1] - (0.02f64).sqrt() / 2f64.sqrt()).abs() < 1e-12);
    }
}
