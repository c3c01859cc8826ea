#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

pub mod breakpoint;
pub mod browser;
pub mod memory;
pub mod robot;
pub mod server;
pub mod session;

pub use breakpoint::Breakpoint;
pub use server::Server;
pub use session::{CHECKPOINT_EVERY, Session};

use kilobee_model::ParamError;
use thiserror::Error;

/// Why a debugging session could not start or go on.
#[derive(Debug, Error)]
pub enum DebugError {
    /// A scenario of another level than kilobots.
    #[error("level = \"{level}\": kilobee debug runs kilobots-level scenarios (set level = \"kilobots\")")]
    Level {
        /// The scenario's level.
        level: String,
    },
    /// A C program of the scenario was not built and loaded.
    #[error("the scenario's C program is not loaded (kilobee_run::program::load)")]
    ProgramNotLoaded,
    /// A value out of its allowed range (a loop, a robot id, a flag).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A robot's program stopped working.
    #[error("robot {robot}'s program failed: {message}")]
    Program {
        /// The robot's id.
        robot: u32,
        /// Why.
        message: String,
    },
    /// The swarm could not be built (placement, parameters).
    #[error(transparent)]
    Run(Box<kilobee_run::RunError>),
    /// The server could not bind or answer.
    #[error("debug server: {0}")]
    Io(#[from] std::io::Error),
}
