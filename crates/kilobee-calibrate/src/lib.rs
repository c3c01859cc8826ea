#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

pub mod bootstrap;
pub mod calibration;
mod error;
pub mod figures;
pub mod format;
pub mod logs;
pub mod loss;
pub mod optimiser;
pub mod quantities;
pub mod report;
pub mod simulate;

pub use calibration::{Calibration, DataSpec, Options, Progress, calibrate};
pub use error::CalibrateError;
pub use report::write;
