//! A debugging session: one replicate of a kilobots scenario, exactly the
//! one `kilobee run` runs, stepped loop by loop, rewound through
//! checkpoints, stopped at breakpoints, and inspected robot by robot.
//!
//! Loops are numbered as a run records them: loop `l` is the state after
//! the swarm's `l + 1`-th step (loop 0 is the first frame of a trajectory).
//! A session starts at loop 0. A checkpoint of the whole swarm is kept at
//! every loop that is a multiple of `K` ([`Session::checkpoint_every`]) the
//! first time it is reached; going to loop `L` restores the latest
//! checkpoint at or before `L` (when going back, or when it lies ahead of
//! the current loop) and steps from there, so it costs at most `K - 1`
//! loops of the emulator, and the state is the one a fresh run has at `L`:
//! every draw comes from the replicate's own streams.

use kilobee_kilobots::checkpoint::Snapshot;
use kilobee_kilobots::controller::{Controller, Led};
use kilobee_kilobots::emulator::Emulator;
use kilobee_kilobots::params::IrModel;
use kilobee_kilobots::record::Recorded;
use kilobee_model::ParamError;
use kilobee_run::Scenario;
use serde::Serialize;

use crate::DebugError;
use crate::breakpoint::{Armed, Breakpoint, Hit, LoopView};
use crate::memory::{self, Memory};
use crate::robot::{self, Robot, RobotSaved};

/// Loops between checkpoints by default: a rewind then replays at most
/// 999 loops (about 1 ms at N = 35, 0.1 s at N = 1000), and a checkpoint
/// costs 1/1000 of a loop's work per loop (docs/debug.md has the figures).
pub const CHECKPOINT_EVERY: u64 = 1000;

/// Serial lines a session keeps by default (all robots together): beyond
/// it the oldest half is dropped, so a program that prints every loop does
/// not fill the memory (about 100 MB at most).
pub const SERIAL_LOG_LINES: usize = 1_000_000;

/// A line a robot printed.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Line {
    /// The loop it was printed in.
    pub loop_index: u64,
    /// The robot's id.
    pub robot: u32,
    /// The line, without its newline.
    pub text: String,
}

/// Where a session is and what it holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Info {
    /// The scenario file.
    pub scenario: String,
    /// The replicate.
    pub replicate: u64,
    /// Robots.
    pub robots: u32,
    /// Arena radius, cm.
    pub arena_radius: f64,
    /// Robot diameter, cm.
    pub bot_diameter: f64,
    /// The infrared range drawn around a robot, cm (`ir.range`; under the
    /// robot model `ir.reach`).
    pub ir_range: f64,
    /// Seconds per loop.
    pub loop_s: f64,
    /// Loops per decision window.
    pub window: u64,
    /// The run's last loop (`time.steps` windows).
    pub last_loop: u64,
    /// The current loop.
    pub loop_index: u64,
    /// Loops between checkpoints.
    pub checkpoint_every: u64,
    /// Checkpoints held.
    pub checkpoints: usize,
    /// Bytes they hold.
    pub checkpoint_bytes: usize,
    /// The breakpoints set.
    pub breakpoints: Vec<Breakpoint>,
}

/// One robot in a frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameRobot {
    /// Its id.
    pub id: u32,
    /// Centre, cm.
    pub x: f64,
    /// Centre, cm.
    pub y: f64,
    /// Heading, radians.
    pub heading: f64,
    /// Its LED's name (`off`, `red`, `green`, `blue`, `white`).
    pub led: &'static str,
    /// The camera's colour class of its LED (a C program's mixes
    /// included): an index of `kilobee_format::led::COLOURS`.
    pub colour: u8,
}

/// The swarm at the current loop: robots by id and who heard whom.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Frame {
    /// The loop.
    pub loop_index: u64,
    /// Robots by id.
    pub robots: Vec<FrameRobot>,
    /// This loop's deliveries as `[from, to]`.
    pub heard: Vec<[u32; 2]>,
}

