//! One emulated swarm, stepped loop by loop in a fixed order:
//!
//! 1. every controller's `tick`, in slot order (it sets motors and LED);
//! 2. the world: motion, then contact resolution;
//! 3. the medium: due senders' `message_tx` (in slot order), then every
//!    `message_rx` (in the order sent);
//! 4. the loop counter advances.
//!
//! Under the robot model (docs/channel.md) a step is `robot.loop_s` of swarm
//! time: in step 1 each robot runs every loop of its own clock that starts
//! within the step (none, one or more), in slot order; in step 3 the
//! broadcasts whose time falls within the step are sent in time order, and
//! delivered in that order before any robot's next loop.

use kilobee_model::ParamError;
use kilobee_random::stream::StreamRng;

use crate::bodies::Bodies;
use crate::controller::{Controller, Kilo, Led, Message, OwnClock, Reception};
use crate::medium::Medium;
use crate::robot_model::RobotModel;
use crate::world::World;

/// A swarm of robots running controllers of type `C`.
pub struct Emulator<C: Controller> {
    /// The physics: arena, bodies, kinematics and contact solver.
    pub world: World,
    /// The ideal model's infrared channel: broadcast schedule, range, success
    /// and noise (it schedules nobody under the robot model).
    pub medium: Medium,
    pub(crate) controllers: Vec<C>,
    pub(crate) rngs: Vec<StreamRng>,
    pub(crate) leds: Vec<Led>,
    /// Serial output of each robot's current loop: (lines, bytes).
    pub(crate) printed: Vec<(u32, u32)>,
    pub(crate) ticks: u64,
    pub(crate) reorder_every: u64,
    /// `robot.loop_s`, when the swarm was built from its parameters.
    pub(crate) loop_s: Option<f64>,
    /// The robot model's clocks and channel; `None` under the ideal model.
    pub(crate) robot: Option<Box<RobotModel>>,
    /// The last step's deliveries with their senders, when asked for
    /// ([`Emulator::log_deliveries`]): the debugger's who-heard-whom.
    pub(crate) log: Option<Log>,
}

/// The delivery log: the last step's deliveries, and while a step runs,
/// how many deliveries were queued after each sender's broadcast.
#[derive(Debug, Clone, Default)]
pub(crate) struct Log {
    pub(crate) heard: Vec<Heard>,
    marks: Vec<(u32, usize)>,
}

/// One message delivered in the last step: sender and receiver by robot id,
/// the message and what the receiver measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heard {
    /// The sender's id.
    pub from: u32,
    /// The receiver's id.
    pub to: u32,
    /// The message as sent.
    pub message: Message,
    /// The receiver's distance estimate (and raw readings under the robot
    /// model).
    pub reception: Reception,
}

impl Log {
    /// Notes that the sender in slot `slot` queued its deliveries up to
    /// `queued`.
    #[inline]
    fn mark(&mut self, slot: usize, queued: usize) {
        self.marks.push((slot as u32, queued));
    }

    /// The step's deliveries, `(receiver slot, message, reception)` in the
    /// order queued, with their senders from the marks.
    fn fill(&mut self, ids: &[u32], deliveries: impl Iterator<Item = (u32, Message, Reception)>) {
        self.heard.clear();
        let mut marks = self.marks.iter().peekable();
        for (k, (to, message, reception)) in deliveries.enumerate() {
            while marks.peek().is_some_and(|&&(_, end)| end <= k) {
                marks.next();
            }
            let from = marks.peek().map_or(u32::MAX, |&&(slot, _)| ids[slot as usize]);
            self.heard.push(Heard { from, to: ids[to as usize], message, reception });
        }
        self.marks.clear();
    }
}

impl<C: Controller> Emulator<C> {
    /// Builds the swarm and calls every controller's `setup`.
    ///
    /// # Panics
    ///
    /// When the numbers of bodies, controllers and random streams differ.
    pub fn new(world: World, medium: Medium, controllers: Vec<C>, rngs: Vec<StreamRng>, reorder_every: u64) -> Self {
        assert!(world.bodies().len() == controllers.len() && rngs.len() == controllers.len());
        let n = controllers.len();
        let mut e = Emulator {
            world,
            medium,
            controllers,
            rngs,
            leds: vec![Led::Off; n],
            printed: vec![(0, 0); n],
            ticks: 0,
            reorder_every,
            loop_s: None,
            robot: None,
            log: None,
        };
        for i in 0..n {
            let (c, mut kilo) = e.kilo(i);
            c.setup(&mut kilo);
        }
        e
    }

