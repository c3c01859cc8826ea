//! The kilobots level: builds each replicate's emulated swarm from the
//! scenario and runs it through the emulator's recording
//! (`kilobee_kilobots::record`) straight into the replicate's `Tally` (the
//! emulator's observer is this crate's [`crate::Recorder`]); in a program
//! host ([`crate::host`]) into the frames it streams back to the run.

use kilobee_kilobots::bee::{Bee, BeeSettings};
use kilobee_kilobots::contacts::Network;
use kilobee_kilobots::emulator::Emulator;
use kilobee_kilobots::params::{ControllerKind, LedStates};
use kilobee_kilobots::record::{self, ContactPlan, Plan, RecordError, Recorded};
use kilobee_kilobots::swarm::{self, BuildError, GroupStates};
use kilobee_kilobots::walk::WalkController;
use kilobee_kilolib::program::CRobot;
use kilobee_space::Point;

use crate::error::RunError;
use crate::mixed::Mixed;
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

/// Builds replicate `replicate`'s swarm with the scenario's controller (or
/// its groups' controllers) and hands it to `job`.
fn with_swarm<J: WithSwarm>(scenario: &Scenario, replicate: u64, job: J) -> Result<J::Out, RunError> {
    if scenario.has_groups() {
        return job.with(groups(scenario, replicate)?);
    }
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
            let states = colour_states(scenario, p.decision.led_states);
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

/// Replicate `replicate`'s swarm with every robot's controller a [`Mixed`],
/// whatever the scenario's controller: the swarm [`with_swarm`] builds, from
/// the same calls and streams (a test of `kilobee-debug` compares them at
/// every recorded loop), in one type a debugger can hold.
///
/// # Errors
///
/// [`RunError::ProgramNotLoaded`] when a C program is not loaded, or the
/// swarm cannot be built.
pub fn mixed_swarm(scenario: &Scenario, replicate: u64) -> Result<Emulator<Mixed>, RunError> {
    if scenario.has_groups() {
        return groups(scenario, replicate);
    }
    let p = scenario.kilobots();
    let (seed, arena) = (scenario.seed(), scenario.arena());
    let positions = scenario.positions().map(|p| p.points.as_slice());
    let n = scenario.swarm().n();
    let initial = || swarm::initial_states(scenario.swarm(), positions.is_some(), seed, replicate);
    Ok(match p.decision.controller {
        ControllerKind::Bee => {
            let settings = BeeSettings::new(scenario.model().expect("validated: a bee swarm has a model"), p);
            let states = initial();
            swarm::programs(n, arena, positions, p, seed, replicate, |i| {
                Mixed::Bee(Bee::new(settings.clone(), states[i as usize]))
            })?
        }
        ControllerKind::Walk => {
            swarm::programs(n, arena, positions, p, seed, replicate, |_| Mixed::Walk(WalkController::new(p)))?
        }
        ControllerKind::C => {
            let program = scenario.program().ok_or(RunError::ProgramNotLoaded)?;
            let states = colour_states(scenario, p.decision.led_states);
            let initial = initial();
            swarm::programs(n, arena, positions, p, seed, replicate, |i| {
                Mixed::C(CRobot::new(program.clone(), p.robot.loop_s, states).with_initial_state(initial[i as usize]))
            })?
        }
    })
}

/// The state a C robot is counted in for each camera colour class: its
/// `led_states`, or the class itself in a run without a model.
fn colour_states(scenario: &Scenario, led_states: LedStates) -> [u8; 8] {
    match scenario.model() {
        Some(_) => led_states.to_colours(),
        None => [0, 1, 2, 3, 4, 5, 6, 7],
    }
}

/// Whether every C program of the scenario's groups is loaded.
///
/// # Errors
///
/// [`RunError::ProgramNotLoaded`] when one is not.
pub(crate) fn programs_loaded(scenario: &Scenario) -> Result<(), RunError> {
    let missing =
        (0..scenario.groups().len()).any(|g| scenario.group_source(g).is_some() && scenario.group_program(g).is_none());
    if missing { Err(RunError::ProgramNotLoaded) } else { Ok(()) }
}

/// Replicate `replicate`'s swarm of the scenario's `[[group]]` tables: each
/// group's robots at their fixed positions or at random ones among the
/// others ([`swarm::placed_programs`]), with the group's controller and
/// initial states ([`swarm::group_initial_states`]).
fn groups(scenario: &Scenario, replicate: u64) -> Result<Emulator<Mixed>, RunError> {
    programs_loaded(scenario)?;
    let p = scenario.kilobots();
    let groups = scenario.groups();
    let fixed: Vec<Option<Point>> = groups
        .iter()
        .flat_map(|g| match &g.positions {
            Some(points) => points.iter().copied().map(Some).collect(),
            None => vec![None; g.count() as usize],
        })
        .collect();
    let shares: Vec<GroupStates<'_>> = groups
        .iter()
        .map(|g| GroupStates { ids: g.ids.clone(), initial: &g.initial, by_rank: g.positions.is_some() })
        .collect();
    let initial = swarm::group_initial_states(&shares, scenario.seed(), replicate);
    let bees = scenario.model().map(|m| BeeSettings::new(m, p));
    let states: Vec<[u8; 8]> = groups.iter().map(|g| colour_states(scenario, g.led_states)).collect();
    let mut g = 0;
    let e = swarm::placed_programs(scenario.arena(), &fixed, p, scenario.seed(), replicate, |i| {
        // Ids come in order and the groups hold consecutive ranges.
        while !groups[g].ids.contains(&(i as u32)) {
            g += 1;
        }
        let state = initial[i as usize];
        match groups[g].controller {
            ControllerKind::Bee => {
                Mixed::Bee(Bee::new(bees.clone().expect("validated: bee groups have a model"), state))
            }
            ControllerKind::Walk => Mixed::Walk(WalkController::new(p)),
            ControllerKind::C => {
                let program = scenario.group_program(g).expect("checked above").clone();
                Mixed::C(CRobot::new(program, p.robot.loop_s, states[g]).with_initial_state(state))
            }
        }
    })?;
    let mut e = e;
    if groups.iter().any(|g| g.loop_s != p.robot.loop_s) {
        let by_id: Vec<f64> = groups.iter().flat_map(|g| std::iter::repeat_n(g.loop_s, g.count() as usize)).collect();
        e.set_loop_s(&by_id).expect("validated: group loops under the robot model, within 100x of robot.loop_s");
    }
    Ok(e)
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
                counted: s.counted(),
                camera: s.model().is_none(),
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

#[cfg(test)]
mod tests {
    use kilobee_kilobots::record::Collect;

    use super::*;
    use crate::scenario::Overrides;

    fn robot(name: &str) -> String {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots").join(name);
        path.canonicalize().unwrap().display().to_string()
    }

    /// Six robots of walk.c (white) around a beacon (off), counted or not.
    fn camera(counted: bool) -> Scenario {
        let text = format!(
            r#"
level = "kilobots"
seed = 4
replicates = 1
[time]
steps = 3
transient = 1
[arena]
radius = 12.0
bot_diameter = 3.3
[[group]]
name = "beacon"
controller = "c"
program = "{}"
positions = [[0.0, 0.0]]
counted = {counted}
[[group]]
name = "walkers"
count = 6
controller = "c"
program = "{}"
"#,
            robot("beacon.c"),
            robot("walk.c"),
        );
        crate::program::load(Scenario::from_toml(&text, "camera.toml", &Overrides::default()).unwrap()).unwrap()
    }

    #[test]
    fn without_a_model_the_camera_counts_the_colours_of_the_counted_robots() {
        let s = camera(false);
        assert!(s.model().is_none());
        let mut seen = Collect::default();
        replicate(&s, 0, Wants::ALL, &mut seen).unwrap();
        assert_eq!(seen.windows, vec![vec![0, 0, 0, 0, 6, 0, 0, 0]; 4]);
        assert!(seen.detections.is_empty());
        // Counted, the beacon is one more robot with its LED off.
        let mut seen = Collect::default();
        replicate(&camera(true), 0, Wants::ALL, &mut seen).unwrap();
        assert_eq!(seen.windows, vec![vec![1, 0, 0, 0, 6, 0, 0, 0]; 4]);
    }
}
