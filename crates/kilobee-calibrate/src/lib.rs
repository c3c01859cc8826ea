#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

mod error;
pub mod format;
pub mod logs;
pub mod quantities;

pub use error::CalibrateError;
