//! What an emulated run records, window by window, handed to an
//! [`Observer`] as it happens (nothing is kept here, so a run of any length
//! records in bounded memory). [`Observer`] is the one trait from the
//! emulator to the files: kilobee-run's writers implement it (as its
//! `Recorder`) and its other levels drive it too.
//!
//! [`record`] steps an [`Emulator`] through `windows` decision windows and
//! reports, in this order for each loop `l` (0 is the state after the first
//! loop, as the camera sees it):
//! 0. the lines robots printed in loop `l` ([`Observer::serial`]), by robot id;
//! 1. [`Pose`]s of every robot, by id, when `l` is a multiple of
//!    [`Plan::trajectory_every`], then the `botinfo` text of every robot
//!    whose program has one ([`Observer::botinfo`]), by id;
//! 2. [`Contact`]s of each time-integrated network whose window ends at `l`;
//! 3. at a window boundary `l = w * window`: the robots per observed state
//!    ([`Observer::counts`]), then, from window 1 on, each uncommitted robot's
//!    [`Detection`] of the window that ended, by robot id.
//!
//! # Example
//!
//! ```
//! use kilobee_kilobots::params::Params;
//! use kilobee_kilobots::record::{Collect, Plan, record};
//! use kilobee_kilobots::swarm;
//! use kilobee_model::{Dance, Model, Site, Swarm};
//! use kilobee_space::Arena;
//!
//! let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Fixed)?;
//! let swarm = Swarm::new(35, vec![5, 15, 15], 2)?;
//! let params = Params::default();
//! let mut e = swarm::bees(&model, &swarm, &Arena::new(20.0, 3.3)?, None, &params, 7, 0)?;
//! let mut seen = Collect::default();
//! record(&mut e, &Plan::windows(2, params.decision.window, 3), &mut seen)?;
//! assert_eq!(seen.windows.len(), 4); // windows 0..=3
//! assert!(seen.windows.iter().all(|c| c.iter().sum::<u64>() == 35));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::error::Error as StdError;
use std::io;

use thiserror::Error;

use crate::bee::{Bee, Detection};
use crate::contacts::ContactRecorder;
use crate::controller::{Controller, Led};
use crate::emulator::Emulator;
use crate::walk::WalkController;

/// The camera's colour classes, as [`Recorded::colour`] gives them.
pub use kilobee_format::led::{COLOURS, colour_class};

/// Why a robot's program stopped working (its own error type, boxed).
pub type Fault = Box<dyn StdError + Send + Sync>;

/// Robot programs whose per-window detections can be read out.
pub trait Recorded: Controller {
    /// The detection of the window that just ended, if the robot was listening.
    fn detection(&mut self) -> Option<Detection>;

    /// Why the program stopped working, if it did (asked at every window
    /// boundary): a program that cannot run (a C program whose library fails
    /// to load on a new thread) stops its robot and reports it here, since
    /// the controller's calls cannot return errors. Default: never.
    fn fault(&mut self) -> Option<Fault> {
        None
    }

    /// The camera's colour class of the robot's LED
    /// ([`COLOURS`]), when the program sets more colours
    /// than [`Led`] has (a C program's `RGB` byte); `None`: the class is the
    /// code of the emulator's [`Led`] ([`Led::code`]). Default: `None`.
    fn colour(&self) -> Option<u8> {
        None
    }

    /// Whether the program can print or have a `botinfo` text: when not (the
    /// Rust controllers), [`record`] never asks for them, so the loop pays
    /// nothing. Default: false.
    const PRINTS: bool = false;

    /// Whether this robot's program can print ([`Recorded::PRINTS`] of its
    /// type, by default): a controller of several kinds (robot groups) says
    /// so per robot, and [`record`] asks for serial lines and botinfo only
    /// when some robot can.
    fn prints(&self) -> bool {
        Self::PRINTS
    }

    /// Appends to `lines` the whole lines the program printed since it was
    /// last asked (a C program's `printf` through kilolib's `debug.h`: what
    /// the serial cable shows), without their newlines; asked after every
    /// loop. Default: none.
    fn serial(&mut self, _lines: &mut Vec<String>) {}

