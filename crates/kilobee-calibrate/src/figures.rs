//! The calibration's figures, SVG and PNG through kilobee-plot: per-pair
//! message rates, the distribution of distance estimates and the loop
//! duration against the bytes a loop printed, each with the logs, the ideal
//! channel and the fitted robot model. A figure is drawn only when some data
//! set measured its quantity.

use std::path::Path;

use kilobee_format::output::OutputDir;
use kilobee_plot::{Colour, Figure, Series, Style, lighten, state_colour};

use crate::CalibrateError;
use crate::calibration::{Calibration, DataResult};
use crate::quantities::Quantity;

/// A short name of a data set for legends: its set-up's file name.
fn short(d: &DataResult) -> String {
    Path::new(&d.setup).file_stem().map_or_else(|| d.setup.clone(), |s| s.to_string_lossy().into_owned())
}

fn colour(i: usize) -> Colour {
    state_colour((i + 1) % 5)
}

/// Sorted values as `(fraction of values at or below, value)` points: the
/// value against its rank `(i + 0.5) / n`.
fn ranked(sorted: &[f64]) -> Vec<(f64, f64, f64)> {
    let n = sorted.len() as f64;
    sorted.iter().enumerate().map(|(i, &v)| ((i as f64 + 0.5) / n, v, f64::NAN)).collect()
}

/// The empirical CDF of sorted values, thinned to at most 200 steps.
fn cdf(sorted: &[f64]) -> Vec<(f64, f64, f64)> {
    let n = sorted.len();
    let mut pts: Vec<(f64, f64, f64)> = Vec::new();
    for (i, &v) in sorted.iter().enumerate() {
        if i + 1 < n && sorted[i + 1] == v {
            continue;
        }
        pts.push((v, (i + 1) as f64 / n as f64, f64::NAN));
    }
    let every = pts.len().div_ceil(200).max(1);
    pts.into_iter().enumerate().filter(|(i, _)| i % every == 0).map(|(_, p)| p).collect()
}

/// The figures of `c`, as `(name, figure)`.
pub fn figures(c: &Calibration) -> Vec<(String, Figure)> {
    let mut out = Vec::new();
    let mut rates = Vec::new();
    let mut distances = Vec::new();
    let mut loops = Vec::new();
    for (i, d) in c.data.iter().enumerate() {
        let (name, col) = (short(d), colour(i));
        if !d.measured.rates.is_empty() {
            rates.push(Series::new(format!("{name}: logs"), col, ranked(&d.measured.rates)).with_style(Style::Points));
            rates.push(
                Series::new(format!("{name}: robot model, fitted"), col, ranked(&d.fitted.rates))
                    .with_style(Style::Line),
            );
            rates.push(
                Series::new(format!("{name}: ideal"), lighten(col, 0.45), ranked(&d.ideal.rates))
                    .with_style(Style::Dashed),
            );
        }
        if !d.measured.distances.is_empty() {
            distances
                .push(Series::new(format!("{name}: logs"), col, cdf(&d.measured.distances)).with_style(Style::Points));
            distances.push(
                Series::new(format!("{name}: robot model, fitted"), col, cdf(&d.fitted.distances))
                    .with_style(Style::Line),
            );
            distances.push(
                Series::new(format!("{name}: ideal"), lighten(col, 0.45), cdf(&d.ideal.distances))
                    .with_style(Style::Dashed),
            );
        }
        let point = |m: &crate::calibration::Modelled, se: f64| {
            let q = &m.quantities;
            match (q.get(&Quantity::LoopMs), d.measured.quantities.get(&Quantity::BytesPerLoop)) {
                (Some(&ms), Some(&b)) => vec![(b, ms, se)],
                _ => Vec::new(),
            }
        };
        let se = d.se.get(&Quantity::LoopMs).copied().unwrap_or(f64::NAN);
        let logged = point(&d.measured, se);
        if !logged.is_empty() {
            loops.push(Series::new(format!("{name}: logs"), col, logged).with_style(Style::Points));
            loops.push(
                Series::new(format!("{name}: robot model, fitted"), lighten(col, 0.2), point(&d.fitted, f64::NAN))
                    .with_style(Style::Points),
            );
            loops.push(
                Series::new(format!("{name}: ideal"), lighten(col, 0.55), point(&d.ideal, f64::NAN))
                    .with_style(Style::Points),
            );
        }
    }
    if !rates.is_empty() {
        out.push((
            "rates".to_string(),
            Figure {
                title: "Per-pair message rates, sorted".into(),
                x_label: "pair, by rank (fraction of pairs)".into(),
                y_label: "messages per second".into(),
                series: rates,
            },
        ));
    }
    if !distances.is_empty() {
        out.push((
            "distances".to_string(),
            Figure {
                title: "Distance estimates of robots in range".into(),
                x_label: "estimate_distance (mm)".into(),
                y_label: "fraction of estimates at or below".into(),
                series: distances,
            },
        ));
    }
    if !loops.is_empty() {
        out.push((
            "loop".to_string(),
            Figure {
                title: "Loop duration at the logged bytes per loop".into(),
                x_label: "bytes printed per loop".into(),
                y_label: "loop duration (ms)".into(),
                series: loops,
            },
        ));
    }
    out
}

/// Draws every figure of `c` into `out` as `NAME.svg` and `NAME.png`
/// (committed with the directory); returns the names.
///
/// # Errors
///
/// [`CalibrateError::Plot`] when a figure cannot be drawn, `Io` when its
/// file cannot be written.
pub fn write_figures(c: &Calibration, out: &mut OutputDir) -> Result<Vec<String>, CalibrateError> {
    let mut names = Vec::new();
    for (name, fig) in figures(c) {
        let stem = out.path().join(format!(".{name}.draw"));
        let (svg, png) = fig.save(&stem)?;
        for (path, ext) in [(svg, "svg"), (png, "png")] {
            let bytes = std::fs::read(&path);
            let _ = std::fs::remove_file(&path);
            crate::report::put(out, &format!("{name}.{ext}"), &bytes?)?;
        }
        names.push(name);
    }
    Ok(names)
}
