#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

pub mod analyse;
mod error;
pub mod files;
pub mod fingerprint;
pub mod host;
pub mod kilobots;
pub mod mixed;
pub mod mutants;
pub mod output;
pub mod percolation;
pub mod program;
pub mod record;
pub mod run;
pub mod scenario;
pub mod sweep;
pub mod table;

pub use error::RunError;
pub use record::{Recorder, Replicate, Wants};
pub use run::{Run, Summary};
pub use scenario::{Level, Overrides, Scenario, ScenarioError};

/// The kilobee version written into every output.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