    /// The program's `botinfo` text now (Kilombo's `SET_CALLBACK(botinfo, f)`),
    /// if it has one; asked at every trajectory frame. Default: none.
    fn botinfo(&mut self) -> Option<String> {
        None
    }
}

impl Recorded for Bee {
    fn detection(&mut self) -> Option<Detection> {
        self.take_detection()
    }
}

impl Recorded for WalkController {
    fn detection(&mut self) -> Option<Detection> {
        None
    }
}

/// One robot's position, heading and LED at one loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// The loop (0-based).
    pub loop_index: u64,
    /// The robot's id.
    pub robot: u32,
    /// Centre, cm from the arena centre: x coordinate.
    pub x: f64,
    /// Centre, cm from the arena centre: y coordinate.
    pub y: f64,
    /// Heading, radians in (-pi, pi], counter-clockwise from the x axis.
    pub heading: f64,
    /// The LED colour its program set.
    pub led: Led,
}

/// One link of a time-integrated contact network.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// The decision window (0-based) whose last `delta_t` loops the network
    /// covers.
    pub window: u64,
    /// Loops integrated (0 = the snapshot at the window's end).
    pub delta_t: u64,
    /// The smaller robot id of the pair.
    pub i: u32,
    /// The larger robot id of the pair (`i < j`).
    pub j: u32,
    /// Smallest centre distance reached, cm.
    pub distance: f64,
}

/// The time-integrated networks to record.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactPlan {
    /// Loops integrated per network, each at most the window.
    pub delta_t: Vec<u64>,
    /// Links up to this distance, cm.
    pub r_max: f64,
    /// Verlet skin of the cached pair lists, cm (the collision skin).
    pub skin: f64,
}

/// What to record and for how long.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Sites of the decision rule: observed states are `0..=sites` (ignored
    /// with [`Plan::camera`]).
    pub sites: usize,
    /// Loops per decision window.
    pub window: u64,
    /// Windows after the initial state: loops `0..=windows * window` run.
    pub windows: u64,
    /// Poses every this many loops; 0 = none.
    pub trajectory_every: u64,
    /// Contact networks, if any.
    pub contacts: Option<ContactPlan>,
    /// Whether detections are read out.
    pub detections: bool,
    /// Which robots the camera counts, by robot id (one entry per robot);
    /// `None`: every robot. A robot not counted is left out of the counts
    /// per window and of the detections, but keeps its poses, serial lines,
    /// botinfo and contacts.
    pub counted: Option<Vec<bool>>,
    /// Count robots per camera colour class ([`COLOURS`]: 8 counts per
    /// window, from [`Recorded::colour`] or the LED's code) instead of per
    /// observed state: a run without a decision model.
    pub camera: bool,
}

impl Plan {
    /// States per window and detections only, of every robot.
    pub fn windows(sites: usize, window: u64, windows: u64) -> Self {
        Plan {
            sites,
            window,
            windows,
            trajectory_every: 0,
            contacts: None,
            detections: true,
            counted: None,
            camera: false,
        }
    }

    /// Whether the camera counts robot `id`.
    #[inline]
    fn counts(&self, id: u32) -> bool {
        self.counted.as_ref().is_none_or(|c| c[id as usize])
    }
}

/// `f_j = counts_j / N`, `N` the total of `counts`, into `f`: the one
/// conversion of robots per state to fractions, at every level.
pub fn fractions_into(counts: &[u64], f: &mut Vec<f64>) {
    let n = counts.iter().sum::<u64>() as f64;
    f.clear();
    f.extend(counts.iter().map(|&c| c as f64 / n));
}

/// Receives what a run records, in time order; every record but the states
/// is optional (the defaults drop it). Writers implement it for files, and
/// the statistics wrap a writer in it (kilobee-run's `Tally`).
pub trait Observer {
    /// Robots per observed state `0..=sites` at time point `t` (here the
    /// boundary of window `t`). By default handed on as fractions
    /// ([`fractions_into`], [`Observer::fractions`]).
    ///
    /// # Errors
    ///
    /// When the record cannot be stored.
    fn counts(&mut self, t: u64, counts: &[u64]) -> io::Result<()> {
        let mut f = Vec::with_capacity(counts.len());
        fractions_into(counts, &mut f);
        self.fractions(t, &f)
    }

