//! The kilobots level: builds each replicate's emulated swarm from the
//! scenario and runs it through the emulator's recording
//! (`kilobee_kilobots::record`) straight into the replicate's `Tally` (the
//! emulator's observer is this crate's [`crate::Recorder`]); in a program
//! host ([`crate::host`]) into the frames it streams back to the run.

use kilobee_kilobots::contacts::Network;
use kilobee_kilobots::emulator::Emulator;
use kilobee_kilobots::params::ControllerKind;
use kilobee_kilobots::record::{self, ContactPlan, Plan, RecordError, Recorded};
use kilobee_kilobots::swarm::{self, BuildError};
use kilobee_kilolib::program::CRobot;

use crate::error::RunError;
use crate::record::{Recorder, Wants};
use crate::scenario::Scenario;

impl From<BuildError> for RunError {
    fn from(e: BuildError) -> Self {
        match e {
            BuildError::Param(p) => RunError::Param(p),
            BuildError::Placement(p) => RunError::Placement(p),
        }
    }
}

/// A recording's error as the run's, in replicate `replicate`.
fn run_error(replicate: u64, e: RecordError) -> RunError {
    match e {
        RecordError::State { robot, state, sites, colour } => {
            RunError::State { replicate, robot, state, sites, colour }
        }
        RecordError::Program { robot, fault } => RunError::Program { replicate, robot, fault },
        RecordError::Observer(io) => RunError::Io(io),
    }
}

/// Something to do with a replicate's emulated swarm, whatever its controller.
trait WithSwarm {
    type Out;
    fn with<C: Recorded>(self, e: Emulator<C>) -> Result<Self::Out, RunError>;
}

/// Builds replicate `replicate`'s swarm with the scenario's controller and hands it to `job`.
fn with_swarm<J: WithSwarm>(scenario: &Scenario, replicate: u64, job: J) -> Result<J::Out, RunError> {
    let positions = scenario.positions().as_ref().map(|p| p.points.as_slice());
    let p = &scenario.kilobots();
    match p.decision.controller {
        ControllerKind::Bee => job.with(swarm::bees(
            scenario.rule(),
            scenario.swarm(),
            scenario.arena(),
            positions,
            p,
            scenario.seed(),
            replicate,
        )?),
        ControllerKind::Walk => {
            job.with(swarm::walkers(scenario.swarm().n(), scenario.arena(), positions, p, scenario.seed(), replicate)?)
        }
        ControllerKind::C => {
            let program = scenario.program().ok_or(RunError::ProgramNotLoaded)?;
            let [off, red, green, blue, white] = p.decision.led_states.to_array();
            // A mix counts as the channel a camera sees first at equal intensity.
            let states = [off, red, green, blue, white, red, red, green];
            let initial = swarm::initial_states(scenario.swarm(), positions.is_some(), scenario.seed(), replicate);
            job.with(swarm::programs(
                scenario.swarm().n(),
                scenario.arena(),
                positions,
                p,
                scenario.seed(),
                replicate,
                |i| CRobot::new(program.clone(), p.robot.loop_s, states).with_initial_state(initial[i as usize]),
            )?)
        }
    }
}

fn contact_plan(scenario: &Scenario, delta_t: &[u64]) -> ContactPlan {
    ContactPlan {
        delta_t: delta_t.to_vec(),
        r_max: scenario.record().contacts_r_max,
        skin: scenario.kilobots().collision.skin,
    }
}

/// Runs replicate `replicate` of a kilobots scenario, in this process, into
/// `obs` (the replicate's `Tally`, or a program host's frames).
///
/// # Errors
///
/// When the swarm cannot be built, a program reports a state beyond the
/// sites or stops working, or the recorder fails.
pub(crate) fn replicate<O: Recorder + ?Sized>(
    scenario: &Scenario,
    replicate: u64,
    wants: Wants,
    obs: &mut O,
) -> Result<(), RunError> {
    struct Run<'a, O: ?Sized> {
        scenario: &'a Scenario,
        replicate: u64,
        wants: Wants,
        obs: &'a mut O,
    }
    impl<O: Recorder + ?Sized> WithSwarm for Run<'_, O> {
        type Out = ();
        fn with<C: Recorded>(self, mut e: Emulator<C>) -> Result<(), RunError> {
            let s = self.scenario;
            let record = &s.record();
            let plan = Plan {
                sites: s.states() - 1,
                window: s.kilobots().decision.window,
                windows: s.steps(),
                trajectory_every: if self.wants.trajectory { record.trajectory_every } else { 0 },
                contacts: self.wants.contacts.then(|| contact_plan(s, &record.contacts_delta_t)),
                detections: true,
                counted: None,
                camera: false,
            };
            record::record(&mut e, &plan, self.obs).map_err(|e| run_error(self.replicate, e))
        }
    }
    with_swarm(scenario, replicate, Run { scenario, replicate, wants, obs })
}

/// The time-integrated contact networks of replicate `replicate` for each
/// `delta_t`, for every window from the transient on: `result[d][w]`.
///
/// # Errors
///
/// When the swarm cannot be built or a program stops working (or crashes,
/// when it runs in a program host, [`crate::host`]).
pub fn contact_networks(scenario: &Scenario, replicate: u64, delta_t: &[u64]) -> Result<Vec<Vec<Network>>, RunError> {
    #[cfg(unix)]
    if crate::host::isolates(scenario) {
        return crate::host::networks(scenario, replicate, delta_t);
    }
    networks_here(scenario, replicate, delta_t)
}

/// [`contact_networks`] in this process.
pub(crate) fn networks_here(
    scenario: &Scenario,
    replicate: u64,
    delta_t: &[u64],
) -> Result<Vec<Vec<Network>>, RunError> {
    struct Networks<'a> {
        scenario: &'a Scenario,
        replicate: u64,
        delta_t: &'a [u64],
    }
    impl WithSwarm for Networks<'_> {
        type Out = Vec<Vec<Network>>;
        fn with<C: Recorded>(self, mut e: Emulator<C>) -> Result<Self::Out, RunError> {
            let s = self.scenario;
            let plan = contact_plan(s, self.delta_t);
            record::contact_networks(&mut e, s.kilobots().decision.window, s.steps(), &plan, s.transient())
                .map_err(|e| run_error(self.replicate, e))
        }
    }
    with_swarm(scenario, replicate, Networks { scenario, replicate, delta_t })
}
