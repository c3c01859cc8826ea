#![warn(missing_docs)]
//! Stochastic engines of kilobee: swarms of agents that follow the decision rule
//! step by step, synchronously (every agent updates from the state at time t).
//!
//! - [`Engine`]: the interface every stochastic level implements: current counts
//!   per state, and one step given a random stream.
//! - Random numbers come from `kilobee_random::stream` (shared with the
//!   emulator), derived from `(seed, task, stream)`.
//! - [`well_mixed`]: every agent sees the global fractions; per-agent
//!   ([`well_mixed::Agents`], the readable reference) and aggregated on counts
//!   ([`well_mixed::Counts`], cost per step independent of N).
//! - [`quenched`]: agents at fixed positions that see only their neighbours.
//!
//! # Example
//!
//! ```
//! use kilobee_model::{Dance, Model, Site, Swarm};
//! use kilobee_random::stream;
//! use kilobee_swarm::{Engine, well_mixed::Counts};
//!
//! let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Geometric)?;
//! let swarm = Swarm::new(1_000_000_000, vec![0, 500_000_000, 500_000_000], 2)?;
//! let mut engine = Counts::new(&model, &swarm);
//! let mut rng = stream::rng(7, 0, stream::DYNAMICS);
//! for _ in 0..100 {
//!     engine.step(&mut rng);
//! }
//! assert_eq!(engine.counts().iter().sum::<u64>(), 1_000_000_000);
//! # Ok::<(), kilobee_model::ParamError>(())
//! ```

mod engine;
pub mod quenched;
pub mod well_mixed;

pub use engine::Engine;

use kilobee_model::{Dance, Model, Swarm};

/// Per-agent initial states: agent i gets the state of its rank in
/// `swarm.initial()`, and dancers a fresh dance (`q_j` steps left, fixed dances
/// only; empty for geometric ones).
pub(crate) fn initial_states(model: &Model, swarm: &Swarm) -> (Vec<u8>, Vec<u32>) {
    let site = swarm.states_by_rank();
    let remaining = match model.dance() {
        Dance::Fixed => site.iter().map(|&s| if s == 0 { 0 } else { model.quality(s as usize) as u32 }).collect(),
        Dance::Geometric => Vec::new(),
    };
    (site, remaining)
}