    /// `f_0..f_k` at time point `t`.
    ///
    /// # Errors
    ///
    /// When the record cannot be stored.
    fn fractions(&mut self, _t: u64, _f: &[f64]) -> io::Result<()> {
        Ok(())
    }

    /// An uncommitted robot's detections over the window `d.window`.
    ///
    /// # Errors
    ///
    /// When the record cannot be stored.
    fn detection(&mut self, _robot: u32, _d: &Detection) -> io::Result<()> {
        Ok(())
    }

    /// A robot's pose at one loop.
    ///
    /// # Errors
    ///
    /// When the record cannot be stored.
    fn pose(&mut self, _pose: &Pose) -> io::Result<()> {
        Ok(())
    }

    /// A link of a time-integrated contact network.
    ///
    /// # Errors
    ///
    /// When the record cannot be stored.
    fn contact(&mut self, _contact: &Contact) -> io::Result<()> {
        Ok(())
    }

    /// A line robot `robot` printed during loop `loop_index` (its serial
    /// log; [`Recorded::serial`]).
    ///
    /// # Errors
    ///
    /// When the record cannot be stored.
    fn serial(&mut self, _robot: u32, _loop_index: u64, _line: &str) -> io::Result<()> {
        Ok(())
    }

    /// Robot `robot`'s `botinfo` text at trajectory frame `loop_index`
    /// ([`Recorded::botinfo`]).
    ///
    /// # Errors
    ///
    /// When the record cannot be stored.
    fn botinfo(&mut self, _robot: u32, _loop_index: u64, _text: &str) -> io::Result<()> {
        Ok(())
    }
}