/// A message a robot received in the current loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Received {
    /// The sender's id.
    pub from: u32,
    /// The receiver's distance estimate, cm.
    pub distance: f64,
    /// The payload, as hex.
    pub data: String,
}

/// Everything about one robot at the current loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Inspection {
    /// The robot's id.
    pub id: u32,
    /// The loop.
    pub loop_index: u64,
    /// Its controller (`bee`, `walk`, `C (library)`).
    pub controller: String,
    /// Centre, cm.
    pub x: f64,
    /// Centre, cm.
    pub y: f64,
    /// Heading, radians.
    pub heading: f64,
    /// Its motors (the emulator's motion).
    pub motion: String,
    /// Its LED.
    pub led: &'static str,
    /// The state the camera counts it in.
    pub state: u8,
    /// The infrared range, cm.
    pub ir_range: f64,
    /// Messages received this loop.
    pub received: Vec<Received>,
    /// Robots that received its message this loop.
    pub heard_by: Vec<u32>,
    /// Its serial log up to this loop (the last 200 lines).
    pub serial: Vec<Line>,
    /// Its `botinfo` text now, if its program has one.
    pub botinfo: Option<String>,
    /// Its memory.
    pub memory: Memory,
}

/// Why a run stopped.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Stop {
    /// The loop it stopped at.
    pub loop_index: u64,
    /// The breakpoint that stopped it, if one did.
    pub hit: Option<Hit>,
}

/// A debugging session of one replicate.
pub struct Session {
    scenario: String,
    replicate: u64,
    e: Emulator<Robot>,
    every: u64,
    checkpoints: Vec<Snapshot<RobotSaved>>,
    window: u64,
    last_loop: u64,
    /// Loops at which the run asks for botinfo (a trajectory frame), as
    /// `kilobee run` would: 0 when it records no trajectory.
    frames_every: u64,
    prints: bool,
    ir_range: f64,
    loop_s: f64,
    /// The lines printed, in loop order, up to loop `horizon` (the last
    /// `log_limit` to `log_limit / 2` of them).
    log: Vec<Line>,
    log_limit: usize,
    horizon: u64,
    /// This loop's lines (robot id, line).
    now_lines: Vec<(u32, String)>,
    breakpoints: Vec<Armed>,
    /// LEDs by id in the loop before (kept while an LED breakpoint is set).
    before: Vec<Led>,
}

impl Session {
    /// Replicate `replicate` of `scenario` (kilobots level, its C programs
    /// loaded: `kilobee_run::program::load`) at loop 0, with a checkpoint
    /// every `checkpoint_every` loops. Its C robots run on this thread, which
    /// must drive the session.
    ///
    /// # Errors
    ///
    /// Not the kilobots level, a replicate or `checkpoint_every` out of
    /// range, a program not loaded, a swarm that cannot be built.
    pub fn new(scenario: &Scenario, replicate: u64, checkpoint_every: u64) -> Result<Self, DebugError> {
        if replicate >= scenario.replicates() {
            let allowed = format!("0..={} (the scenario's replicates)", scenario.replicates() - 1);
            return Err(ParamError::new("replicate", replicate, allowed).into());
        }
        if checkpoint_every == 0 {
            return Err(ParamError::new("checkpoint_every", 0, "1 or more loops").into());
        }
        let mut e = robot::swarm(scenario, replicate)?;
        e.log_deliveries(true);
        let p = scenario.kilobots();
        let prints = e.controllers().iter().any(Recorded::prints);
        let record = scenario.record();
        let ir_range = if p.ir.model == IrModel::Robot { p.ir.reach } else { p.ir.range };
        let mut s = Session {
            scenario: scenario.origin().to_string(),
            replicate,
            e,
            every: checkpoint_every,
            checkpoints: Vec::new(),
            window: p.decision.window,
            last_loop: scenario.steps() * p.decision.window,
            frames_every: if scenario.recordings().trajectory { record.trajectory_every } else { 0 },
            prints,
            ir_range,
            loop_s: p.robot.loop_s,
            log: Vec::new(),
            log_limit: SERIAL_LOG_LINES,
            horizon: 0,
            now_lines: Vec::new(),
            breakpoints: Vec::new(),
            before: Vec::new(),
        };
        s.advance()?;
        Ok(s)
    }

