//! Observables of one time point: consensus `Q` and the outcome class.

use std::fmt;
use std::ops::Add;

/// Consensus for the best site `b` (1-based):
/// `Q = f_b - 2 * max_{j != b} f_j`, with `fractions = [f_0, f_1, .., f_k]`.
/// `Q > 0` is a strong consensus. With one site, `Q = f_1`.
pub fn consensus(fractions: &[f64], best: usize) -> f64 {
    let rival = fractions[1..].iter().enumerate().filter(|&(i, _)| i + 1 != best).map(|(_, &f)| f).fold(0.0, f64::max);
    fractions[best] - 2.0 * rival
}

/// Outcome class of one time point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Outcome {
    /// Site j has more than twice the dancers of every rival.
    Strong(usize),
    /// Site j has the most dancers, but at most twice the runner-up.
    Simple(usize),
    /// Two or more sites share the most dancers (also: nobody dances).
    Draw,
}

impl Outcome {
    /// Classifies dancing counts or fractions `[x_1, .., x_k]` (uncommitted
    /// excluded). Generic so that integer counts are compared exactly.
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // "not greater" on purpose: NaN is a draw
    pub fn classify<T>(dancing: &[T]) -> Outcome
    where
        T: Copy + PartialOrd + Add<Output = T>,
    {
        let mut top = 0;
        for (i, x) in dancing.iter().enumerate() {
            if *x > dancing[top] {
                top = i;
            }
        }
        let mut runner_up: Option<T> = None;
        for (i, &x) in dancing.iter().enumerate() {
            if i != top && runner_up.is_none_or(|r| x > r) {
                runner_up = Some(x);
            }
        }
        match runner_up {
            None => Outcome::Strong(1),
            Some(r) if !(dancing[top] > r) => Outcome::Draw,
            Some(r) if dancing[top] > r + r => Outcome::Strong(top + 1),
            Some(_) => Outcome::Simple(top + 1),
        }
    }

    /// All classes for `k` sites, in a fixed order: strong and simple for each
    /// site, then draw.
    pub fn all(k: usize) -> Vec<Outcome> {
        let mut v: Vec<Outcome> = (1..=k).flat_map(|j| [Outcome::Strong(j), Outcome::Simple(j)]).collect();
        if k > 1 {
            v.push(Outcome::Draw);
        }
        v
    }

    /// Dense index of this class in [`Outcome::all`].
    pub fn index(self, k: usize) -> usize {
        match self {
            Outcome::Strong(j) => 2 * (j - 1),
            Outcome::Simple(j) => 2 * (j - 1) + 1,
            Outcome::Draw => 2 * k,
        }
    }
}

impl fmt::Display for Outcome {
    /// `strong_2`, `simple_1`, `draw`: the keys used in output files.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Outcome::Strong(j) => write!(f, "strong_{j}"),
            Outcome::Simple(j) => write!(f, "simple_{j}"),
            Outcome::Draw => write!(f, "draw"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn consensus_two_sites() {
        assert_eq!(consensus(&[0.2, 0.2, 0.6], 2), 0.6 - 0.4);
        assert_eq!(consensus(&[0.2, 0.6, 0.2], 2), 0.2 - 1.2);
        assert_eq!(consensus(&[0.0, 0.3, 0.3, 0.4], 1), 0.3 - 0.8);
        assert_eq!(consensus(&[0.5, 0.5], 1), 0.5);
    }

    #[test]
    fn outcome_classes_of_the_study() {
        // site 2 strong: f2 > 2 f1
        assert_eq!(Outcome::classify(&[3u64, 7]), Outcome::Strong(2));
        // exactly twice is only a simple majority
        assert_eq!(Outcome::classify(&[3u64, 6]), Outcome::Simple(2));
        assert_eq!(Outcome::classify(&[3u64, 4]), Outcome::Simple(2));
        assert_eq!(Outcome::classify(&[4u64, 4]), Outcome::Draw);
        assert_eq!(Outcome::classify(&[0u64, 0]), Outcome::Draw);
        assert_eq!(Outcome::classify(&[4u64, 3]), Outcome::Simple(1));
        assert_eq!(Outcome::classify(&[9u64, 4]), Outcome::Strong(1));
        assert_eq!(Outcome::classify(&[0u64, 1]), Outcome::Strong(2));
        assert_eq!(Outcome::classify(&[0.2, 0.5]), Outcome::Strong(2));
        // three sites: a tie below the top does not matter
        assert_eq!(Outcome::classify(&[1u64, 5, 1]), Outcome::Strong(2));
        assert_eq!(Outcome::classify(&[5u64, 1, 5]), Outcome::Draw);
        assert_eq!(Outcome::classify(&[7u64]), Outcome::Strong(1));
    }

    #[test]
    fn outcome_index_is_dense() {
        for k in 1..5 {
            let all = Outcome::all(k);
            for (i, o) in all.iter().enumerate() {
                assert_eq!(o.index(k), i);
            }
        }
        assert_eq!(Outcome::Strong(2).to_string(), "strong_2");
    }
}
