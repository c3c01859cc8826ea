#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

pub mod columns;
pub mod input;
pub mod led;
pub mod limits;
pub mod output;
pub mod row;
pub mod trajectory;

pub use led::Led;
pub use output::{AtomicFile, OutputDir};
pub use row::Row;