    /// Builds a swarm under the robot model (`model` built for these robots'
    /// slots) and calls every controller's `setup`, each at time 0 of its
    /// own clock.
    ///
    /// # Panics
    ///
    /// When the numbers of bodies, controllers, random streams and the
    /// model's robots differ.
    pub fn robot(
        world: World,
        model: RobotModel,
        controllers: Vec<C>,
        rngs: Vec<StreamRng>,
        reorder_every: u64,
    ) -> Self {
        let n = controllers.len();
        assert!(world.bodies().len() == n && rngs.len() == n && model.draws().len() == n);
        let step = model.step_s;
        let mut e = Emulator {
            world,
            medium: Medium::silent(),
            controllers,
            rngs,
            leds: vec![Led::Off; n],
            printed: vec![(0, 0); n],
            ticks: 0,
            reorder_every,
            loop_s: Some(step),
            robot: Some(Box::new(model)),
            log: None,
        };
        for i in 0..n {
            let (c, mut kilo) = e.robot_kilo(i, 0.0);
            c.setup(&mut kilo);
        }
        e
    }

    /// The robot model's state (its draws), `None` under the ideal model.
    pub fn robot_model(&self) -> Option<&RobotModel> {
        self.robot.as_deref()
    }

    /// Sets each robot's loop duration, s, by id (robots of a group with its
    /// own `loop_s`). Under the robot model each robot's loop then lasts
    /// `(loop_s + bytes * 10 / robot.serial_baud) / c_i` of swarm time.
    ///
    /// # Errors
    ///
    /// Not one value per robot; under the ideal model, a value other than
    /// `robot.loop_s` (every robot runs the swarm's loop); under the robot
    /// model, a value not within `[robot.loop_s / 100, 100 robot.loop_s]`.
    pub fn set_loop_s(&mut self, by_id: &[f64]) -> Result<(), ParamError> {
        let n = self.controllers.len();
        if by_id.len() != n {
            return Err(ParamError::new("loop_s", format!("{} values", by_id.len()), format!("one per robot ({n})")));
        }
        let slots = self.world.bodies().slots();
        match self.robot.as_deref_mut() {
            Some(model) => model.set_loop_s(by_id, slots),
            None => {
                let base = self.loop_s.or(by_id.first().copied()).unwrap_or(0.0);
                match by_id.iter().find(|&&v| v != base) {
                    Some(&v) => Err(ParamError::new(
                        "loop_s",
                        v,
                        format!("robot.loop_s ({base} s) under ir.model = \"ideal\" (set ir.model = \"robot\")"),
                    )),
                    None => Ok(()),
                }
            }
        }
    }

    #[inline]
    fn kilo(&mut self, i: usize) -> (&mut C, Kilo<'_>) {
        let b = self.world.bodies_mut();
        let kilo = Kilo {
            uid: b.ids[i],
            ticks: self.ticks,
            rng: &mut self.rngs[i],
            motion: &mut b.motion[i],
            led: &mut self.leds[i],
            clock: OwnClock::None,
            calibration: None,
            printed: &mut self.printed[i],
        };
        (&mut self.controllers[i], kilo)
    }

    /// Robot `i`'s view under the robot model at swarm time `t`, in its
    /// current loop.
    #[inline]
    fn robot_kilo(&mut self, i: usize, t: f64) -> (&mut C, Kilo<'_>) {
        let model = self.robot.as_deref().expect("the robot model");
        let kilo = robot_view(model, self.world.bodies_mut(), &mut self.rngs, &mut self.leds, &mut self.printed, i, t);
        (&mut self.controllers[i], kilo)
    }

