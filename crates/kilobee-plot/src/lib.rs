#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

mod canvas;
mod colour;
mod font;
mod heatmap;
mod line;
mod series;
mod table;

pub use colour::{Colour, Scale, lighten, state_colour};
pub use heatmap::Heatmap;
pub use line::Figure;
pub use series::{Series, Style};
pub use table::{TableError, figure_from_table};

use std::path::PathBuf;

use thiserror::Error;

/// Why a figure could not be made.
#[derive(Debug, Error)]
pub enum PlotError {
    /// Drawing or saving the file at the path failed; the message says why.
    #[error("drawing {0}: {1}")]
    Draw(PathBuf, String),
    /// Nothing to draw: no finite point or value, an empty grid, or heat-map
    /// values whose shape does not match the grid. Names the figure by its
    /// title. Nothing is written.
    #[error("nothing to plot: {0}")]
    Empty(String),
}
