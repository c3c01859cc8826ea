//! What can go wrong in a calibration.

use thiserror::Error;

/// Why a calibration could not be done.
#[derive(Debug, Error)]
pub enum CalibrateError {
    /// A log format file that cannot be read or does not check: its file
    /// (with line and column for TOML errors) and one line naming the field,
    /// the value and what is allowed.
    #[error("{file}: {message}")]
    Format {
        /// The format file.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// A log that cannot be read or holds nothing of its format (line 0:
    /// the whole file).
    #[error("{}", at(file, *line, message))]
    Log {
        /// The log file.
        file: String,
        /// 1-based line, 0 for the whole file.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Options that do not fit (a parameter that cannot be fitted, logs
    /// without the quantities asked for, a set-up without a calibration
    /// program): one line.
    #[error("{0}")]
    Input(String),
    /// A set-up scenario that is refused (its own message).
    #[error(transparent)]
    Scenario(#[from] kilobee_run::ScenarioError),
    /// A simulation of a set-up that failed (a crash of its program, say).
    #[error(transparent)]
    Run(#[from] kilobee_run::RunError),
    /// A figure that could not be drawn.
    #[error(transparent)]
    Plot(#[from] kilobee_plot::PlotError),
    /// Writing the output failed.
    #[error("{0}")]
    Io(String),
}

fn at(file: &str, line: usize, message: &str) -> String {
    if line == 0 { format!("{file}: {message}") } else { format!("{file}:{line}: {message}") }
}

impl CalibrateError {
    /// Whether the user can fix it in the input (the command's exit code 2):
    /// formats, logs, options and set-ups; a set-up that cannot be placed.
    pub fn is_bad_input(&self) -> bool {
        match self {
            CalibrateError::Format { .. } | CalibrateError::Log { .. } | CalibrateError::Input(_) => true,
            CalibrateError::Scenario(_) => true,
            CalibrateError::Run(e) => matches!(e, kilobee_run::RunError::Placement(_)),
            CalibrateError::Plot(_) | CalibrateError::Io(_) => false,
        }
    }
}

impl From<std::io::Error> for CalibrateError {
    fn from(e: std::io::Error) -> Self {
        CalibrateError::Io(e.to_string())
    }
}
