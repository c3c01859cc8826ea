//! Why a run failed after its scenario was accepted.

use std::io;

use kilobee_space::PlacementError;
use thiserror::Error;

/// Why a run failed after its scenario was accepted.
#[derive(Debug, Error)]
pub enum RunError {
    #[error("writing output: {0}")]
    /// An output file could not be written.
    Io(#[from] io::Error),
    #[error("mean-field integration failed: {0}")]
    /// The ODE integration failed (step size underflow or bad initial fractions).
    MeanField(#[from] kilobee_meanfield::IntegrateError),
    #[error(transparent)]
    /// A value the scenario's checks could not see (for example a swarm the emulator cannot build).
    Param(#[from] kilobee_model::ParamError),
    #[error(transparent)]
    /// Random positions could not be placed without overlap.
    Placement(#[from] PlacementError),
    /// A robot program reported a state that is no site (or showed a colour
    /// that `led_states` maps to one).
    #[error("replicate {replicate}: {}", kilobee_kilobots::record::state_message(*robot, *state, *sites, *colour))]
    State {
        /// The replicate it happened in.
        replicate: u64,
        /// The robot's id.
        robot: u32,
        /// The state it reported.
        state: u8,
        /// Sites of the model (states 0..=sites are allowed).
        sites: usize,
        /// The colour class the robot showed (`kilobee_kilobots::record::COLOURS`),
        /// when its state came from a colour (a C program).
        colour: Option<u8>,
    },
    /// A C-controller scenario run before its program was built and loaded
    /// (`kilobee_run::program`).
    #[error(
        "the scenario's C program (decision.program) was not loaded: call kilobee_run::program::load before the run"
    )]
    ProgramNotLoaded,
    /// A robot program stopped working (a C program's library failed to load).
    #[error("replicate {replicate}: robot {robot}'s program failed: {fault}")]
    Program {
        /// The replicate it happened in.
        replicate: u64,
        /// The robot's id.
        robot: u32,
        /// What went wrong.
        fault: kilobee_kilobots::record::Fault,
    },
    /// A robot's C program crashed, called `exit()` or hung in its program
    /// host ([`crate::host`]): the run did not finish.
    #[error("{}", crate::host::crash_message(*replicate, site, cause))]
    ProgramCrashed {
        /// The replicate it happened in.
        replicate: u64,
        /// The call that was running (robot, callback, loop), when known.
        site: Option<kilobee_kilolib::call::CallSite>,
        /// The signal, exit status or time limit.
        cause: crate::host::Cause,
    },
    /// A program host could not be started or did not follow the protocol.
    #[error("program host: {message}")]
    Host {
        /// What went wrong.
        message: String,
    },
    /// The caller asked the run to stop (Ctrl-C from Python).
    #[error("interrupted")]
    Interrupted,
}