/// Why a recording stopped.
#[derive(Debug, Error)]
pub enum RecordError {
    /// A program reported a state outside `0..=sites`.
    #[error("{}", state_message(*robot, *state, *sites, *colour))]
    State {
        /// The robot's id.
        robot: u32,
        /// The state it reported.
        state: u8,
        /// Sites of the decision rule ([`Plan::sites`]).
        sites: usize,
        /// The colour class its LED showed ([`Recorded::colour`]), when the
        /// state came from a colour.
        colour: Option<u8>,
    },
    /// A robot's program stopped working ([`Recorded::fault`]).
    #[error("robot {robot}'s program failed: {fault}")]
    Program {
        /// The robot's id.
        robot: u32,
        /// Why its program stopped.
        fault: Fault,
    },
    /// The observer could not store a record.
    #[error(transparent)]
    Observer(#[from] io::Error),
}

/// What [`RecordError::State`] says: the colour and `led_states` when the
/// state came from a colour (a C program), else the program's state.
pub fn state_message(robot: u32, state: u8, sites: usize, colour: Option<u8>) -> String {
    match colour {
        Some(c) => format!(
            "robot {robot} shows {}, which led_states maps to state {state}, but the model has {sites} site{}: set led_states or add a site",
            COLOURS.get(c as usize).copied().unwrap_or("an unknown colour"),
            if sites == 1 { "" } else { "s" },
        ),
        None => format!("robot {robot} reports state {state}: allowed 0..={sites} (a program bug)"),
    }
}

/// The first fault of a program in `e`, by slot, as an error.
fn check_faults<C: Recorded>(e: &mut Emulator<C>) -> Result<(), RecordError> {
    let (controllers, bodies) = e.controllers_and_bodies();
    for (k, c) in controllers.iter_mut().enumerate() {
        if let Some(fault) = c.fault() {
            return Err(RecordError::Program { robot: bodies.id(k), fault });
        }
    }
    Ok(())
}

/// The lines every robot printed in the last loop, by robot id then in
/// the order printed, into `printed` (`lines` is scratch).
fn serial_lines<C: Recorded>(e: &mut Emulator<C>, lines: &mut Vec<String>, printed: &mut Vec<(u32, String)>) {
    let (controllers, bodies) = e.controllers_and_bodies();
    for (k, c) in controllers.iter_mut().enumerate() {
        c.serial(lines);
        printed.extend(lines.drain(..).map(|line| (bodies.id(k), line)));
    }
    // Stable: a robot's lines keep their order.
    if printed.len() > 1 {
        printed.sort_by_key(|p| p.0);
    }
}

/// The counted robots per observed state (or per colour class with
/// [`Plan::camera`]) into `counts`.
fn count<C: Recorded>(e: &Emulator<C>, plan: &Plan, counts: &mut [u64]) -> Result<(), RecordError> {
    counts.fill(0);
    let bodies = e.bodies();
    for (k, (c, led)) in e.controllers().iter().zip(e.leds()).enumerate() {
        if !plan.counts(bodies.id(k)) {
            continue;
        }
        if plan.camera {
            counts[c.colour().unwrap_or(led.code()) as usize] += 1;
            continue;
        }
        let state = c.observed_state();
        match counts.get_mut(state as usize) {
            Some(n) => *n += 1,
            None => {
                return Err(RecordError::State { robot: bodies.id(k), state, sites: plan.sites, colour: c.colour() });
            }
        }
    }
    Ok(())
}

/// Runs `e` for `plan.windows` windows and reports what it records to `obs`.
///
/// # Errors
///
/// [`RecordError::State`] when a counted robot's program reports a state
/// beyond the sites,
/// [`RecordError::Program`] when one stops working (seen at the next window
/// boundary); [`RecordError::Observer`] when the observer fails.
///
/// # Complexity
///
/// The emulator's cost per loop, plus O(N) per pose frame and per window.
pub fn record<C: Recorded, O: Observer + ?Sized>(
    e: &mut Emulator<C>,
    plan: &Plan,
    obs: &mut O,
) -> Result<(), RecordError> {
    let window = plan.window;
    let mut contacts = plan
        .contacts
        .as_ref()
        .filter(|c| !c.delta_t.is_empty())
        .map(|c| (ContactRecorder::new(window, &c.delta_t, c.r_max, c.skin), c.delta_t.clone()));
    let mut counts = vec![0u64; if plan.camera { COLOURS.len() } else { plan.sites + 1 }];
    let mut found: Vec<(u32, Detection)> = Vec::new();
    let mut lines: Vec<String> = Vec::new();
    let mut printed: Vec<(u32, String)> = Vec::new();
    let prints = C::PRINTS && e.controllers().iter().any(Recorded::prints);
    for l in 0..=plan.windows * window {
        e.step();
        if prints {
            serial_lines(e, &mut lines, &mut printed);
            for (robot, line) in printed.drain(..) {
                obs.serial(robot, l, &line)?;
            }
        }
        if plan.trajectory_every > 0 && l % plan.trajectory_every == 0 {
            let b = e.bodies();
            for (id, &slot) in e.slots().iter().enumerate() {
                let k = slot as usize;
                let pose = Pose {
                    loop_index: l,
                    robot: id as u32,
                    x: b.position(k)[0],
                    y: b.position(k)[1],
                    heading: b.heading(k),
                    led: e.leds()[k],
                };
                obs.pose(&pose)?;
            }
            if prints {
                for id in 0..e.slots().len() {
                    let k = e.slots()[id] as usize;
                    if let Some(text) = e.controllers_mut()[k].botinfo() {
                        obs.botinfo(id as u32, l, &text)?;
                    }
                }
            }
        }
        if let Some((rec, delta_t)) = contacts.as_mut()
            && let Some((w, nets)) = rec.observe(l, &e.world)
        {
            for (net, &dt) in nets.iter().zip(delta_t.iter()) {
                for &(i, j, distance) in net {
                    obs.contact(&Contact { window: w, delta_t: dt, i, j, distance })?;
                }
            }
        }
        if l % window != 0 {
            continue;
        }
        let w = l / window;
        check_faults(e)?;
        count(e, plan, &mut counts)?;
        obs.counts(w, &counts)?;
        if w == 0 || !plan.detections {
            continue;
        }
        found.clear();
        // Controllers are in storage order; report by robot id.
        let (controllers, bodies) = e.controllers_and_bodies();
        for (k, c) in controllers.iter_mut().enumerate() {
            // Taken from every robot, so that none keeps a stale one.
            if let Some(d) = c.detection()
                && plan.counts(bodies.id(k))
            {
                found.push((bodies.id(k), d));
            }
        }
        found.sort_unstable_by_key(|f| f.0);
        for (robot, d) in &found {
            obs.detection(*robot, d)?;
        }
    }
    Ok(())
}

/// An observer that keeps everything in memory (for tests and small runs).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Collect {
    /// Robots per state, per window.
    pub windows: Vec<Vec<u64>>,
    /// `(robot id, detection)`, window by window, by robot id within a window.
    pub detections: Vec<(u32, Detection)>,
    /// Poses in the order recorded: frame by frame, by robot id.
    pub poses: Vec<Pose>,
    /// Links of the contact networks, in the order recorded.
    pub contacts: Vec<Contact>,
    /// `(robot id, loop, line)` of the serial logs, in the order recorded.
    pub serial: Vec<(u32, u64, String)>,
    /// `(robot id, loop, text)` of the botinfo texts, in the order recorded.
    pub botinfo: Vec<(u32, u64, String)>,
}

