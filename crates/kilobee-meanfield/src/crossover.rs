//! The consensus crossover `lambda*`: where the stationary consensus `Q` changes
//! sign, so that above it the swarm reaches strong consensus for the best site.

use kilobee_model::Model;

use crate::stationary::stationary;

/// Where `Q(lambda)` stands on `[0, 1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Crossover {
    /// `Q <= 0` at `lambda*` and `Q > 0` for every scanned lambda above it.
    At(f64),
    /// `Q > 0` at every lambda: strong consensus even without imitation.
    AlwaysStrong,
    /// `Q <= 0` at every lambda in `[0, 1)`: never a strong consensus.
    NeverStrong,
}

impl Crossover {
    /// The crossover `lambda*` when there is one ([`Crossover::At`]), else `None`.
    pub fn lambda_star(self) -> Option<f64> {
        match self {
            Crossover::At(l) => Some(l),
            _ => None,
        }
    }

    /// Which of the three cases this is.
    pub fn regime(self) -> Regime {
        match self {
            Crossover::At(_) => Regime::Crossover,
            Crossover::AlwaysStrong => Regime::AlwaysStrong,
            Crossover::NeverStrong => Regime::NeverStrong,
        }
    }
}

/// The case of a [`Crossover`] without its lambda, for tables and output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Regime {
    /// [`Crossover::At`]: `Q` changes sign at some `lambda*` in `[0, 1)`.
    Crossover,
    /// [`Crossover::AlwaysStrong`]: `Q > 0` at every lambda.
    AlwaysStrong,
    /// [`Crossover::NeverStrong`]: `Q <= 0` at every lambda in `[0, 1)`.
    NeverStrong,
}

impl Regime {
    /// `crossover`, `always-strong` or `never-strong`.
    pub fn name(self) -> &'static str {
        match self {
            Regime::Crossover => "crossover",
            Regime::AlwaysStrong => "always-strong",
            Regime::NeverStrong => "never-strong",
        }
    }
}

impl std::fmt::Display for Regime {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Grid cells scanned on `[0, 1)` before bisection. Two sign changes inside one
/// cell of width 1/512 would be missed.
pub const SCAN_CELLS: usize = 512;

/// The last lambda in `[0, 1)` where the stationary `Q` crosses from `<= 0` to
/// `> 0`, to about 1e-13. The model's own lambda is ignored.
///
/// # Complexity
///
/// [`SCAN_CELLS`] + ~45 stationary solves.
pub fn crossover(model: &Model) -> Crossover {
    let q = |lambda: f64| stationary(&model.with_lambda(lambda).expect("lambda in [0, 1)")).consensus;
    // The last grid point stays below 1, where Q jumps to its limit 1 - r_b.
    let grid = |i: usize| if i == SCAN_CELLS { 1.0 - 1e-9 } else { i as f64 / SCAN_CELLS as f64 };
    let mut last_nonpositive = None;
    for i in 0..=SCAN_CELLS {
        if q(grid(i)) <= 0.0 {
            last_nonpositive = Some(i);
        }
    }
    match last_nonpositive {
        None => Crossover::AlwaysStrong,
        Some(i) if i == SCAN_CELLS => Crossover::NeverStrong,
        Some(i) => {
            let (mut lo, mut hi) = (grid(i), grid(i + 1));
            while hi - lo > 1e-13 {
                let mid = 0.5 * (lo + hi);
                if q(mid) <= 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            Crossover::At(0.5 * (lo + hi))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobee_model::{Dance, Site};

    fn model(q1: f64, pi: [f64; 2]) -> Model {
        Model::new(vec![Site::new(q1, pi[0]), Site::new(10.0, pi[1])], 0.0, Dance::Geometric).unwrap()
    }

    #[test]
    fn study_symmetric_crossover_is_a_root_of_q() {
        let m = model(7.0, [0.3, 0.3]);
        let l = crossover(&m).lambda_star().unwrap();
        assert!(l > 0.0 && l < 1.0);
        let at = |x: f64| stationary(&m.with_lambda(x).unwrap()).consensus;
        assert!(at(l).abs() < 1e-10, "Q(lambda*) = {}", at(l));
        assert!(at(l - 1e-3) < 0.0 && at(l + 1e-3) > 0.0);
    }

    #[test]
    fn asymmetric_discovery_needs_more_imitation() {
        let sym = crossover(&model(7.0, [0.3, 0.3])).lambda_star().unwrap();
        let asym = crossover(&model(7.0, [0.4, 0.2])).lambda_star().unwrap();
        assert!(asym > sym, "{asym} vs {sym}");
    }

    #[test]
    fn regimes_without_a_crossover() {
        // Discovery strongly favours the best site: Q > 0 everywhere.
        assert_eq!(crossover(&model(7.0, [0.01, 0.5])), Crossover::AlwaysStrong);
        // Equal qualities: Q = f_b - 2 f_other < 0 for every lambda < 1.
        let equal = Model::new(vec![Site::new(10.0, 0.3), Site::new(10.0, 0.3)], 0.0, Dance::Geometric).unwrap();
        assert_eq!(crossover(&equal), Crossover::NeverStrong);
    }
}