    /// Keeps at most `lines` serial lines (default [`SERIAL_LOG_LINES`]):
    /// past them the oldest are dropped, down to half.
    pub fn with_log_limit(mut self, lines: usize) -> Self {
        self.log_limit = lines.max(2);
        self
    }

    /// Serial lines held.
    pub fn log_lines(&self) -> usize {
        self.log.len()
    }

    /// The current loop.
    pub fn loop_index(&self) -> u64 {
        self.e.ticks() - 1
    }

    /// Loops between checkpoints.
    pub fn checkpoint_every(&self) -> u64 {
        self.every
    }

    /// Bytes the checkpoints hold.
    pub fn checkpoint_bytes(&self) -> usize {
        self.checkpoints.iter().map(Snapshot::bytes).sum()
    }

    /// The robots.
    pub fn robots(&self) -> u32 {
        self.e.bodies().len() as u32
    }

    /// The emulated swarm (read only).
    pub fn swarm(&self) -> &Emulator<Robot> {
        &self.e
    }

    /// One step of the swarm and what a run does after it (`record`'s
    /// order): serial lines, botinfo at trajectory frames, faults at window
    /// boundaries; a checkpoint at a multiple of K reached the first time.
    fn advance(&mut self) -> Result<(), DebugError> {
        if self.breakpoints.iter().any(Armed::wants_leds) {
            self.before = self.leds_by_id();
        }
        self.e.step();
        let l = self.loop_index();
        self.now_lines.clear();
        if self.prints {
            let mut lines = Vec::new();
            let (controllers, bodies) = self.e.controllers_and_bodies();
            for (k, c) in controllers.iter_mut().enumerate() {
                c.serial(&mut lines);
                self.now_lines.extend(lines.drain(..).map(|line| (bodies.id(k), line)));
            }
            self.now_lines.sort_by_key(|p| p.0);
            // A replay prints what was logged already.
            if l >= self.log_end() {
                let lines = self.now_lines.iter().map(|(robot, text)| Line {
                    loop_index: l,
                    robot: *robot,
                    text: text.clone(),
                });
                self.log.extend(lines);
                self.horizon = l + 1;
                if self.log.len() > self.log_limit {
                    self.log.drain(..self.log.len() - self.log_limit / 2);
                }
            }
            if self.frames_every > 0 && l.is_multiple_of(self.frames_every) {
                for c in self.e.controllers_mut() {
                    c.botinfo();
                }
            }
        }
        if l.is_multiple_of(self.window) {
            let (controllers, bodies) = self.e.controllers_and_bodies();
            for (k, c) in controllers.iter_mut().enumerate() {
                if let Some(fault) = c.fault() {
                    return Err(DebugError::Program { robot: bodies.id(k), message: fault.to_string() });
                }
            }
        }
        if l.is_multiple_of(self.every) && self.checkpoints.len() as u64 == l / self.every {
            self.checkpoints.push(self.e.checkpoint());
        }
        Ok(())
    }

    /// The first loop whose lines are not in the log yet.
    fn log_end(&self) -> u64 {
        self.horizon
    }

    fn leds_by_id(&self) -> Vec<Led> {
        self.e.slots().iter().map(|&k| self.e.leds()[k as usize]).collect()
    }

    fn check_loop(&self, target: u64) -> Result<(), DebugError> {
        if target > self.last_loop {
            return Err(ParamError::new("loop", target, format!("0..={} (the run's last loop)", self.last_loop)).into());
        }
        Ok(())
    }

