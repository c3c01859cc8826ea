#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

mod avr;
pub mod call;
mod cc;
pub mod compile;
mod deps;
mod error;
pub mod motors;
pub mod program;

pub use error::KilolibError;
