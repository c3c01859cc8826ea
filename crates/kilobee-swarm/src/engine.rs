use rand::Rng;

/// A stochastic swarm that advances in discrete, synchronous steps.
///
/// Levels differ in the information an uncommitted agent uses (global fractions,
/// neighbours, messages heard); they share this interface so that runs,
/// replicates and statistics are written once.
pub trait Engine {
    /// Agents per state at the current step, `[n_0, n_1, .., n_k]`.
    fn counts(&self) -> &[u64];

    /// Advances every agent by one step, from the state at the current step.
    fn step<R: Rng + ?Sized>(&mut self, rng: &mut R);
}
