//! Agent positions given in a CSV file (`[arena] positions`).

use std::path::Path;

use kilobee_model::ParamError;
use kilobee_space::Point;
use serde::Deserialize;

/// Agent positions read from a CSV file with columns `x,y` (cm from the arena
/// centre), one row per agent in agent order.
#[derive(Debug, Clone, PartialEq)]
pub struct Positions {
    /// The file, as an absolute path when it could be resolved.
    pub path: String,
    /// `[x, y]` of each agent, cm from the arena centre.
    pub points: Vec<Point>,
}

/// Reads `path`'s rows as points.
///
/// # Errors
///
/// A [`ParamError`] on `arena.positions` (or its row) when the file cannot be
/// read or a row is not two numbers.
pub(super) fn read(path: &Path) -> Result<Vec<Point>, ParamError> {
    read_field(path, "arena.positions")
}

/// As [`read`], errors naming `field`.
///
/// # Errors
///
/// As [`read`].
pub(super) fn read_field(path: &Path, field: &str) -> Result<Vec<Point>, ParamError> {
    #[derive(Deserialize)]
    struct Row {
        x: f64,
        y: f64,
    }
    let shown = path.display().to_string();
    let file = kilobee_format::input::open(path)
        .map_err(|e| ParamError::new(field, &shown, format!("a readable CSV file with columns x,y ({e})")))?;
    let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(file);
    let mut points = Vec::new();
    for (i, row) in reader.deserialize::<Row>().enumerate() {
        let row = row
            .map_err(|e| ParamError::new(format!("{field} row {}", i + 1), &shown, format!("two numbers x,y ({e})")))?;
        points.push([row.x, row.y]);
    }
    Ok(points)
}
