#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

pub mod calibrate;
pub mod camera;
pub mod colour;
pub mod count;
pub mod count_batch;
pub mod detect;
pub mod frames;
pub mod options;
pub mod overlay;
pub mod render;
pub mod render_batch;
pub mod roi;
pub mod scale;
pub mod source;
pub mod tally;
/// `trajectory.csv` read frame by frame (the file and its reader live in kilobee-format).
pub use kilobee_format::trajectory;