    /// Steps (of `robot.loop_s`) run so far: under the ideal model every
    /// robot's loops, under the robot model the swarm's clock (each robot's
    /// own loops are its `Kilo::ticks`).
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Keeps (or stops keeping) each step's deliveries with their senders
    /// ([`Emulator::deliveries`]). Off by default: a run pays nothing for it.
    pub fn log_deliveries(&mut self, on: bool) {
        self.log = on.then(Log::default);
    }

    /// The messages delivered in the last step, in delivery order (empty
    /// unless [`Emulator::log_deliveries`] is on).
    pub fn deliveries(&self) -> &[Heard] {
        self.log.as_ref().map_or(&[], |l| &l.heard)
    }

    /// The robot bodies, by slot.
    pub fn bodies(&self) -> &Bodies {
        self.world.bodies()
    }

    /// Controllers in storage (slot) order; the robot in slot `k` is
    /// `bodies().id(k)`.
    pub fn controllers(&self) -> &[C] {
        &self.controllers
    }

    /// See [`Emulator::controllers`].
    pub fn controllers_mut(&mut self) -> &mut [C] {
        &mut self.controllers
    }

    /// The controllers (mutable) and the bodies, both by slot.
    pub fn controllers_and_bodies(&mut self) -> (&mut [C], &Bodies) {
        (&mut self.controllers, self.world.bodies())
    }

    /// Each robot's random stream, in slot order.
    pub fn streams(&self) -> &[StreamRng] {
        &self.rngs
    }

    /// LEDs in slot order.
    pub fn leds(&self) -> &[Led] {
        &self.leds
    }

    /// `slots()[id]`: the slot of each robot id.
    pub fn slots(&self) -> &[u32] {
        self.world.bodies().slots()
    }

    /// Renumbers storage along a space-filling curve (ids unchanged).
    pub fn reorder(&mut self) {
        let order = self.world.spatial_order();
        self.world.permute(&order);
        self.medium.permute(&order);
        self.controllers = reorder_vec(std::mem::take(&mut self.controllers), &order);
        self.rngs = reorder_vec(std::mem::take(&mut self.rngs), &order);
        self.leds = crate::bodies::permuted(&self.leds, &order);
        self.printed = crate::bodies::permuted(&self.printed, &order);
        if let Some(model) = self.robot.as_deref_mut() {
            model.permute(&order);
        }
    }

    /// One controller loop for every robot (under the robot model: one
    /// step of `robot.loop_s`, each robot running the loops of its own
    /// clock that start within it).
    pub fn step(&mut self) {
        if self.reorder_every > 0 && self.ticks > 0 && self.ticks.is_multiple_of(self.reorder_every) {
            self.reorder();
        }
        if self.robot.is_some() {
            self.step_robot();
            return;
        }
        // Printing costs no time under the ideal model: the counts are only
        // kept from overflowing.
        if self.ticks & 0xffff == 0 {
            self.printed.fill((0, 0));
        }
        // Zipped slices: one Kilo view per robot without bounds checks.
        let ticks = self.ticks;
        let b = self.world.bodies_mut();
        let views = self
            .controllers
            .iter_mut()
            .zip(self.rngs.iter_mut())
            .zip(b.motion.iter_mut())
            .zip(self.leds.iter_mut())
            .zip(self.printed.iter_mut());
        for (((((c, rng), motion), led), printed), &uid) in views.zip(b.ids.iter()) {
            c.tick(&mut Kilo { uid, ticks, rng, motion, led, clock: OwnClock::None, calibration: None, printed });
        }
        self.world.step();
        let phase = self.medium.phase(self.ticks);
        for s in 0..self.medium.senders_in(phase) {
            let i = self.medium.sender(phase, s);
            let (c, mut kilo) = self.kilo(i);
            if let Some(m) = c.message_tx(&mut kilo) {
                self.medium.broadcast(&self.world, i, m);
            }
            if let Some(log) = self.log.as_mut() {
                log.mark(i, self.medium.queued());
            }
        }
        let inbox = self.medium.take_inbox();
        if let Some(log) = self.log.as_mut() {
            log.fill(&self.world.bodies().ids, inbox.iter().copied());
        }
        for (j, m, r) in &inbox {
            let (c, mut kilo) = self.kilo(*j as usize);
            c.message_rx(&mut kilo, m, r);
        }
        self.medium.return_inbox(inbox);
        self.ticks += 1;
    }
}

