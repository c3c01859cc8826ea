//! The kilobots level: builds each replicate's emulated swarm from the
//! scenario and runs it through the emulator's recording
//! (`kilobee_kilobots::record`), turning robots per state into fractions and
//! statistics and passing detections, poses and contacts to a [`Recorder`].

use std::io;

use kilobee_kilobots::bee::Detection;
use kilobee_kilobots::contacts::Network;
use kilobee_kilobots::emulator::Emulator;
use kilobee_kilobots::params::ControllerKind;
use kilobee_kilobots::record::{self, Contact, ContactPlan, Observer, Plan, Pose, RecordError, Recorded};
use kilobee_kilobots::swarm::{self, BuildError};
use kilobee_kilolib::program::CRobot;
use kilobee_model::Outcome;
use kilobee_model::stats::{Moments, StationaryStats};

use crate::error::RunError;
use crate::record::{Recorder, ReplicateStats, Wants};
use crate::scenario::Scenario;

impl From<BuildError> for RunError {
    fn from(e: BuildError) -> Self {
        match e {
            BuildError::Param(p) => RunError::Param(p),
            BuildError::Placement(p) => RunError::Placement(p),
        }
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
            scenario.model(),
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
            let states = p.decision.led_states.to_array();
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

/// Counts to fractions and statistics; everything else to the recorder.
struct Adapter<'a, R> {
    recorder: &'a mut R,
    wants: Wants,
    n: f64,
    transient: u64,
    f: Vec<f64>,
    stats: StationaryStats,
    detected: Moments,
}

impl<R: Recorder> Observer for Adapter<'_, R> {
    type Error = io::Error;

    fn window(&mut self, w: u64, counts: &[u64]) -> io::Result<()> {
        for (x, &c) in self.f.iter_mut().zip(counts) {
            *x = c as f64 / self.n;
        }
        self.recorder.fractions(w, &self.f)?;
        if w >= self.transient {
            self.stats.push(&self.f, Outcome::classify(&counts[1..]));
        }
        Ok(())
    }

    fn detection(&mut self, robot: u32, d: &Detection) -> io::Result<()> {
        if d.window >= self.transient {
            self.detected.push(d.detected as f64);
        }
        if self.wants.detections { self.recorder.detection(robot, d) } else { Ok(()) }
    }

    fn pose(&mut self, pose: &Pose) -> io::Result<()> {
        self.recorder.pose(pose)
    }

    fn contact(&mut self, contact: &Contact) -> io::Result<()> {
        self.recorder.contact(contact)
    }
}

/// Runs replicate `replicate` of a kilobots scenario into `recorder`.
///
/// # Errors
///
/// When the swarm cannot be built, a program reports a state beyond the
/// sites, or the recorder fails.
pub(crate) fn replicate<R: Recorder>(
    scenario: &Scenario,
    replicate: u64,
    wants: Wants,
    recorder: &mut R,
) -> Result<ReplicateStats, RunError> {
    struct Run<'a, R> {
        scenario: &'a Scenario,
        replicate: u64,
        wants: Wants,
        recorder: &'a mut R,
    }
    impl<R: Recorder> WithSwarm for Run<'_, R> {
        type Out = ReplicateStats;
        fn with<C: Recorded>(self, mut e: Emulator<C>) -> Result<ReplicateStats, RunError> {
            let s = self.scenario;
            let k = s.model().k();
            let record = &s.record();
            let plan = Plan {
                sites: k,
                window: s.kilobots().decision.window,
                windows: s.steps(),
                trajectory_every: if self.wants.trajectory { record.trajectory_every } else { 0 },
                contacts: self.wants.contacts.then(|| contact_plan(s, &record.contacts_delta_t)),
                detections: true,
            };
            let mut adapter = Adapter {
                recorder: self.recorder,
                wants: self.wants,
                n: s.swarm().n() as f64,
                transient: s.transient(),
                f: vec![0.0; k + 1],
                stats: StationaryStats::new(k, s.model().best_site()),
                detected: Moments::default(),
            };
            record::record(&mut e, &plan, &mut adapter).map_err(|e| match e {
                RecordError::State { robot, state, sites } => {
                    RunError::State { replicate: self.replicate, robot, state, sites }
                }
                RecordError::Observer(io) => RunError::Io(io),
            })?;
            adapter.stats.end_replicate();
            Ok(ReplicateStats { stationary: adapter.stats, detected: adapter.detected })
        }
    }
    with_swarm(scenario, replicate, Run { scenario, replicate, wants, recorder })
}

/// The time-integrated contact networks of replicate `replicate` for each
/// `delta_t`, for every window from the transient on: `result[d][w]`.
///
/// # Errors
///
/// When the swarm cannot be built.
pub fn contact_networks(scenario: &Scenario, replicate: u64, delta_t: &[u64]) -> Result<Vec<Vec<Network>>, RunError> {
    struct Networks<'a> {
        scenario: &'a Scenario,
        delta_t: &'a [u64],
    }
    impl WithSwarm for Networks<'_> {
        type Out = Vec<Vec<Network>>;
        fn with<C: Recorded>(self, mut e: Emulator<C>) -> Result<Self::Out, RunError> {
            let s = self.scenario;
            let plan = contact_plan(s, self.delta_t);
            Ok(record::contact_networks(&mut e, s.kilobots().decision.window, s.steps(), &plan, s.transient()))
        }
    }
    with_swarm(scenario, replicate, Networks { scenario, delta_t })
}
