//! Figures of kilobee: line plots with error bars and heat maps, written as SVG and PNG.
//!
//! Text is drawn with DejaVu Sans compiled into the binary ([`kilobee_font`],
//! registered with plotters' `ab_glyph` backend), so figures need no system
//! fonts.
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

mod table;

pub use table::{TableError, figure_from_table};

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;
use thiserror::Error;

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
    pub label: String,
    pub colour: Colour,
    pub points: Vec<(f64, f64, f64)>,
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
}

/// `colour` mixed with white: `amount` 0 keeps it, 1 gives white (shades of
/// one state for several parameter values).
pub fn lighten(colour: Colour, amount: f64) -> Colour {
    let a = amount.clamp(0.0, 1.0);
    let mix = |c: u8| (c as f64 + (255.0 - c as f64) * a).round() as u8;
    (mix(colour.0), mix(colour.1), mix(colour.2))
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
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, kilobee_font::FONT);
    });
}

const WIDTH: u32 = 960;
const HEIGHT: u32 = 640;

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
    fn emptiest_corner(&self, ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64))) -> SeriesLabelPosition {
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
            let line: Vec<(f64, f64)> =
                s.points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()).map(|p| (p.0, p.1)).collect();
            draw_series(&mut chart, s, &line, colour)?;
            let bars = s.points.iter().filter(|p| p.2.is_finite() && p.2 > 0.0);
            chart
                .draw_series(
                    bars.map(|&(x, y, e)| PathElement::new(vec![(x, y - e), (x, y + e)], colour.stroke_width(1))),
                )
                .map_err(|e| e.to_string())?;
        }
        let corner = self.emptiest_corner(((x0, x1), (y0, y1)));
        chart
            .configure_series_labels()
            .position(corner)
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
        self.bounds()?;
        save_with(stem.as_ref(), |root| self.draw(root), |root| self.draw(root))
    }
}

type Chart<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;

fn draw_series<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    s: &Series,
    line: &[(f64, f64)],
    colour: RGBColor,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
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

/// Draws a figure twice (SVG, then an RGB buffer saved as PNG).
fn save_with(
    stem: &Path,
    svg_draw: impl FnOnce(DrawingArea<SVGBackend<'_>, plotters::coord::Shift>) -> Result<(), String>,
    png_draw: impl FnOnce(DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), String>,
) -> Result<(PathBuf, PathBuf), PlotError> {
    register();
    let svg = with_suffix(stem, "svg");
    let png = with_suffix(stem, "png");
    svg_draw(SVGBackend::new(&svg, (WIDTH, HEIGHT)).into_drawing_area())
        .map_err(|e| PlotError::Draw(svg.clone(), e))?;
    let mut buf = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
    png_draw(BitMapBackend::with_buffer(&mut buf, (WIDTH, HEIGHT)).into_drawing_area())
        .map_err(|e| PlotError::Draw(png.clone(), e))?;
    let img = image::RgbImage::from_raw(WIDTH, HEIGHT, buf)
        .ok_or_else(|| PlotError::Draw(png.clone(), "buffer size".into()))?;
    img.save(&png).map_err(|e| PlotError::Draw(png.clone(), e.to_string()))?;
    Ok((svg, png))
}

/// `stem.ext`, keeping any dots already in the stem's name.
fn with_suffix(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// How values map to colours in a [`Heatmap`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Dark blue (low) to yellow (high), viridis-like.
    Sequential,
    /// Blue (negative), white (0), red (positive): for signed quantities
    /// such as the consensus Q, whose sign is the question.
    Diverging,
}

/// Values on a grid, drawn as coloured cells with a colour bar, plus optional
/// line series on top (for example a crossover curve).
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Label of the colour bar.
    pub value_label: String,
    /// Cell centres along x and y (increasing).
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// `values[iy][ix]`.
    pub values: Vec<Vec<f64>>,
    pub scale: Scale,
    pub overlay: Vec<Series>,
}

