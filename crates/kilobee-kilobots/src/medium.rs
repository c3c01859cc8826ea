//! The infrared medium: who hears whom.
//!
//! Robot i broadcasts every `period` loops at its own random phase. After
//! motion, each sender due this loop (in id order) is asked for its message;
//! every robot closer than the physical range receives it independently with
//! probability `success`, with a distance estimate `true + N(0, noise^2)`
//! (at least 0). All messages of a loop are then delivered in (sender,
//! receiver) order.

use kilobee_swarm::stream::StreamRng;
use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};

use crate::controller::Message;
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
    inbox: Vec<(u32, Message, f64)>,
}

impl Medium {
    /// A medium for `n` robots with phases drawn from `rng`.
    pub fn new(n: usize, period: u64, range: f64, success: f64, noise: f64, mut rng: StreamRng) -> Self {
        let mut by_phase = vec![Vec::new(); period as usize];
        for i in 0..n {
            by_phase[rng.random_range(0..period) as usize].push(i as u32);
        }
        Medium { period, by_phase, range, success, noise, rng, inbox: Vec::new() }
    }

    /// Robots that broadcast at loop `ticks`.
    pub fn senders(&self, ticks: u64) -> &[u32] {
        &self.by_phase[(ticks % self.period) as usize]
    }

    /// Queues the deliveries of `message` sent by `sender`.
    pub fn broadcast(&mut self, world: &World, sender: usize, message: Message) {
        let b = &world.bodies;
        let r2 = self.range * self.range;
        for &j in world.ir_candidates(sender) {
            let dx = b.x[j as usize] - b.x[sender];
            let dy = b.y[j as usize] - b.y[sender];
            let d2 = dx * dx + dy * dy;
            if d2 >= r2 {
                continue;
            }
            let u = (self.rng.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0);
            if u >= self.success {
                continue;
            }
            let z: f64 = if self.noise > 0.0 { StandardNormal.sample(&mut self.rng) } else { 0.0 };
            self.inbox.push((j, message, (d2.sqrt() + self.noise * z).max(0.0)));
        }
    }

    /// Takes this loop's deliveries: `(receiver, message, distance estimate)`.
    pub fn take_inbox(&mut self) -> Vec<(u32, Message, f64)> {
        std::mem::take(&mut self.inbox)
    }

    /// Gives back the (emptied) inbox so its allocation is reused.
    pub fn return_inbox(&mut self, mut inbox: Vec<(u32, Message, f64)>) {
        inbox.clear();
        self.inbox = inbox;
    }
}
