#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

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
