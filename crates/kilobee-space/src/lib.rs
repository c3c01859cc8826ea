#![warn(missing_docs)]
//! Space for the spatial levels of kilobee: where agents are and who is close.
//!
//! - [`Arena`]: a circular arena of radius R holding discs of diameter d, and
//!   random non-overlapping configurations by random sequential addition.
//! - [`CellList`]: fixed-radius neighbour search, O(N + pairs) per sweep.
//! - [`Csr`]: neighbour lists in compressed sparse row form, O(N + edges) memory.
//!
//! # Example
//!
//! ```
//! use kilobee_space::{Arena, Csr};
//!
//!
//! let arena = Arena::new(20.0, 3.3)?;
//! use rand::SeedableRng;
//! let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
//! let positions = arena.place(35, &mut rng)?;
//! let neighbours = Csr::within(&positions, 6.5);
//! assert_eq!(neighbours.len(), 35);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

/// The arena, its positions and random placement ([`Arena`], [`PlacementError`], [`Point`]).
pub mod arena;
mod cells;
mod csr;

pub use arena::{Arena, PlacementError, Point};
pub use cells::CellList;
pub use csr::Csr;
