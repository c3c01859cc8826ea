#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

/// The arena, its positions and random placement ([`Arena`], [`PlacementError`], [`Point`]).
pub mod arena;
mod cells;
mod csr;

pub use arena::{Arena, PlacementError, Point};
pub use cells::CellList;
pub use csr::Csr;
