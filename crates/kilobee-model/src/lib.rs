#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

mod error;
mod model;
pub mod observables;
pub mod stats;
mod swarm;

pub use error::{ParamError, VALUE_EXCERPT, short_numbers, shown};
pub use model::{Dance, MAX_FIXED_QUALITY, MAX_SITES, Model, Site};
pub use observables::{Outcome, consensus};
pub use swarm::Swarm;
