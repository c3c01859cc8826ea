//! Line series: what one line of a figure holds, how it is drawn, and the
//! drawing itself (shared by line figures and heat-map overlays).

use plotters::prelude::*;

use crate::canvas::Chart;
use crate::colour::Colour;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Style {
    /// Line through markers (measurements joined).
    #[default]
    LinePoints,
    /// Line only (a theory curve or a dense trajectory).
    Line,
    /// Markers only.
    Points,
    /// Dashed line only (a reference law).
    Dashed,
}

/// One line: `(x, y, error)` points, drawn with error bars of +- error.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Text of the series' legend entry.
    pub label: String,
    /// Colour of the line, markers and error bars.
    pub colour: Colour,
    /// `(x, y, error)`, joined in the order given. Points with a non-finite x
    /// or y are skipped; a bar of +- error is drawn where the error is finite
    /// and above 0 (NaN for none). Heat-map overlays draw no bars.
    pub points: Vec<(f64, f64, f64)>,
    /// How the points are drawn; [`Style::LinePoints`] from [`Series::new`].
    pub style: Style,
}

impl Series {
    /// A line through markers.
    pub fn new(label: impl Into<String>, colour: Colour, points: Vec<(f64, f64, f64)>) -> Self {
        Series { label: label.into(), colour, points, style: Style::LinePoints }
    }

    /// The same series drawn in `style`.
    pub fn with_style(mut self, style: Style) -> Self {
        self.style = style;
        self
    }

    /// The colour as plotters takes it.
    pub(crate) fn rgb(&self) -> RGBColor {
        RGBColor(self.colour.0, self.colour.1, self.colour.2)
    }
}

/// Draws `s` (its finite points, no error bars) in its style, with its legend entry.
pub(crate) fn draw_series<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, s: &Series) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let colour = s.rgb();
    let line: Vec<(f64, f64)> =
        s.points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()).map(|p| (p.0, p.1)).collect();
    let width = 2;
    match s.style {
        Style::Points => {
            chart
                .draw_series(line.iter().map(|&(x, y)| Circle::new((x, y), 3, colour.filled())))
                .map_err(e)?
                .label(&s.label)
                .legend(move |(x, y)| Circle::new((x + 10, y), 3, colour.filled()));
        }
        Style::Dashed => {
            chart
                .draw_series(DashedLineSeries::new(line.iter().copied(), 8, 5, colour.stroke_width(width)))
                .map_err(e)?
                .label(&s.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(width)));
        }
        Style::Line | Style::LinePoints => {
            chart
                .draw_series(LineSeries::new(line.iter().copied(), colour.stroke_width(width)))
                .map_err(e)?
                .label(&s.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(width)));
            if s.style == Style::LinePoints {
                chart.draw_series(line.iter().map(|&(x, y)| Circle::new((x, y), 3, colour.filled()))).map_err(e)?;
            }
        }
    }
    Ok(())
}
