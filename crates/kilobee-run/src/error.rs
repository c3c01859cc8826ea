//! Why a run failed after its scenario was accepted.

use std::io;

use kilobee_space::PlacementError;
use thiserror::Error;

/// Why a run failed after its scenario was accepted.
#[derive(Debug, Error)]
pub enum RunError {
    #[error("writing output: {0}")]
    Io(#[from] io::Error),
    #[error("mean-field integration failed: {0}")]
    MeanField(#[from] kilobee_meanfield::IntegrateError),
    #[error(transparent)]
    Param(#[from] kilobee_model::ParamError),
    #[error(transparent)]
    Placement(#[from] PlacementError),
    /// A robot program reported a state that is no site.
    #[error("replicate {replicate}: robot {robot} reports state {state}: allowed 0..={sites} (a program bug)")]
    State { replicate: u64, robot: u32, state: u8, sites: usize },
    /// A robot program stopped working (a C program's library failed to load).
    #[error("replicate {replicate}: robot {robot}'s program failed: {fault}")]
    Program { replicate: u64, robot: u32, fault: kilobee_kilobots::record::Fault },
    /// The caller asked the run to stop (Ctrl-C from Python).
    #[error("interrupted")]
    Interrupted,
}
