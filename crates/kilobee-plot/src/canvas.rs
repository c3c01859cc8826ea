//! The canvas every figure is drawn on: its size, the frame of titled and
//! labelled axes, the legend box, and the two files (SVG, PNG) it is saved as.

use std::ops::Range;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::PlotError;
use crate::font::{FAMILY, register};

pub(crate) const WIDTH: u32 = 960;
pub(crate) const HEIGHT: u32 = 640;

/// A chart with linear axes.
pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A titled chart over `x` and `y` on `area`, room left for tick labels.
pub(crate) fn frame<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    x: Range<f64>,
    y: Range<f64>,
) -> Result<Chart<'a, DB>, String>
where
    DB::ErrorType: 'static,
{
    ChartBuilder::on(area)
        .caption(title, (FAMILY, 26))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x, y)
        .map_err(|e| e.to_string())
}

/// Ticks and axis labels, with grid lines when `grid`.
pub(crate) fn axes<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    x_label: &str,
    y_label: &str,
    grid: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let mut mesh = chart.configure_mesh();
    if !grid {
        mesh.disable_mesh();
    }
    mesh.x_desc(x_label)
        .y_desc(y_label)
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 18))
        .draw()
        .map_err(|e| e.to_string())
}

/// The legend of the chart's labelled series, boxed, at `position`.
pub(crate) fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    position: SeriesLabelPosition,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, 16))
        .draw()
        .map_err(|e| e.to_string())
}

/// What can be drawn on a canvas: a line figure or a heat map.
pub(crate) trait Draw {
    /// Whether there is anything to draw.
    fn check(&self) -> Result<(), PlotError>;

    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static;
}

/// Draws `plot` twice (SVG, then an RGB buffer saved as PNG), as `stem.svg`
/// and `stem.png`.
pub(crate) fn save(plot: &impl Draw, stem: &Path) -> Result<(PathBuf, PathBuf), PlotError> {
    plot.check()?;
    register();
    let svg = with_suffix(stem, "svg");
    let png = with_suffix(stem, "png");
    plot.draw(SVGBackend::new(&svg, (WIDTH, HEIGHT)).into_drawing_area())
        .map_err(|e| PlotError::Draw(svg.clone(), e))?;
    let mut buf = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
    plot.draw(BitMapBackend::with_buffer(&mut buf, (WIDTH, HEIGHT)).into_drawing_area())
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