    /// Goes to loop `target`, forward or back, exactly, ignoring
    /// breakpoints.
    ///
    /// # Errors
    ///
    /// A loop beyond the run's last; a robot's program that failed.
    ///
    /// # Complexity
    ///
    /// At most `K - 1` loops of the emulator when going back or to a loop
    /// past a checkpoint held, else `target - current` loops; one
    /// checkpoint copy (O(N)).
    pub fn goto(&mut self, target: u64) -> Result<Stop, DebugError> {
        self.check_loop(target)?;
        let now = self.loop_index();
        let k = ((target / self.every) as usize).min(self.checkpoints.len() - 1);
        let at = k as u64 * self.every;
        if target < now || at > now {
            self.e.restore(&self.checkpoints[k]);
        }
        while self.loop_index() < target {
            self.advance()?;
        }
        Ok(Stop { loop_index: self.loop_index(), hit: None })
    }

    /// Runs forward to loop `target`, stopping after the first loop at which
    /// a breakpoint holds; a loop before the current one is gone to exactly
    /// ([`Session::goto`]).
    ///
    /// # Errors
    ///
    /// As [`Session::goto`].
    ///
    /// # Complexity
    ///
    /// The emulator's cost per loop, plus the breakpoints' checks (O(N) per
    /// loop for an LED breakpoint).
    pub fn run_to(&mut self, target: u64) -> Result<Stop, DebugError> {
        self.check_loop(target)?;
        if target < self.loop_index() {
            return self.goto(target);
        }
        while self.loop_index() < target {
            self.advance()?;
            if let Some(hit) = self.hit() {
                return Ok(Stop { loop_index: self.loop_index(), hit: Some(hit) });
            }
        }
        Ok(Stop { loop_index: self.loop_index(), hit: None })
    }

    /// Runs `loops` loops forward (to the run's last loop at most), stopping
    /// at breakpoints.
    ///
    /// # Errors
    ///
    /// As [`Session::run_to`].
    pub fn step(&mut self, loops: u64) -> Result<Stop, DebugError> {
        let target = self.loop_index().saturating_add(loops).min(self.last_loop);
        self.run_to(target)
    }

    /// The first breakpoint that holds at the current loop.
    fn hit(&self) -> Option<Hit> {
        if self.breakpoints.is_empty() {
            return None;
        }
        let now = if self.breakpoints.iter().any(Armed::wants_leds) { self.leds_by_id() } else { Vec::new() };
        let global = |id: u32, name: &str| match &self.e.controllers()[self.e.bodies().slot(id)] {
            Robot::C(c) => memory::global(c, name),
            _ => None,
        };
        let view = LoopView {
            before: &self.before,
            now: &now,
            heard: self.e.deliveries(),
            lines: &self.now_lines,
            global: &global,
        };
        self.breakpoints.iter().enumerate().find_map(|(i, b)| b.check(i, &view))
    }

    /// Sets a breakpoint; returns its index.
    ///
    /// # Errors
    ///
    /// As [`Armed::new`].
    pub fn add_breakpoint(&mut self, b: Breakpoint) -> Result<usize, DebugError> {
        self.breakpoints.push(Armed::new(b, self.robots())?);
        Ok(self.breakpoints.len() - 1)
    }

    /// Clears every breakpoint.
    pub fn clear_breakpoints(&mut self) {
        self.breakpoints.clear();
    }

    /// Where the session is.
    pub fn info(&self) -> Info {
        let b = &self.e.world;
        Info {
            scenario: self.scenario.clone(),
            replicate: self.replicate,
            robots: self.robots(),
            arena_radius: b.wall() + 0.5 * b.diameter(),
            bot_diameter: b.diameter(),
            ir_range: self.ir_range,
            loop_s: self.loop_s,
            window: self.window,
            last_loop: self.last_loop,
            loop_index: self.loop_index(),
            checkpoint_every: self.every,
            checkpoints: self.checkpoints.len(),
            checkpoint_bytes: self.checkpoint_bytes(),
            breakpoints: self.breakpoints.iter().map(|b| b.spec.clone()).collect(),
        }
    }

