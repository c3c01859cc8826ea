#![warn(missing_docs)]
//! Figures of kilobee: line plots with error bars and heat maps, written as SVG and PNG.
//!
//! Text is drawn with DejaVu Sans compiled into the binary ([`kilobee_font`],
//! registered with plotters' `ab_glyph` backend), so figures need no system
//! fonts.
//!
//! One file per job: `line` (line figures), `heatmap` (heat maps), `series`
//! (what a line holds and how it is drawn), `colour` (state colours, shades,
//! value scales), `canvas` (size, axes, legend, the SVG and PNG files),
//! `font` (the bundled font), `table` (figures from sweep tables).
//!
//! # Example
//!
//! ```no_run
//! use kilobee_plot::{Figure, Series, state_colour};
//!
//! let fig = Figure {
//!     title: "Stationary fractions".into(),
//!     x_label: "interdependence lambda".into(),
//!     y_label: "fraction of robots".into(),
//!     series: vec![Series::new("f_2 (site 2)", state_colour(2), vec![(0.0, 0.4, 0.05), (0.9, 0.8, 0.02)])],
//! };
//! fig.save("fig")?; // fig.svg and fig.png
//! # Ok::<(), kilobee_plot::PlotError>(())
//! ```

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
