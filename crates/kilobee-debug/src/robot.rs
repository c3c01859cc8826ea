//! The debugger's controller, any of the scenario's (the Rust bee, the
//! walk, a C program), and the replicate's swarm built as `kilobee run`
//! builds it: the same calls into `kilobee_kilobots::swarm` with the same
//! streams, so the session at loop `l` is the run's replicate at loop `l`
//! (a test compares them at every recorded loop).

use kilobee_kilobots::bee::{Bee, BeeSettings, Detection};
use kilobee_kilobots::checkpoint::Checkpoint;
use kilobee_kilobots::controller::{Controller, Kilo, Message, Reception};
use kilobee_kilobots::emulator::Emulator;
use kilobee_kilobots::params::{ControllerKind, LedStates};
use kilobee_kilobots::record::{Fault, Recorded};
use kilobee_kilobots::swarm::{self, GroupStates};
use kilobee_kilobots::walk::WalkController;
use kilobee_kilolib::program::{CRobot, CRobotSaved};
use kilobee_run::Scenario;

use crate::DebugError;

/// One robot's controller in a debugging session.
pub enum Robot {
    /// The Rust bee decision rule.
    Bee(Bee),
    /// The persistent random walk alone.
    Walk(WalkController),
    /// A C program.
    C(CRobot),
}

/// A robot's saved state ([`Checkpoint`]).
#[derive(Debug)]
pub enum RobotSaved {
    /// A bee's.
    Bee(Bee),
    /// A walker's.
    Walk(WalkController),
    /// A C robot's memory and host state.
    C(CRobotSaved),
}

/// `$body` with `$c` bound to the robot's controller, whatever it is.
macro_rules! each {
    ($self:expr, $c:ident => $body:expr) => {
        match $self {
            Robot::Bee($c) => $body,
            Robot::Walk($c) => $body,
            Robot::C($c) => $body,
        }
    };
}

impl Controller for Robot {
    fn setup(&mut self, kilo: &mut Kilo) {
        each!(self, c => c.setup(kilo))
    }

    #[inline]
    fn tick(&mut self, kilo: &mut Kilo) {
        each!(self, c => c.tick(kilo))
    }

    #[inline]
    fn message_tx(&mut self, kilo: &mut Kilo) -> Option<Message> {
        each!(self, c => c.message_tx(kilo))
    }

    #[inline]
    fn message_rx(&mut self, kilo: &mut Kilo, message: &Message, reception: &Reception) {
        each!(self, c => c.message_rx(kilo, message, reception))
    }

    #[inline]
    fn observed_state(&self) -> u8 {
        each!(self, c => c.observed_state())
    }
}

impl Recorded for Robot {
    const PRINTS: bool = true;

    fn prints(&self) -> bool {
        matches!(self, Robot::C(_))
    }

    fn detection(&mut self) -> Option<Detection> {
        each!(self, c => c.detection())
    }

    fn fault(&mut self) -> Option<Fault> {
        each!(self, c => c.fault())
    }

    fn colour(&self) -> Option<u8> {
        each!(self, c => c.colour())
    }

    fn serial(&mut self, lines: &mut Vec<String>) {
        each!(self, c => c.serial(lines))
    }

    fn botinfo(&mut self) -> Option<String> {
        each!(self, c => c.botinfo())
    }
}

impl Checkpoint for Robot {
    type Saved = RobotSaved;

    fn save(&mut self) -> RobotSaved {
        match self {
            Robot::Bee(c) => RobotSaved::Bee(c.save()),
            Robot::Walk(c) => RobotSaved::Walk(c.save()),
            Robot::C(c) => RobotSaved::C(c.save()),
        }
    }

    /// # Panics
    ///
    /// When `saved` is another kind of controller's (a checkpoint of
    /// another swarm).
    fn restore(&mut self, saved: &RobotSaved) {
        match (self, saved) {
            (Robot::Bee(c), RobotSaved::Bee(s)) => c.restore(s),
            (Robot::Walk(c), RobotSaved::Walk(s)) => c.restore(s),
            (Robot::C(c), RobotSaved::C(s)) => c.restore(s),
            _ => panic!("a checkpoint of another swarm"),
        }
    }

    fn saved_bytes(saved: &RobotSaved) -> usize {
        use std::mem::size_of;
        // The enum is as large as its largest variant, whichever it holds.
        let heap = match saved {
            RobotSaved::Bee(s) => Bee::saved_bytes(s) - size_of::<Bee>(),
            RobotSaved::Walk(s) => WalkController::saved_bytes(s) - size_of::<WalkController>(),
            RobotSaved::C(s) => CRobot::saved_bytes(s) - size_of::<CRobotSaved>(),
        };
        size_of::<RobotSaved>() + heap
    }
}

