//! Figures of kilobee: line plots with error bars, written as SVG and PNG.
//!
//! Text is drawn with DejaVu Sans compiled into the binary (registered with
//! plotters' `ab_glyph` backend), so figures need no system fonts.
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
//!     series: vec![Series { label: "f_2 (site 2)".into(), colour: state_colour(2), points: vec![(0.0, 0.4, 0.05), (0.9, 0.8, 0.02)] }],
//! };
//! fig.save("fig")?; // fig.svg and fig.png
//! # Ok::<(), kilobee_plot::PlotError>(())
//! ```

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;
use thiserror::Error;

const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

/// Why a figure could not be made.
#[derive(Debug, Error)]
pub enum PlotError {
    #[error("drawing {0}: {1}")]
    Draw(PathBuf, String),
    #[error("nothing to plot: {0}")]
    Empty(String),
}

/// An RGB colour.
pub type Colour = (u8, u8, u8);

/// The study's colours: state 0 (uncommitted) red, site 1 green, site 2 blue;
/// further sites and the consensus in other distinct colours.
pub fn state_colour(state: usize) -> Colour {
    match state {
        0 => (214, 39, 40),
        1 => (44, 160, 44),
        2 => (31, 119, 180),
        3 => (255, 127, 14),
        4 => (148, 103, 189),
        _ => (60, 60, 60),
    }
}

/// One line: `(x, y, error)` points, drawn with error bars of +- error.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub colour: Colour,
    pub points: Vec<(f64, f64, f64)>,
}

/// A figure: labelled axes and a legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

fn register() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is compiled in and known to be valid.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

const WIDTH: u32 = 960;
const HEIGHT: u32 = 640;

impl Figure {
    fn bounds(&self) -> Result<((f64, f64), (f64, f64)), PlotError> {
        let pts: Vec<&(f64, f64, f64)> =
            self.series.iter().flat_map(|s| &s.points).filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
        if pts.is_empty() {
            return Err(PlotError::Empty(self.title.clone()));
        }
        let err = |p: &(f64, f64, f64)| if p.2.is_finite() { p.2.abs() } else { 0.0 };
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for p in pts {
            x0 = x0.min(p.0);
            x1 = x1.max(p.0);
            y0 = y0.min(p.1 - err(p));
            y1 = y1.max(p.1 + err(p));
        }
        let pad = |a: f64, b: f64| if b > a { (b - a) * 0.05 } else { 0.5 };
        Ok(((x0 - pad(x0, x1), x1 + pad(x0, x1)), (y0 - pad(y0, y1), y1 + pad(y0, y1))))
    }

    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, plotters::coord::Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let ((x0, x1), (y0, y1)) = self.bounds().map_err(|e| e.to_string())?;
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, (FAMILY, 26))
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style((FAMILY, 16))
            .axis_desc_style((FAMILY, 18))
            .draw()
            .map_err(|e| e.to_string())?;
        for s in &self.series {
            let colour = RGBColor(s.colour.0, s.colour.1, s.colour.2);
            let line: Vec<(f64, f64)> = s.points.iter().map(|p| (p.0, p.1)).collect();
            chart
                .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(&s.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
            chart
                .draw_series(line.iter().map(|&(x, y)| Circle::new((x, y), 3, colour.filled())))
                .map_err(|e| e.to_string())?;
            let bars = s.points.iter().filter(|p| p.2.is_finite() && p.2 > 0.0);
            chart
                .draw_series(
                    bars.map(|&(x, y, e)| PathElement::new(vec![(x, y - e), (x, y + e)], colour.stroke_width(1))),
                )
                .map_err(|e| e.to_string())?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FAMILY, 16))
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())
    }

    /// Writes `stem.svg` and `stem.png`.
    ///
    /// # Errors
    ///
    /// When there is nothing finite to plot or a file cannot be written.
    pub fn save(&self, stem: impl AsRef<Path>) -> Result<(PathBuf, PathBuf), PlotError> {
        register();
        self.bounds()?;
        let stem = stem.as_ref();
        let svg = stem.with_extension("svg");
        let png = stem.with_extension("png");
        self.draw(SVGBackend::new(&svg, (WIDTH, HEIGHT)).into_drawing_area())
            .map_err(|e| PlotError::Draw(svg.clone(), e))?;
        let mut buf = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
        self.draw(BitMapBackend::with_buffer(&mut buf, (WIDTH, HEIGHT)).into_drawing_area())
            .map_err(|e| PlotError::Draw(png.clone(), e))?;
        let img = image::RgbImage::from_raw(WIDTH, HEIGHT, buf)
            .ok_or_else(|| PlotError::Draw(png.clone(), "buffer size".into()))?;
        img.save(&png).map_err(|e| PlotError::Draw(png.clone(), e.to_string()))?;
        Ok((svg, png))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_svg_and_png_with_text() {
        let dir = std::env::temp_dir().join(format!("kilobee-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fig = Figure {
            title: "Stationary fractions".into(),
            x_label: "lambda".into(),
            y_label: "fraction".into(),
            series: (0..3)
                .map(|j| Series {
                    label: format!("f_{j}"),
                    colour: state_colour(j),
                    points: (0..10).map(|i| (i as f64 / 10.0, 0.1 * j as f64 + 0.02 * i as f64, 0.01)).collect(),
                })
                .collect(),
        };
        let (svg, png) = fig.save(dir.join("fig")).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("Stationary fractions") && text.contains("f_2"));
        let img = image::open(&png).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (WIDTH, HEIGHT));
        // The site-2 blue is drawn somewhere.
        assert!(img.pixels().any(|p| p.0 == [31, 119, 180]));
        let empty = Figure { series: vec![], ..fig };
        assert!(matches!(empty.save(dir.join("none")), Err(PlotError::Empty(_))));
        if std::env::var_os("KILOBEE_KEEP_PLOT").is_none() {
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }
}
