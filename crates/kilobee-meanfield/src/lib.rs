#![warn(missing_docs)]
//! Mean field: Galla's deterministic equations for the expected fractions,
//!
//! ```text
//! df_j/dt = f_0 ((1 - lambda) pi_j + lambda f_j) - r_j f_j,   r_j = 1 / q_j,
//! ```
//!
//! one file per method:
//!
//! - [`dopri5`]: an adaptive Dormand–Prince 5(4) integrator for any ODE;
//! - [`ode`]: the equations above and their integration on a time grid;
//! - [`stationary`](mod@stationary): the physical, linearly stable stationary point for any k;
//! - [`stability`]: Jacobian eigenvalues (all real, via a secular equation);
//! - [`crossover`](mod@crossover): the lambda where the stationary consensus changes sign;
//! - [`phase`]: grids over (discovery, lambda) and crossover curves.
//!
//! # Example
//!
//! ```
//! use kilobee_meanfield::{crossover::crossover, stationary::stationary};
//! use kilobee_model::{Dance, Model, Site};
//!
//! let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.0, Dance::Geometric)?;
//! // Without imitation, f_j is proportional to pi_j q_j:
//! let s = stationary(&model);
//! assert!((s.f[2] / s.f[1] - 10.0 / 7.0).abs() < 1e-12);
//! assert!(s.consensus < 0.0 && s.stable);
//! // Enough imitation gives strong consensus for the better site:
//! let lambda_star = crossover(&model).lambda_star().unwrap();
//! assert!(stationary(&model.with_lambda(lambda_star + 0.01)?).consensus > 0.0);
//! # Ok::<(), kilobee_model::ParamError>(())
//! ```

pub mod crossover;
pub mod dopri5;
pub mod ode;
pub mod phase;
pub mod stability;
pub mod stationary;

pub use crossover::{Crossover, Regime, crossover};
pub use dopri5::{Dopri5, OdeError};
pub use ode::{IntegrateError, integrate, integrate_with};
pub use stationary::{Stationary, stationary};
