#![warn(missing_docs)]
//! The decision rule of kilobee: a simplified List–Elsholtz–Seeley model of scout
//! bees choosing a nest site, shared by every level of realism.
//!
//! This crate holds data and pure functions only: no randomness, no I/O. Engines
//! (mean field, well mixed, and the spatial levels) take a validated [`Model`] and
//! a [`Swarm`] and report counts or fractions, which the [`observables`] and
//! [`stats`] modules turn into consensus values, outcome classes and stationary
//! statistics.
//!
//! - [`Model`]: sites (quality, discovery), interdependence lambda, dance variant.
//! - [`Swarm`]: number of agents and the initial state counts.
//! - [`observables`]: consensus `Q` for the best site and the outcome of a time point.
//! - [`stats`]: streaming stationary statistics, mergeable in a fixed order.
//!
//! # Example
//!
//! ```
//! use kilobee_model::{Dance, Model, Site};
//!
//! let model = Model::new(
//!     vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)],
//!     0.6,
//!     Dance::Geometric,
//! )?;
//! // An uncommitted agent that sees 20% dancing for site 1 and 40% for site 2:
//! let mut p = [0.0; 2];
//! model.commit_probabilities(&[0.2, 0.4], &mut p);
//! assert!((p[0] - (0.4 * 0.3 + 0.6 * 0.2)).abs() < 1e-15);
//! assert_eq!(model.best_site(), 2);
//! # Ok::<(), kilobee_model::ParamError>(())
//! ```

mod error;
mod model;
pub mod observables;
pub mod stats;
mod swarm;

pub use error::ParamError;
pub use model::{Dance, MAX_FIXED_QUALITY, MAX_SITES, Model, Site};
pub use observables::{Outcome, consensus};
pub use swarm::Swarm;
