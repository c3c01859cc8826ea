//! Column lists that several tables share (per-state statistics, stationary
//! summaries, prefixed fractions) and the cells that fill them.

use std::ops::RangeInclusive;

use kilobee_run::analyse::Analysis;

use crate::{Cell, Rows};

/// The statistics of a stationary summary.
const STATIONARY: [&str; 3] = ["mean", "std", "sem"];

/// A table's column names, built left to right.
#[derive(Debug, Clone, Default)]
pub(crate) struct Columns(Vec<String>);

impl Columns {
    /// Starts with `names`.
    pub fn new(names: &[&str]) -> Self {
        Columns(names.iter().map(|s| s.to_string()).collect())
    }

    /// Then `names`.
    pub fn then(mut self, names: &[&str]) -> Self {
        self.0.extend(names.iter().map(|s| s.to_string()));
        self
    }

    /// Then `f_j_{stat}` for each state `j` of `0..=k` and each statistic,
    /// state-major: `f_0_mean, f_0_std, f_1_mean, ..`.
    pub fn states(mut self, k: usize, stats: &[&str]) -> Self {
        for j in 0..=k {
            self.0.extend(stats.iter().map(|s| format!("f_{j}_{s}")));
        }
        self
    }

    /// Then `{prefix}f_j` for each state `j` of `states`.
    pub fn fractions(mut self, prefix: &str, states: RangeInclusive<usize>) -> Self {
        self.0.extend(states.map(|j| format!("{prefix}f_{j}")));
        self
    }

    /// Then the stationary summary of an analysis ([`stationary_cells`]):
    /// `f_j_mean, f_j_std, f_j_sem` for each state of `0..=k`, then the same for `q`.
    pub fn stationary(self, k: usize) -> Self {
        let mut c = self.states(k, &STATIONARY);
        c.0.extend(STATIONARY.iter().map(|s| format!("q_{s}")));
        c
    }

    /// An empty table with these columns.
    pub fn rows(&self) -> Rows {
        Rows::new(&self.0)
    }
}

/// The cells of [`Columns::stationary`] (NaN standard errors when the
/// analysis has none).
pub(crate) fn stationary_cells(a: &Analysis) -> Vec<Cell> {
    let mut v = Vec::new();
    let sem = a.stationary.sem.clone().unwrap_or_else(|| vec![f64::NAN; a.stationary.mean.len()]);
    for ((&m, &s), &e) in a.stationary.mean.iter().zip(&a.stationary.std).zip(&sem) {
        v.extend([Cell::F(m), Cell::F(s), Cell::F(e)]);
    }
    v.extend([Cell::F(a.consensus.mean), Cell::F(a.consensus.std), Cell::F(a.consensus.sem.unwrap_or(f64::NAN))]);
    v
}

/// The cells of `Columns::states(k, &["mean", "std"])`.
pub(crate) fn mean_std_cells(moments: &[(f64, f64)]) -> Vec<Cell> {
    moments.iter().flat_map(|&(m, s)| [Cell::F(m), Cell::F(s)]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_are_listed_in_order() {
        let c = Columns::new(&["level"]).states(1, &["mean", "std"]).fractions("ode_", 1..=2).then(&["n"]);
        assert_eq!(c.0, ["level", "f_0_mean", "f_0_std", "f_1_mean", "f_1_std", "ode_f_1", "ode_f_2", "n"]);
        let s = Columns::default().stationary(1);
        assert_eq!(
            s.0,
            ["f_0_mean", "f_0_std", "f_0_sem", "f_1_mean", "f_1_std", "f_1_sem", "q_mean", "q_std", "q_sem"]
        );
        assert_eq!(mean_std_cells(&[(0.5, 0.1)]), vec![Cell::F(0.5), Cell::F(0.1)]);
    }
}