impl Observer for Collect {
    fn counts(&mut self, _w: u64, counts: &[u64]) -> io::Result<()> {
        self.windows.push(counts.to_vec());
        Ok(())
    }

    fn detection(&mut self, robot: u32, d: &Detection) -> io::Result<()> {
        self.detections.push((robot, d.clone()));
        Ok(())
    }

    fn pose(&mut self, pose: &Pose) -> io::Result<()> {
        self.poses.push(*pose);
        Ok(())
    }

    fn contact(&mut self, contact: &Contact) -> io::Result<()> {
        self.contacts.push(*contact);
        Ok(())
    }

    fn serial(&mut self, robot: u32, loop_index: u64, line: &str) -> io::Result<()> {
        self.serial.push((robot, loop_index, line.to_string()));
        Ok(())
    }

    fn botinfo(&mut self, robot: u32, loop_index: u64, text: &str) -> io::Result<()> {
        self.botinfo.push((robot, loop_index, text.to_string()));
        Ok(())
    }
}

/// The time-integrated contact networks of every window from `from_window`
/// on, for each `delta_t`: `result[d][w - from_window]`, each network sorted
/// by `(i, j)`.
///
/// # Errors
///
/// [`RecordError::Program`] when a program stops working.
///
/// # Complexity
///
/// As [`record`] with contacts only; memory O(windows x links).
pub fn contact_networks<C: Recorded>(
    e: &mut Emulator<C>,
    window: u64,
    windows: u64,
    plan: &ContactPlan,
    from_window: u64,
) -> Result<Vec<Vec<crate::contacts::Network>>, RecordError> {
    let mut rec = ContactRecorder::new(window, &plan.delta_t, plan.r_max, plan.skin);
    let mut out = vec![Vec::new(); plan.delta_t.len()];
    for l in 0..=windows * window {
        e.step();
        if l % window == 0 {
            check_faults(e)?;
        }
        if let Some((w, nets)) = rec.observe(l, &e.world)
            && w >= from_window
        {
            for (o, net) in out.iter_mut().zip(nets) {
                o.push(net);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::{Kilo, Message, Reception};
    use crate::params::Params;
    use crate::swarm;
    use kilobee_space::Arena;

    /// A program that reports a state no site has.
    #[derive(Debug, Default)]
    struct Broken;

    impl Controller for Broken {
        fn setup(&mut self, _: &mut Kilo) {}
        fn tick(&mut self, _: &mut Kilo) {}
        fn message_tx(&mut self, _: &mut Kilo) -> Option<Message> {
            None
        }
        fn message_rx(&mut self, _: &mut Kilo, _: &Message, _: &Reception) {}
        fn observed_state(&self) -> u8 {
            3
        }
    }

    impl Recorded for Broken {
        fn detection(&mut self) -> Option<Detection> {
            None
        }
    }

    #[test]
    fn a_state_beyond_the_sites_is_an_error_not_a_clamp() {
        let params = Params::default();
        let mut e = swarm::programs(4, &Arena::new(20.0, 3.3).unwrap(), None, &params, 1, 0, |_| Broken).unwrap();
        let e = record(&mut e, &Plan::windows(2, 10, 1), &mut Collect::default()).unwrap_err();
        assert!(matches!(e, RecordError::State { state: 3, sites: 2, .. }), "{e}");
        assert!(e.to_string().contains("state 3: allowed 0..=2"), "{e}");
    }

    /// A program that stops working in its first loop.
    #[derive(Debug, Default)]
    struct Faulty {
        fault: Option<Fault>,
    }

    impl Controller for Faulty {
        fn setup(&mut self, _: &mut Kilo) {}
        fn tick(&mut self, kilo: &mut Kilo) {
            if kilo.uid() == 2 && kilo.ticks() == 0 {
                self.fault = Some("no library".into());
            }
        }
        fn message_tx(&mut self, _: &mut Kilo) -> Option<Message> {
            None
        }
        fn message_rx(&mut self, _: &mut Kilo, _: &Message, _: &Reception) {}
        fn observed_state(&self) -> u8 {
            0
        }
    }

    impl Recorded for Faulty {
        fn detection(&mut self) -> Option<Detection> {
            None
        }
        fn fault(&mut self) -> Option<Fault> {
            self.fault.take()
        }
    }

    #[test]
    fn a_program_that_stops_working_ends_the_recording_with_its_robot() {
        let params = Params::default();
        let mut e =
            swarm::programs(4, &Arena::new(20.0, 3.3).unwrap(), None, &params, 1, 0, |_| Faulty::default()).unwrap();
        let mut seen = Collect::default();
        let e = record(&mut e, &Plan::windows(1, 10, 2), &mut seen).unwrap_err();
        assert!(matches!(&e, RecordError::Program { robot: 2, .. }), "{e}");
        assert_eq!(e.to_string(), "robot 2's program failed: no library");
        // Seen at the first window boundary, before its states are recorded.
        assert!(seen.windows.is_empty());
    }

    #[test]
    fn poses_contacts_and_windows_arrive_in_order() {
        let params = Params::default();
        let mut e = swarm::walkers(6, &Arena::new(10.0, 3.3).unwrap(), None, &params, 3, 0).unwrap();
        let plan = Plan {
            trajectory_every: 10,
            contacts: Some(ContactPlan { delta_t: vec![0, 20], r_max: 8.0, skin: 1.0 }),
            ..Plan::windows(1, 20, 2)
        };
        let mut c = Collect::default();
        record(&mut e, &plan, &mut c).unwrap();
        assert_eq!(c.windows, vec![vec![6, 0]; 3]);
        // Loops 0, 10, .., 40: five frames of six robots, by id.
        assert_eq!(c.poses.len(), 5 * 6);
        assert!(c.poses.chunks(6).all(|f| f.iter().enumerate().all(|(i, p)| p.robot == i as u32)));
        assert!(c.contacts.iter().all(|k| k.i < k.j && k.distance < 8.0 && k.window < 2));
        assert!(c.contacts.windows(2).all(|p| (p[0].window, p[0].delta_t) <= (p[1].window, p[1].delta_t)));
        assert!(c.detections.is_empty());
    }

    /// A program showing colour class `uid % 8`, counted as `state`, that
    /// reports a detection at every window boundary.
    #[derive(Debug, Default)]
    struct Painted {
        uid: u32,
        state: u8,
    }

    impl Controller for Painted {
        fn setup(&mut self, kilo: &mut Kilo) {
            self.uid = kilo.uid();
        }
        fn tick(&mut self, _: &mut Kilo) {}
        fn message_tx(&mut self, _: &mut Kilo) -> Option<Message> {
            None
        }
        fn message_rx(&mut self, _: &mut Kilo, _: &Message, _: &Reception) {}
        fn observed_state(&self) -> u8 {
            self.state
        }
    }

    impl Recorded for Painted {
        fn detection(&mut self) -> Option<Detection> {
            Some(Detection { window: 0, detected: self.uid, per_site: vec![] })
        }
        fn colour(&self) -> Option<u8> {
            Some((self.uid % 8) as u8)
        }
    }

    fn painted(n: u64, state: impl Fn(u64) -> u8) -> Emulator<Painted> {
        let params = Params::default();
        swarm::programs(n, &Arena::new(20.0, 3.3).unwrap(), None, &params, 1, 0, |i| Painted {
            uid: 0,
            state: state(i),
        })
        .unwrap()
    }

    #[test]
    fn robots_not_counted_are_left_out_of_counts_and_detections_only() {
        let counted: Vec<bool> = (0..6).map(|i| i % 3 != 1).collect(); // 1 and 4 not counted
        let plan = Plan { trajectory_every: 10, counted: Some(counted), ..Plan::windows(1, 10, 2) };
        let mut c = Collect::default();
        record(&mut painted(6, |i| (i % 2) as u8), &plan, &mut c).unwrap();
        // Counted: 0, 2, 5 in state 0 or 1 by parity: 0 -> 0, 2 -> 0, 3 -> 1, 5 -> 1.
        assert_eq!(c.windows, vec![vec![2, 2]; 3]);
        let heard: Vec<u32> = c.detections.iter().map(|d| d.0).collect();
        assert_eq!(heard, [0, 2, 3, 5, 0, 2, 3, 5]);
        // Poses of every robot, counted or not.
        assert_eq!(c.poses.len(), 3 * 6);
        // Every robot counted: today's behaviour.
        let mut every = Collect::default();
        record(&mut painted(6, |i| (i % 2) as u8), &Plan::windows(1, 10, 2), &mut every).unwrap();
        assert_eq!(every.windows, vec![vec![3, 3]; 3]);
        assert_eq!(every.detections.len(), 12);
    }

    #[test]
    fn a_camera_counts_colour_classes() {
        // Classes uid % 8 of 11 robots: 0, 1, 2 twice, the others once; the
        // state (9, beyond any site) is not looked at.
        let plan = Plan { camera: true, detections: false, ..Plan::windows(0, 10, 1) };
        let mut c = Collect::default();
        record(&mut painted(11, |_| 9), &plan, &mut c).unwrap();
        assert_eq!(c.windows, vec![vec![2, 2, 2, 1, 1, 1, 1, 1]; 2]);
        // Without a colour of its own a robot counts as its LED: walkers show white.
        let params = Params::default();
        let mut e = swarm::walkers(5, &Arena::new(20.0, 3.3).unwrap(), None, &params, 3, 0).unwrap();
        let mut c = Collect::default();
        let counted = Some(vec![true, true, false, true, true]);
        record(&mut e, &Plan { counted, ..plan }, &mut c).unwrap();
        assert_eq!(c.windows, vec![vec![0, 0, 0, 0, 4, 0, 0, 0]; 2]);
    }

    #[test]
    fn a_colour_mapped_beyond_the_sites_is_named() {
        let plan = Plan::windows(1, 10, 1);
        let e = record(&mut painted(6, |i| if i == 3 { 2 } else { 0 }), &plan, &mut Collect::default()).unwrap_err();
        assert!(matches!(e, RecordError::State { robot: 3, state: 2, sites: 1, colour: Some(3) }), "{e}");
        assert_eq!(
            e.to_string(),
            "robot 3 shows blue, which led_states maps to state 2, but the model has 1 site: set led_states or add a site"
        );
        assert_eq!(
            state_message(4, 3, 2, Some(6)),
            "robot 4 shows magenta, which led_states maps to state 3, but the model has 2 sites: set led_states or add a site"
        );
        // A robot not counted is not checked.
        let plan = Plan { counted: Some(vec![true, true, true, false, true, true]), ..plan };
        record(&mut painted(6, |i| if i == 3 { 2 } else { 0 }), &plan, &mut Collect::default()).unwrap();
    }
}
