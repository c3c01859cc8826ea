//! One emulated swarm, stepped loop by loop in a fixed order:
//!
//! 1. every controller's `tick`, in slot order (it sets motors and LED);
//! 2. the world: motion, then contact resolution;
//! 3. the medium: due senders' `message_tx` (in slot order), then every
//!    `message_rx` (in the order sent);
//! 4. the loop counter advances.

use kilobee_random::stream::StreamRng;

use crate::bodies::Bodies;
use crate::controller::{Controller, Kilo, Led};
use crate::medium::Medium;
use crate::world::World;

/// A swarm of robots running controllers of type `C`.
pub struct Emulator<C: Controller> {
    /// The physics: arena, bodies, kinematics and contact solver.
    pub world: World,
    /// The infrared channel: broadcast schedule, range, success and noise.
    pub medium: Medium,
    controllers: Vec<C>,
    rngs: Vec<StreamRng>,
    leds: Vec<Led>,
    /// Serial output of each robot's current loop: (lines, bytes).
    printed: Vec<(u32, u32)>,
    ticks: u64,
    reorder_every: u64,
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
        };
        for i in 0..n {
            let (c, mut kilo) = e.kilo(i);
            c.setup(&mut kilo);
        }
        e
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
            clock_ticks: None,
            calibration: None,
            printed: &mut self.printed[i],
        };
        (&mut self.controllers[i], kilo)
    }

    /// Loops run so far.
    pub fn ticks(&self) -> u64 {
        self.ticks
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
    }

    /// One controller loop for every robot.
    pub fn step(&mut self) {
        if self.reorder_every > 0 && self.ticks > 0 && self.ticks.is_multiple_of(self.reorder_every) {
            self.reorder();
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
            c.tick(&mut Kilo { uid, ticks, rng, motion, led, clock_ticks: None, calibration: None, printed });
        }
        self.world.step();
        let phase = self.medium.phase(self.ticks);
        for s in 0..self.medium.senders_in(phase) {
            let i = self.medium.sender(phase, s);
            let (c, mut kilo) = self.kilo(i);
            if let Some(m) = c.message_tx(&mut kilo) {
                self.medium.broadcast(&self.world, i, m);
            }
        }
        let inbox = self.medium.take_inbox();
        for (j, m, r) in &inbox {
            let (c, mut kilo) = self.kilo(*j as usize);
            c.message_rx(&mut kilo, m, r);
        }
        self.medium.return_inbox(inbox);
        self.ticks += 1;
    }
}

/// `v` reordered so that element `k` is the old `v[order[k]]`, without cloning.
fn reorder_vec<T>(v: Vec<T>, order: &[u32]) -> Vec<T> {
    let mut slots: Vec<Option<T>> = v.into_iter().map(Some).collect();
    order.iter().map(|&k| slots[k as usize].take().expect("a permutation")).collect()
}
