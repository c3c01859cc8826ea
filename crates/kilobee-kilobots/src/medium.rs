//! The infrared medium: who hears whom.
//!
//! Robot i broadcasts every `period` loops at its own random phase. After
//! motion, each sender due this loop (in slot order) is asked for its message;
//! every robot closer than the physical range receives it independently with
//! probability `success`, with a distance estimate `true + N(0, noise^2)`
//! (at least 0). All messages of a loop are then delivered in the order they
//! were sent (senders in slot order; receivers in the cell list's order,
//! which depends only on the state).

use kilobee_random::stream::StreamRng;
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};

use crate::controller::{Message, Reception};
use crate::world::World;

/// Broadcast schedule and channel of one swarm.
#[derive(Debug, Clone)]
pub struct Medium {
    period: u64,
    /// Robots by broadcast phase.
    by_phase: Vec<Vec<u32>>,
    range: f64,
    success: f64,
    noise: f64,
    rng: StreamRng,
    inbox: Vec<(u32, Message, Reception)>,
    /// Receivers of one broadcast: (robot, squared distance).
    scratch: Vec<(u32, f64)>,
}

impl Medium {
    /// A medium for `n` robots with phases drawn from `rng`.
    pub fn new(n: usize, period: u64, range: f64, success: f64, noise: f64, mut rng: StreamRng) -> Self {
        let mut by_phase = vec![Vec::new(); period as usize];
        for i in 0..n {
            by_phase[rng.random_range(0..period) as usize].push(i as u32);
        }
        Medium { period, by_phase, range, success, noise, rng, inbox: Vec::new(), scratch: Vec::new() }
    }

    /// A medium that schedules nobody: the robot model's swarms, whose
    /// broadcasts run on the robots' own clocks ([`crate::robot_model`]).
    pub fn silent() -> Self {
        let rng = kilobee_random::stream::rng(0, 0, kilobee_random::stream::MEDIUM);
        Medium::new(0, 1, 0.0, 0.0, 0.0, rng)
    }

    /// Follows a storage reorder: `order[k]` is the old slot of new slot `k`.
    pub fn permute(&mut self, order: &[u32]) {
        let mut new_slot = vec![0u32; order.len()];
        for (k, &old) in order.iter().enumerate() {
            new_slot[old as usize] = k as u32;
        }
        for list in &mut self.by_phase {
            for s in list.iter_mut() {
                *s = new_slot[*s as usize];
            }
            list.sort_unstable();
        }
    }

    /// Robots (slots) that broadcast at loop `ticks`.
    pub fn senders(&self, ticks: u64) -> &[u32] {
        &self.by_phase[self.phase(ticks)]
    }

    pub(crate) fn phase(&self, ticks: u64) -> usize {
        (ticks % self.period) as usize
    }

    pub(crate) fn senders_in(&self, phase: usize) -> usize {
        self.by_phase[phase].len()
    }

    pub(crate) fn sender(&self, phase: usize, s: usize) -> usize {
        self.by_phase[phase][s] as usize
    }

    /// Queues the deliveries of `message` sent by `sender`.
    ///
    /// The receivers in range are collected first, then each draws its
    /// reception, then each received message its distance noise: the lists
    /// are compacted without a branch on the (random) outcomes.
    pub fn broadcast(&mut self, world: &World, sender: usize, message: Message) {
        let pos = world.bodies().positions();
        let r2 = self.range * self.range;
        let (x, y) = (pos[sender][0], pos[sender][1]);
        let near = &mut self.scratch;
        near.resize(pos.len(), (0, 0.0));
        let mut count = 0;
        // Candidates come in the cell list's order, fixed by the state; they
        // are distinct robots other than the sender, so fewer than N.
        world.for_each_ir_candidate(sender, |j| {
            let (dx, dy) = (pos[j][0] - x, pos[j][1] - y);
            let d2 = dx * dx + dy * dy;
            near[count] = (j as u32, d2);
            count += (d2 < r2) as usize;
        });
        let mut kept = 0;
        for k in 0..count {
            let u = kilobee_random::uniform(&mut self.rng);
            near[kept] = near[k];
            kept += (u < self.success) as usize;
        }
        for &(j, d2) in &near[..kept] {
            let z: f64 = if self.noise > 0.0 { StandardNormal.sample(&mut self.rng) } else { 0.0 };
            let distance = (d2.sqrt() + self.noise * z).max(0.0);
            self.inbox.push((j, message, Reception { distance, measurement: None }));
        }
    }

    /// Deliveries queued so far this loop (the emulator's delivery log
    /// tells senders apart by it).
    pub(crate) fn queued(&self) -> usize {
        self.inbox.len()
    }

    /// Bytes the medium holds on the heap (what a checkpoint copies): the
    /// schedule and the scratch lists' room.
    pub(crate) fn heap_bytes(&self) -> usize {
        let schedule: usize = self.by_phase.iter().map(|l| 24 + 4 * l.capacity()).sum();
        schedule
            + self.inbox.capacity() * std::mem::size_of::<(u32, Message, Reception)>()
            + self.scratch.capacity() * 16
    }

    /// Takes this loop's deliveries: `(receiver, message, distance estimate)`.
    pub fn take_inbox(&mut self) -> Vec<(u32, Message, Reception)> {
        std::mem::take(&mut self.inbox)
    }

    /// Gives back the (emptied) inbox so its allocation is reused.
    pub fn return_inbox(&mut self, mut inbox: Vec<(u32, Message, Reception)>) {
        inbox.clear();
        self.inbox = inbox;
    }
}
