use crate::ParamError;

/// The agents of a stochastic level: how many, and how many start in each state.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Swarm {
    n: u64,
    initial: Vec<u64>,
}

impl Swarm {
    /// A swarm of `n` agents with `initial[s]` agents in state `s` (0 = uncommitted,
    /// j = dancing for site j). Dancers start a fresh dance at step 0.
    ///
    /// # Errors
    ///
    /// When `n` is 0, `initial` does not have `k + 1` entries, or its sum is not `n`.
    pub fn new(n: u64, initial: Vec<u64>, k: usize) -> Result<Self, ParamError> {
        if n == 0 {
            return Err(ParamError::new("swarm.n", n, "an integer >= 1"));
        }
        if initial.len() != k + 1 {
            return Err(ParamError::new(
                "swarm.initial",
                format!("{initial:?}"),
                format!("{} counts (uncommitted, then one per site)", k + 1),
            ));
        }
        let total = initial.iter().try_fold(0u64, |acc, &c| acc.checked_add(c));
        if total != Some(n) {
            return Err(ParamError::new(
                "swarm.initial",
                format!("{initial:?}"),
                format!("counts that add up to swarm.n = {n}"),
            ));
        }
        Ok(Swarm { n, initial })
    }

    /// All `n` agents uncommitted.
    ///
    /// # Errors
    ///
    /// When `n` is 0.
    pub fn uncommitted(n: u64, k: usize) -> Result<Self, ParamError> {
        let mut initial = vec![0; k + 1];
        initial[0] = n;
        Swarm::new(n, initial, k)
    }

    /// Number of agents `n` (at least 1).
    pub fn n(&self) -> u64 {
        self.n
    }

    /// Initial counts per state, `[n_0, n_1, .., n_k]`.
    pub fn initial(&self) -> &[u64] {
        &self.initial
    }

    /// Each agent's initial state by rank: the first `n_0` agents uncommitted,
    /// the next `n_1` dancing for site 1, and so on.
    pub fn states_by_rank(&self) -> Vec<u8> {
        let mut states = Vec::with_capacity(self.n as usize);
        for (s, &c) in self.initial.iter().enumerate() {
            states.extend(std::iter::repeat_n(s as u8, c as usize));
        }
        states
    }

    /// Initial fractions per state, `[f_0, .., f_k]`.
    pub fn initial_fractions(&self) -> Vec<f64> {
        self.initial.iter().map(|&c| c as f64 / self.n as f64).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validates_counts() {
        assert!(Swarm::new(35, vec![5, 15, 15], 2).is_ok());
        assert_eq!(Swarm::new(35, vec![5, 15, 14], 2).unwrap_err().field, "swarm.initial");
        assert_eq!(Swarm::new(35, vec![5, 30], 2).unwrap_err().field, "swarm.initial");
        assert_eq!(Swarm::new(0, vec![0, 0, 0], 2).unwrap_err().field, "swarm.n");
        assert!(Swarm::new(2, vec![u64::MAX, 3, 0], 2).is_err());
        assert_eq!(Swarm::uncommitted(10, 2).unwrap().initial(), &[10, 0, 0]);
        assert_eq!(Swarm::new(4, vec![1, 2, 1], 2).unwrap().states_by_rank(), vec![0, 1, 1, 2]);
    }
}