impl Robot {
    /// A short name of the controller, for the page.
    pub fn kind(&self) -> String {
        match self {
            Robot::Bee(_) => "bee".into(),
            Robot::Walk(_) => "walk".into(),
            Robot::C(c) => {
                let library = c.program().library();
                format!("C ({})", library.file_name().unwrap_or_default().to_string_lossy())
            }
        }
    }
}

/// The state a C robot is counted in for each camera colour class, as
/// `kilobee run` counts it: its `led_states`, or the class itself without
/// a model.
fn colour_states(scenario: &Scenario, led_states: LedStates) -> [u8; 8] {
    match scenario.model() {
        Some(_) => led_states.to_colours(),
        None => [0, 1, 2, 3, 4, 5, 6, 7],
    }
}

/// Replicate `replicate`'s swarm of a kilobots scenario, built with the calls
/// and streams `kilobee run` uses (`kilobee_run::kilobots`), each robot's
/// controller wrapped in [`Robot`].
///
/// # Errors
///
/// [`DebugError::Level`] for another level, [`DebugError::Build`] when the
/// swarm cannot be built, [`DebugError::ProgramNotLoaded`] when a C program
/// was not loaded (`kilobee_run::program::load`).
pub fn swarm(scenario: &Scenario, replicate: u64) -> Result<Emulator<Robot>, DebugError> {
    if scenario.level() != kilobee_run::Level::Kilobots {
        return Err(DebugError::Level { level: scenario.level().name().to_string() });
    }
    let p = scenario.kilobots();
    let (seed, arena) = (scenario.seed(), scenario.arena());
    if !scenario.has_groups() {
        let positions = scenario.positions().map(|p| p.points.as_slice());
        let n = scenario.swarm().n();
        let e = match p.decision.controller {
            ControllerKind::Bee => {
                let settings = BeeSettings::new(scenario.model().expect("validated: a bee swarm has a model"), p);
                let states = swarm::initial_states(scenario.swarm(), positions.is_some(), seed, replicate);
                swarm::programs(n, arena, positions, p, seed, replicate, |i| {
                    Robot::Bee(Bee::new(settings.clone(), states[i as usize]))
                })
            }
            ControllerKind::Walk => {
                swarm::programs(n, arena, positions, p, seed, replicate, |_| Robot::Walk(WalkController::new(p)))
            }
            ControllerKind::C => {
                let program = scenario.program().ok_or(DebugError::ProgramNotLoaded)?;
                let states = colour_states(scenario, p.decision.led_states);
                let initial = swarm::initial_states(scenario.swarm(), positions.is_some(), seed, replicate);
                swarm::programs(n, arena, positions, p, seed, replicate, |i| {
                    Robot::C(
                        CRobot::new(program.clone(), p.robot.loop_s, states).with_initial_state(initial[i as usize]),
                    )
                })
            }
        };
        return Ok(e?);
    }
    groups(scenario, replicate)
}

/// The swarm of the scenario's `[[group]]` tables, as `kilobee run` builds it.
fn groups(scenario: &Scenario, replicate: u64) -> Result<Emulator<Robot>, DebugError> {
    let p = scenario.kilobots();
    let groups = scenario.groups();
    for g in 0..groups.len() {
        if scenario.group_source(g).is_some() && scenario.group_program(g).is_none() {
            return Err(DebugError::ProgramNotLoaded);
        }
    }
    let fixed: Vec<Option<kilobee_space::Point>> = groups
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
    let mut e = swarm::placed_programs(scenario.arena(), &fixed, p, scenario.seed(), replicate, |i| {
        // Ids come in order and the groups hold consecutive ranges.
        while !groups[g].ids.contains(&(i as u32)) {
            g += 1;
        }
        let state = initial[i as usize];
        match groups[g].controller {
            ControllerKind::Bee => {
                Robot::Bee(Bee::new(bees.clone().expect("validated: bee groups have a model"), state))
            }
            ControllerKind::Walk => Robot::Walk(WalkController::new(p)),
            ControllerKind::C => {
                let program = scenario.group_program(g).expect("checked above").clone();
                Robot::C(CRobot::new(program, p.robot.loop_s, states[g]).with_initial_state(state))
            }
        }
    })?;
    if groups.iter().any(|g| g.loop_s != p.robot.loop_s) {
        let by_id: Vec<f64> = groups.iter().flat_map(|g| std::iter::repeat_n(g.loop_s, g.count() as usize)).collect();
        e.set_loop_s(&by_id)?;
    }
    Ok(e)
}
