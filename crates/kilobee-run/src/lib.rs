#![warn(missing_docs)]
//! Runs of kilobee: a scenario file in, tidy output files out, the same for
//! every level.
//!
//! - [`scenario`]: the TOML scenario format, validated into a typed [`Scenario`]
//!   (unknown keys are errors; every default is filled in and written back).
//! - [`run`](mod@run): replicates in parallel, each with its own random stream from
//!   `(seed, replicate)`, recorded as typed values ([`record`]) and handed
//!   back in replicate order, with the stationary [`Summary`].
//! - [`files`]: the records as CSV files, streamed to disk in bounded memory.
//! - [`kilobots`]: the emulated swarm of each replicate.
//! - [`fingerprint`]: what a directory of results was made from.
//! - [`output`]: files written under a temporary name and renamed when complete.
//! - [`percolation`](mod@percolation): network analyses of quenched configurations and their files.
//! - [`analyse`]: the same statistics for a time series file, including real robots' LED counts.
//! - [`sweep`]: axes over any parameter, point x replicate tasks persisted one by one, shards and merging.
//!
//! # Example
//!
//! ```
//! use kilobee_run::{Overrides, Scenario, Wants, files, run::run};
//!
//! let text = r#"
//!     level = "well-mixed"
//!     seed = 7
//!     replicates = 4
//!     [model]
//!     lambda = 0.6
//!     sites = [ { quality = 7, discovery = 0.3 }, { quality = 10, discovery = 0.3 } ]
//!     [time]
//!     steps = 100
//!     transient = 50
//! "#;
//! let scenario = Scenario::from_toml(text, "example.toml", &Overrides::default())?;
//! // Typed, in memory:
//! let result = run(&scenario, Wants::default(), &|| {})?;
//! assert_eq!(result.replicates.len(), 4);
//! assert_eq!(result.replicates[0].series.len(), 101); // steps 0..=100
//! assert_eq!(result.summary.stationary.mean.len(), 3);
//! // Or as CSV:
//! let mut csv = Vec::new();
//! let summary = files::write(&scenario, &mut files::Sinks::timeseries(&mut csv), &|| {})?;
//! assert_eq!(summary, result.summary);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod analyse;
mod error;
pub mod files;
pub mod fingerprint;
pub mod kilobots;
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
