//! Output files written under a temporary name and renamed when complete, and
//! the CSV row writer: both live in [`kilobee_format`], re-exported here for
//! the crates that take them from kilobee-run.

pub use kilobee_format::output::{AtomicFile, OutputDir};
pub use kilobee_format::row::{Row, push_f64};