fn interpolate(stops: &[(f64, Colour)], t: f64) -> Colour {
    let t = t.clamp(0.0, 1.0);
    let k = stops.iter().position(|s| s.0 >= t).unwrap_or(stops.len() - 1).max(1);
    let ((t0, a), (t1, b)) = (stops[k - 1], stops[k]);
    let u = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
    let mix = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * u).round() as u8;
    (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

impl Scale {
    /// The colour of `v` for values spanning `lo..hi`.
    pub fn colour(self, v: f64, lo: f64, hi: f64) -> Colour {
        match self {
            Scale::Sequential => {
                const VIRIDIS: [(f64, Colour); 5] = [
                    (0.0, (68, 1, 84)),
                    (0.25, (59, 82, 139)),
                    (0.5, (33, 145, 140)),
                    (0.75, (94, 201, 98)),
                    (1.0, (253, 231, 37)),
                ];
                interpolate(&VIRIDIS, if hi > lo { (v - lo) / (hi - lo) } else { 0.5 })
            }
            Scale::Diverging => {
                const SPLIT: [(f64, Colour); 3] = [(0.0, (33, 102, 172)), (0.5, (247, 247, 247)), (1.0, (178, 24, 43))];
                let m = lo.abs().max(hi.abs());
                interpolate(&SPLIT, if m > 0.0 { 0.5 + 0.5 * v / m } else { 0.5 })
            }
        }
    }

    fn range(self, lo: f64, hi: f64) -> (f64, f64) {
        match self {
            Scale::Sequential if hi > lo => (lo, hi),
            Scale::Sequential => (lo - 0.5, hi + 0.5),
            Scale::Diverging => {
                let m = lo.abs().max(hi.abs()).max(1e-12);
                (-m, m)
            }
        }
    }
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

    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, plotters::coord::Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let (lo, hi) = self.value_range().map_err(|e| e.to_string())?;
        root.fill(&WHITE).map_err(e)?;
        let (left, right) = root.split_horizontally(WIDTH - 150);
        let (xe, ye) = (edges(&self.x), edges(&self.y));
        let mut chart = ChartBuilder::on(&left)
            .caption(&self.title, (FAMILY, 26))
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(xe[0]..xe[xe.len() - 1], ye[0]..ye[ye.len() - 1])
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style((FAMILY, 16))
            .axis_desc_style((FAMILY, 18))
            .draw()
            .map_err(e)?;
        let cells = (0..self.y.len()).flat_map(|iy| (0..self.x.len()).map(move |ix| (ix, iy)));
        chart
            .draw_series(cells.filter(|&(ix, iy)| self.values[iy][ix].is_finite()).map(|(ix, iy)| {
                let c = self.scale.colour(self.values[iy][ix], lo, hi);
                Rectangle::new([(xe[ix], ye[iy]), (xe[ix + 1], ye[iy + 1])], RGBColor(c.0, c.1, c.2).filled())
            }))
            .map_err(e)?;
        for s in &self.overlay {
            let colour = RGBColor(s.colour.0, s.colour.1, s.colour.2);
            let line: Vec<(f64, f64)> =
                s.points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()).map(|p| (p.0, p.1)).collect();
            draw_series(&mut chart, s, &line, colour)?;
        }
        if !self.overlay.is_empty() {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font((FAMILY, 16))
                .draw()
                .map_err(e)?;
        }
        let mut bar = ChartBuilder::on(&right)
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
            .map_err(e)?;
        root.present().map_err(e)
    }

    /// Writes `stem.svg` and `stem.png`.
    ///
    /// # Errors
    ///
    /// When no value is finite, the grid and values disagree, or a file
    /// cannot be written.
    pub fn save(&self, stem: impl AsRef<Path>) -> Result<(PathBuf, PathBuf), PlotError> {
        self.value_range()?;
        save_with(stem.as_ref(), |root| self.draw(root), |root| self.draw(root))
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
        assert_eq!(Scale::Diverging.colour(0.0, -1.0, 1.0), (247, 247, 247));
        assert_eq!(Scale::Sequential.colour(1.0, 0.0, 1.0), (253, 231, 37));
        let bad = Heatmap { values: vec![vec![0.0; 2]], ..map };
        assert!(matches!(bad.save(dir.join("bad")), Err(PlotError::Empty(_))));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