impl<C: Controller> Emulator<C> {
    /// One step of the robot model (docs/channel.md).
    fn step_robot(&mut self) {
        let model = self.robot.as_deref_mut().expect("the robot model");
        let end = model.step_end(self.ticks);
        let byte_s = model.byte_s;
        let b = self.world.bodies_mut();
        let views = self
            .controllers
            .iter_mut()
            .zip(self.rngs.iter_mut())
            .zip(b.motion.iter_mut())
            .zip(self.leds.iter_mut())
            .zip(self.printed.iter_mut())
            .zip(model.clocks.iter_mut().zip(model.tables.iter()).zip(model.rates.iter()));
        for ((((((c, rng), motion), led), printed), ((clock, table), rates)), &uid) in views.zip(b.ids.iter()) {
            while clock.next_loop < end {
                let own = OwnClock::At { time: clock.next_loop, ticks_hz: clock.ticks_hz };
                c.tick(&mut Kilo {
                    uid,
                    ticks: clock.loops,
                    rng,
                    motion,
                    led,
                    clock: own,
                    calibration: Some(table),
                    printed,
                });
                // What it printed since its last loop was timed: this loop's
                // tick and the message handlers that ran since.
                clock.end_loop(std::mem::take(printed).1, byte_s, rates);
            }
        }
        self.world.step();
        // Field by field from here: the model, the world and the robots'
        // views are borrowed apart, once for the step.
        let model = self.robot.as_deref_mut().expect("the robot model");
        model.take_due(self.ticks);
        let mut k = 0;
        while k < model.due.len() {
            let (t, id) = model.due[k];
            let i = self.world.bodies().slot(id);
            model.reschedule(k, i, self.ticks);
            let b = self.world.bodies_mut();
            let message = self.controllers[i].message_tx(&mut robot_view(
                model,
                b,
                &mut self.rngs,
                &mut self.leds,
                &mut self.printed,
                i,
                t,
            ));
            if let Some(m) = message {
                model.broadcast(&self.world, i, m, t);
            }
            if let Some(log) = self.log.as_mut() {
                log.mark(i, model.inbox.len());
            }
            k += 1;
        }
        let inbox = std::mem::take(&mut model.inbox);
        if let Some(log) = self.log.as_mut() {
            log.fill(&self.world.bodies().ids, inbox.iter().map(|d| (d.to, d.message, d.reception)));
        }
        let b = self.world.bodies_mut();
        for d in &inbox {
            let i = d.to as usize;
            let mut kilo = robot_view(model, b, &mut self.rngs, &mut self.leds, &mut self.printed, i, d.time);
            self.controllers[i].message_rx(&mut kilo, &d.message, &d.reception);
        }
        model.inbox = inbox;
        model.inbox.clear();
        self.ticks += 1;
    }
}

/// Robot `i`'s view under the robot model at swarm time `t`, in its current
/// loop, from the emulator's fields borrowed one by one (so that the model
/// and the world stay usable beside it).
#[inline]
fn robot_view<'a>(
    model: &'a RobotModel,
    b: &'a mut Bodies,
    rngs: &'a mut [StreamRng],
    leds: &'a mut [Led],
    printed: &'a mut [(u32, u32)],
    i: usize,
    t: f64,
) -> Kilo<'a> {
    let clock = &model.clocks[i];
    Kilo {
        uid: b.ids[i],
        ticks: clock.loops.saturating_sub(1),
        rng: &mut rngs[i],
        motion: &mut b.motion[i],
        led: &mut leds[i],
        clock: OwnClock::At { time: t, ticks_hz: clock.ticks_hz },
        calibration: Some(&model.tables[i]),
        printed: &mut printed[i],
    }
}

/// `v` reordered so that element `k` is the old `v[order[k]]`, without cloning.
pub(crate) fn reorder_vec<T>(v: Vec<T>, order: &[u32]) -> Vec<T> {
    let mut slots: Vec<Option<T>> = v.into_iter().map(Some).collect();
    order.iter().map(|&k| slots[k as usize].take().expect("a permutation")).collect()
}
