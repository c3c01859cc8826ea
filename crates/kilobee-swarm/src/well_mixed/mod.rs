//! The well-mixed level: every uncommitted agent sees the global fractions
//! `f_j = n_j / N` (its own uncommitted state counts in the denominator).
//!
//! Two engines with the same law:
//! - [`Agents`] keeps one state per agent: the reference, O(N) per step;
//! - [`Counts`] keeps counts per state (and per remaining dance step for
//!   [`Dance::Fixed`](kilobee_model::Dance::Fixed)) and draws binomials, so a step costs
//!   O(k) whatever N is.

mod agents;
mod counts;

pub use agents::{Agents, MAX_AGENTS};
pub use counts::Counts;

use kilobee_model::{Model, ParamError, Swarm};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::Engine;

/// Which well-mixed engine to run (`[swarm] engine` in a scenario).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EngineKind {
    /// One state per agent.
    Agents,
    /// Aggregated on counts (the default).
    #[default]
    Counts,
}

impl EngineKind {
    /// The name in scenario files and outputs: `"agents"` or `"counts"`.
    pub fn name(self) -> &'static str {
        match self {
            EngineKind::Agents => "agents",
            EngineKind::Counts => "counts",
        }
    }
}

/// Either well-mixed engine behind one type.
#[derive(Debug, Clone)]
pub enum WellMixed {
    /// The per-agent engine ([`EngineKind::Agents`]).
    Agents(Agents),
    /// The engine on counts ([`EngineKind::Counts`]).
    Counts(Counts),
}

impl WellMixed {
    /// The engine of kind `kind` for `model`, starting from `swarm`'s initial counts.
    ///
    /// # Errors
    ///
    /// With [`EngineKind::Agents`], when `swarm.n` exceeds [`MAX_AGENTS`].
    pub fn new(kind: EngineKind, model: &Model, swarm: &Swarm) -> Result<Self, ParamError> {
        Ok(match kind {
            EngineKind::Agents => WellMixed::Agents(Agents::new(model, swarm)?),
            EngineKind::Counts => WellMixed::Counts(Counts::new(model, swarm)),
        })
    }
}

impl Engine for WellMixed {
    fn counts(&self) -> &[u64] {
        match self {
            WellMixed::Agents(e) => e.counts(),
            WellMixed::Counts(e) => e.counts(),
        }
    }

    fn step<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        match self {
            WellMixed::Agents(e) => e.step(rng),
            WellMixed::Counts(e) => e.step(rng),
        }
    }
}

/// `p_j` for the global fractions of `counts`.
fn commit_probabilities(model: &Model, counts: &[u64], dancing: &mut [f64], p: &mut [f64]) {
    let n: u64 = counts.iter().sum();
    for (f, &c) in dancing.iter_mut().zip(&counts[1..]) {
        *f = c as f64 / n as f64;
    }
    model.commit_probabilities(dancing, p);
}

#[cfg(test)]
mod tests;
