#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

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
