//! Heat maps: values on a grid drawn as coloured cells with a colour bar,
//! plus optional line series on top.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::PlotError;
use crate::canvas::{Draw, WIDTH, axes, frame, legend, save};
use crate::colour::Scale;
use crate::font::FAMILY;
use crate::series::{Series, draw_series};

/// Values on a grid, drawn as coloured cells with a colour bar, plus optional
/// line series on top (for example a crossover curve).
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap {
    /// Caption above the map; also names the map in [`PlotError::Empty`].
    pub title: String,
    /// Label under the horizontal axis (the quantity along `x`).
    pub x_label: String,
    /// Label beside the vertical axis (the quantity along `y`).
    pub y_label: String,
    /// Label of the colour bar.
    pub value_label: String,
    /// Cell centres along x (increasing), one per column of `values`. Cell
    /// edges lie midway between centres; the outer cells are as wide as their
    /// neighbours, and a lone cell is 1 wide. The axis spans the edges.
    pub x: Vec<f64>,
    /// Cell centres along y (increasing), one per row of `values`; edges as
    /// for `x`.
    pub y: Vec<f64>,
    /// `values[iy][ix]`: `y.len()` rows of `x.len()` values. Non-finite values
    /// leave their cell blank and do not count towards the colour range.
    pub values: Vec<Vec<f64>>,
    /// How values map to colours; the colour bar spans the finite values
    /// (symmetric about 0 for [`Scale::Diverging`]).
    pub scale: Scale,
    /// Lines drawn over the cells in the map's coordinates (for example a
    /// crossover curve), with a legend in the lower right; empty for none.
    pub overlay: Vec<Series>,
}

/// Cell edges from centres: midpoints, with the outer cells as wide as their neighbours.
fn edges(c: &[f64]) -> Vec<f64> {
    if c.len() == 1 {
        return vec![c[0] - 0.5, c[0] + 0.5];
    }
    let mut e = vec![c[0] - 0.5 * (c[1] - c[0])];
    e.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    e.push(c[c.len() - 1] + 0.5 * (c[c.len() - 1] - c[c.len() - 2]));
    e
}

impl Heatmap {
    fn value_range(&self) -> Result<(f64, f64), PlotError> {
        let finite = self.values.iter().flatten().copied().filter(|v| v.is_finite());
        let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        if !lo.is_finite() || self.x.is_empty() || self.y.is_empty() {
            return Err(PlotError::Empty(self.title.clone()));
        }
        if self.values.len() != self.y.len() || self.values.iter().any(|r| r.len() != self.x.len()) {
            return Err(PlotError::Empty(format!(
                "{}: values are not {} x {}",
                self.title,
                self.y.len(),
                self.x.len()
            )));
        }
        Ok(self.scale.range(lo, hi))
    }

    /// The colour bar from `lo` to `hi`, labelled, on `area`.
    fn colour_bar<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, lo: f64, hi: f64) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let mut bar = ChartBuilder::on(area)
            .margin_top(62)
            .margin_bottom(70)
            .margin_right(10)
            .y_label_area_size(75)
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(e)?;
        let steps = 100;
        bar.draw_series((0..steps).map(|i| {
            let (a, b) = (lo + (hi - lo) * i as f64 / steps as f64, lo + (hi - lo) * (i + 1) as f64 / steps as f64);
            let c = self.scale.colour(0.5 * (a + b), lo, hi);
            Rectangle::new([(0.0, a), (1.0, b)], RGBColor(c.0, c.1, c.2).filled())
        }))
        .map_err(e)?;
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(&self.value_label)
            .label_style((FAMILY, 14))
            .axis_desc_style((FAMILY, 16))
            .draw()
            .map_err(e)
    }

    /// Writes `stem.svg` and `stem.png`.
    ///
    /// # Errors
    ///
    /// When no value is finite, the grid and values disagree, or a file
    /// cannot be written.
    pub fn save(&self, stem: impl AsRef<Path>) -> Result<(PathBuf, PathBuf), PlotError> {
        save(self, stem.as_ref())
    }
}

impl Draw for Heatmap {
    fn check(&self) -> Result<(), PlotError> {
        self.value_range().map(|_| ())
    }

    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let (lo, hi) = self.value_range().map_err(|e| e.to_string())?;
        root.fill(&WHITE).map_err(e)?;
        let (left, right) = root.split_horizontally(WIDTH - 150);
        let (xe, ye) = (edges(&self.x), edges(&self.y));
        let mut chart = frame(&left, &self.title, xe[0]..xe[xe.len() - 1], ye[0]..ye[ye.len() - 1])?;
        axes(&mut chart, &self.x_label, &self.y_label, false)?;
        let cells = (0..self.y.len()).flat_map(|iy| (0..self.x.len()).map(move |ix| (ix, iy)));
        chart
            .draw_series(cells.filter(|&(ix, iy)| self.values[iy][ix].is_finite()).map(|(ix, iy)| {
                let c = self.scale.colour(self.values[iy][ix], lo, hi);
                Rectangle::new([(xe[ix], ye[iy]), (xe[ix + 1], ye[iy + 1])], RGBColor(c.0, c.1, c.2).filled())
            }))
            .map_err(e)?;
        for s in &self.overlay {
            draw_series(&mut chart, s)?;
        }
        if !self.overlay.is_empty() {
            legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        }
        self.colour_bar(&right, lo, hi)?;
        root.present().map_err(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::series::Style;

    #[test]
    fn heatmap_cells_use_the_scale_and_bad_grids_are_refused() {
        let dir = std::env::temp_dir().join(format!("kilobee-heat-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let x: Vec<f64> = (0..5).map(|i| i as f64 * 0.1).collect();
        let y: Vec<f64> = (0..4).map(|i| i as f64 * 0.3).collect();
        let values: Vec<Vec<f64>> = y.iter().map(|&b| x.iter().map(|&a| a - b).collect()).collect();
        let map = Heatmap {
            title: "Q".into(),
            x_label: "pi".into(),
            y_label: "lambda".into(),
            value_label: "Q".into(),
            x,
            y,
            values,
            scale: Scale::Diverging,
            overlay: vec![
                Series::new("lambda*", (0, 0, 0), vec![(0.0, 0.0, 0.0), (0.4, 0.4, 0.0)]).with_style(Style::Line),
            ],
        };
        let (_, png) = map.save(dir.join("q")).unwrap();
        let img = image::open(&png).unwrap().to_rgb8();
        // The most negative cell (-0.9) is the scale's full blue.
        let c = Scale::Diverging.colour(-0.9, -0.9, 0.4);
        assert_eq!(c, (33, 102, 172));
        assert!(img.pixels().any(|p| p.0 == [c.0, c.1, c.2]));
        let bad = Heatmap { values: vec![vec![0.0; 2]], ..map };
        assert!(matches!(bad.save(dir.join("bad")), Err(PlotError::Empty(_))));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn edges_lie_between_centres_and_widen_the_outer_cells() {
        assert_eq!(edges(&[0.0, 1.0, 3.0]), vec![-0.5, 0.5, 2.0, 4.0]);
        assert_eq!(edges(&[2.0]), vec![1.5, 2.5]);
    }
}
