//! The debugger's controller and swarm: every robot's controller a
//! [`Robot`] (kilobee-run's [`Mixed`](kilobee_run::mixed::Mixed): the Rust
//! bee, the walk or a C program), the replicate's swarm built as `kilobee
//! run` builds it ([`kilobee_run::kilobots::mixed_swarm`]: the same calls
//! into `kilobee_kilobots::swarm` with the same streams), so the session at
//! loop `l` is the run's replicate at loop `l` (a test compares them at
//! every recorded loop).

use kilobee_kilobots::emulator::Emulator;
use kilobee_run::{RunError, Scenario};

use crate::DebugError;

pub use kilobee_run::mixed::{Mixed as Robot, MixedSaved as RobotSaved};

/// Replicate `replicate`'s swarm of a kilobots scenario, each robot's
/// controller a [`Robot`].
///
/// # Errors
///
/// [`DebugError::Level`] for another level, [`DebugError::ProgramNotLoaded`]
/// when a C program was not loaded (`kilobee_run::program::load`), and
/// [`DebugError::Run`] when the swarm cannot be built (its placement).
pub fn swarm(scenario: &Scenario, replicate: u64) -> Result<Emulator<Robot>, DebugError> {
    if scenario.level() != kilobee_run::Level::Kilobots {
        return Err(DebugError::Level { level: scenario.level().name().to_string() });
    }
    kilobee_run::kilobots::mixed_swarm(scenario, replicate).map_err(|e| match e {
        RunError::ProgramNotLoaded => DebugError::ProgramNotLoaded,
        e => DebugError::Run(Box::new(e)),
    })
}
