//! Line figures: series of `(x, y, error)` points on linear axes, with error
//! bars and a legend placed where it hides the fewest points.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::PlotError;
use crate::canvas::{Draw, axes, frame, legend, save};
use crate::series::{Series, draw_series};

/// A figure: labelled axes and a legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Caption above the plot; also names the figure in [`PlotError::Empty`].
    pub title: String,
    /// Label under the horizontal axis (the swept or time axis, with units).
    pub x_label: String,
    /// Label beside the vertical axis (the plotted quantity, with units).
    pub y_label: String,
    /// The lines, drawn in order with their error bars, one legend entry each.
    /// The axes span every finite point and its bar, padded by 5% on each side;
    /// the legend goes in the corner that hides the fewest points.
    pub series: Vec<Series>,
}

/// A closed interval `(low, high)` of an axis.
type Range = (f64, f64);

impl Figure {
    fn bounds(&self) -> Result<(Range, Range), PlotError> {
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

    /// The corner whose box (a third of the width, a legend's height) covers
    /// the fewest points: the legend goes there (upper left on ties).
    fn emptiest_corner(&self, ((x0, x1), (y0, y1)): (Range, Range)) -> SeriesLabelPosition {
        let height = (0.06 * (self.series.len() as f64 + 1.0)).min(0.9);
        let (w, h) = ((x1 - x0) / 3.0, (y1 - y0) * height);
        let count = |left: bool, upper: bool| {
            let xs = if left { (x0, x0 + w) } else { (x1 - w, x1) };
            let ys = if upper { (y1 - h, y1) } else { (y0, y0 + h) };
            self.series
                .iter()
                .flat_map(|s| &s.points)
                .filter(|p| p.0 >= xs.0 && p.0 <= xs.1 && p.1 >= ys.0 && p.1 <= ys.1)
                .count()
        };
        [
            (SeriesLabelPosition::UpperLeft, count(true, true)),
            (SeriesLabelPosition::UpperRight, count(false, true)),
            (SeriesLabelPosition::LowerRight, count(false, false)),
            (SeriesLabelPosition::LowerLeft, count(true, false)),
        ]
        .into_iter()
        .min_by_key(|c| c.1)
        .map_or(SeriesLabelPosition::UpperLeft, |c| c.0)
    }

    /// Writes `stem.svg` and `stem.png`.
    ///
    /// # Errors
    ///
    /// When there is nothing finite to plot or a file cannot be written.
    pub fn save(&self, stem: impl AsRef<Path>) -> Result<(PathBuf, PathBuf), PlotError> {
        save(self, stem.as_ref())
    }
}

impl Draw for Figure {
    fn check(&self) -> Result<(), PlotError> {
        self.bounds().map(|_| ())
    }

    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let ((x0, x1), (y0, y1)) = self.bounds().map_err(|e| e.to_string())?;
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = frame(&root, &self.title, x0..x1, y0..y1)?;
        axes(&mut chart, &self.x_label, &self.y_label, true)?;
        for s in &self.series {
            draw_series(&mut chart, s)?;
            let colour = s.rgb();
            let bars = s.points.iter().filter(|p| p.2.is_finite() && p.2 > 0.0);
            chart
                .draw_series(
                    bars.map(|&(x, y, e)| PathElement::new(vec![(x, y - e), (x, y + e)], colour.stroke_width(1))),
                )
                .map_err(|e| e.to_string())?;
        }
        legend(&mut chart, self.emptiest_corner(((x0, x1), (y0, y1))))?;
        root.present().map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::canvas::{HEIGHT, WIDTH};
    use crate::colour::state_colour;

    #[test]
    fn writes_svg_and_png_with_text() {
        let dir = std::env::temp_dir().join(format!("kilobee-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fig = Figure {
            title: "Stationary fractions".into(),
            x_label: "lambda".into(),
            y_label: "fraction".into(),
            series: (0..3)
                .map(|j| {
                    Series::new(
                        format!("f_{j}"),
                        state_colour(j),
                        (0..10).map(|i| (i as f64 / 10.0, 0.1 * j as f64 + 0.02 * i as f64, 0.01)).collect(),
                    )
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

    #[test]
    fn the_legend_avoids_the_data() {
        let fig = |pts: Vec<(f64, f64, f64)>| Figure {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            series: vec![Series::new("a", (0, 0, 0), pts)],
        };
        let corner = |f: &Figure| format!("{:?}", f.emptiest_corner(f.bounds().unwrap()));
        // A falling line fills the upper left and lower right.
        let falling = fig((0..=20).map(|i| (i as f64, 20.0 - i as f64, 0.0)).collect());
        assert_eq!(corner(&falling), "UpperRight");
        let rising = fig((0..=20).map(|i| (i as f64, i as f64, 0.0)).collect());
        assert_eq!(corner(&rising), "UpperLeft");
    }
}
