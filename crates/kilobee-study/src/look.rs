//! How the study's figures look: line figures from their parts, the colours
//! of the levels, shades of one colour, numbers listed in captions.

use kilobee_plot::{Colour, Figure, Series};

/// A line figure.
pub(crate) fn figure(title: &str, x: &str, y: &str, series: Vec<Series>) -> Figure {
    Figure { title: title.into(), x_label: x.into(), y_label: y.into(), series }
}

/// Colours of the levels in figures that compare them.
pub(crate) fn level_colour(level: &str) -> Colour {
    match level {
        "kilobots" => (20, 20, 20),
        "well-mixed" => (255, 127, 14),
        "quenched" => (148, 103, 189),
        "mean-field" => (120, 120, 120),
        _ => (140, 86, 75),
    }
}

/// Numbers as a caption lists them: `0, 400, 800`.
pub(crate) fn list<T: std::fmt::Display>(values: &[T]) -> String {
    values.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(", ")
}

/// Lightening of the `i`-th of `n` shades (darkest first).
pub(crate) fn shade(i: usize, n: usize) -> f64 {
    if n <= 1 { 0.0 } else { 0.6 * i as f64 / (n - 1) as f64 }
}
