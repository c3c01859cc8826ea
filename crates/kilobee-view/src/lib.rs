#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

pub mod browser;
pub mod page;
pub mod replay;