    /// The swarm now.
    ///
    /// # Complexity
    ///
    /// O(N + deliveries).
    pub fn frame(&self) -> Frame {
        let b = self.e.bodies();
        let robots = (0..self.robots())
            .map(|id| {
                let k = b.slot(id);
                let p = b.position(k);
                let led = self.e.leds()[k];
                let colour = self.e.controllers()[k].colour().unwrap_or(led.code());
                FrameRobot { id, x: p[0], y: p[1], heading: b.heading(k), led: led.name(), colour }
            })
            .collect();
        let heard = self.e.deliveries().iter().map(|h| [h.from, h.to]).collect();
        Frame { loop_index: self.loop_index(), robots, heard }
    }

    /// Robot `id` now. Its `botinfo` text is asked for and the robot put
    /// back as it was (a program's botinfo may write its memory), so
    /// inspecting changes nothing.
    ///
    /// # Errors
    ///
    /// An id not below the robot count.
    pub fn inspect(&mut self, id: u32) -> Result<Inspection, DebugError> {
        if id >= self.robots() {
            return Err(ParamError::new("robot", id, format!("a robot id, 0..={}", self.robots() - 1)).into());
        }
        let l = self.loop_index();
        let k = self.e.bodies().slot(id);
        let botinfo = {
            use kilobee_kilobots::checkpoint::Checkpoint;
            let c = &mut self.e.controllers_mut()[k];
            let saved = c.save();
            let text = c.botinfo();
            c.restore(&saved);
            text
        };
        let b = self.e.bodies();
        let p = b.position(k);
        let c = &self.e.controllers()[k];
        let hex = |d: &[u8]| d.iter().map(|x| format!("{x:02x}")).collect::<String>();
        let received = self
            .e
            .deliveries()
            .iter()
            .filter(|h| h.to == id)
            .map(|h| Received { from: h.from, distance: h.reception.distance, data: hex(&h.message.data) })
            .collect();
        let heard_by = self.e.deliveries().iter().filter(|h| h.from == id).map(|h| h.to).collect();
        let mut serial: Vec<Line> =
            self.log.iter().filter(|line| line.robot == id && line.loop_index <= l).cloned().collect();
        serial.drain(..serial.len().saturating_sub(200));
        Ok(Inspection {
            id,
            loop_index: l,
            controller: c.kind(),
            x: p[0],
            y: p[1],
            heading: b.heading(k),
            motion: format!("{:?}", b.motion(k)),
            led: self.e.leds()[k].name(),
            state: c.observed_state(),
            ir_range: self.ir_range,
            received,
            heard_by,
            serial,
            botinfo,
            memory: memory::of(c),
        })
    }

    /// A digest of the whole state the next loops depend on, by slot:
    /// world (bodies and caches), medium, robot model, random streams, LEDs
    /// and every controller's state (a C robot's variables, its pointers
    /// into its own memory left out, since two sessions hold their robots at
    /// different addresses). Equal digests: the same state, bit for bit.
    ///
    /// # Complexity
    ///
    /// O(N) text of the state: for tests and checks, not for every loop.
    pub fn digest(&mut self) -> u64 {
        let mut text = format!(
            "{} {:?} {:?} {:?} {:?} {:?}",
            self.e.ticks(),
            self.e.world,
            self.e.medium,
            self.e.robot_model(),
            self.e.streams(),
            self.e.leds()
        );
        for c in self.e.controllers() {
            let state = match c {
                Robot::Bee(b) => format!("{b:?}"),
                Robot::Walk(w) => format!("{w:?}"),
                Robot::C(c) => {
                    let vars = c.program().variables();
                    let values: Vec<_> = vars
                        .iter()
                        .filter(|(name, _)| name != "kilobee_h" && name != "mydata")
                        .map(|(name, _)| c.global(name))
                        .collect();
                    format!("{values:?} {:?} {:?} {:?}", c.userdata(), c.observed_state(), c.colour())
                }
            };
            text += &state;
        }
        fnv(text.as_bytes())
    }
}

/// FNV-1a, 64 bits.
fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}
