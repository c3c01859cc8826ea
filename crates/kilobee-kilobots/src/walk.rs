//! The persistent random walk (docs/emulator.md), as a controller part and as
//! a controller of its own.

use rand::Rng;
use rand_distr::{Distribution, Exp};

use crate::controller::{Controller, Kilo, Led, Message, Motion, Reception};
use crate::params::Params;

/// Walk durations in loops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkLoops {
    /// Mean of the exponential straight run, loops (not rounded: each run is
    /// rounded to whole loops, at least one).
    pub straight_mean: f64,
    /// Duration of a short turn, loops (272 by default).
    pub short_turn: u64,
    /// Duration of a long turn, loops (563 by default).
    pub long_turn: u64,
}

impl WalkLoops {
    /// The walk of `p.walk` converted to loops of `p.robot.loop_s`
    /// ([`Params::loops`] for the turns).
    pub fn new(p: &Params) -> Self {
        WalkLoops {
            straight_mean: p.walk.straight_mean / p.robot.loop_s,
            short_turn: p.loops(p.walk.short_turn),
            long_turn: p.loops(p.walk.long_turn),
        }
    }
}

/// Go straight for an exponential time, then turn left or right for a short
/// or a long turn (equal odds each), and repeat.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Walk {
    motion: Motion,
    left: u32,
}

impl Walk {
    /// The current leg's motion (straight or a turn; stopped before the
    /// first).
    pub fn leg(&self) -> Motion {
        self.motion
    }

    /// Loops left in the current leg.
    pub fn loops_left(&self) -> u32 {
        self.left
    }

    /// Starts a new straight run at the next tick.
    pub fn restart(&mut self) {
        self.left = 0;
        self.motion = Motion::Stop;
    }

    /// The motion for this loop.
    #[inline]
    pub fn tick<R: Rng + ?Sized>(&mut self, loops: &WalkLoops, rng: &mut R) -> Motion {
        if self.left == 0 {
            self.next_leg(loops, rng);
        }
        self.left -= 1;
        self.motion
    }

    /// A straight run ends in a turn, anything else in a straight run.
    #[cold]
    #[inline(never)]
    fn next_leg<R: Rng + ?Sized>(&mut self, loops: &WalkLoops, rng: &mut R) {
        if matches!(self.motion, Motion::Straight) {
            let u = rng.next_u64();
            self.motion = if u & 1 == 0 { Motion::Left } else { Motion::Right };
            self.left = (if u & 2 == 0 { loops.short_turn } else { loops.long_turn }).min(u32::MAX as u64) as u32;
        } else {
            self.motion = Motion::Straight;
            let t: f64 = Exp::new(1.0 / loops.straight_mean).expect("positive mean").sample(rng);
            self.left = (t.round().min(u32::MAX as f64) as u32).max(1);
        }
    }
}

/// Every robot walks and broadcasts its id (for contact and network studies).
#[derive(Debug, Clone)]
pub struct WalkController {
    loops: WalkLoops,
    walk: Walk,
}

impl WalkController {
    /// The walk: its current leg and loops left in it.
    pub fn walk(&self) -> &Walk {
        &self.walk
    }

    /// A walker with the walk of `params`, starting a straight run at its
    /// first loop (LED white, set in `setup`).
    pub fn new(params: &Params) -> Self {
        let mut walk = Walk::default();
        walk.restart();
        WalkController { loops: WalkLoops::new(params), walk }
    }
}

impl Controller for WalkController {
    fn setup(&mut self, kilo: &mut Kilo) {
        kilo.set_led(Led::White);
    }

    fn tick(&mut self, kilo: &mut Kilo) {
        let m = self.walk.tick(&self.loops, kilo.rng());
        kilo.set_motion(m);
    }

    fn message_tx(&mut self, kilo: &mut Kilo) -> Option<Message> {
        let mut data = [0u8; 9];
        data[..4].copy_from_slice(&kilo.uid().to_le_bytes());
        Some(Message::new(data))
    }

    fn message_rx(&mut self, _: &mut Kilo, _: &Message, _: &Reception) {}

    fn observed_state(&self) -> u8 {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobee_random::stream;

    #[test]
    fn straight_runs_follow_the_rounded_exponential_and_turns_are_fair() {
        // A run lasts max(1, round(t)) loops with t exponential of mean m, so
        // P(L <= k) = 1 - exp(-(k + 1/2) / m) for k >= 1. Both distribution
        // functions are steps at the integers: the sup over integers is the
        // Kolmogorov-Smirnov distance, compared with its 0.1% critical value.
        let loops = WalkLoops::new(&Params::default());
        let m = loops.straight_mean;
        let mut w = Walk::default();
        w.restart();
        let mut rng = stream::rng(2, 0, 0);
        let mut runs: Vec<u64> = Vec::new();
        // (left, right) x (short, long)
        let mut turns = [[0u64; 2]; 2];
        let mut current = (Motion::Stop, 0u64);
        while runs.len() < 20_000 {
            let motion = w.tick(&loops, &mut rng);
            if motion == current.0 {
                current.1 += 1;
                continue;
            }
            match current.0 {
                Motion::Straight => runs.push(current.1),
                Motion::Left | Motion::Right => {
                    let side = (current.0 == Motion::Right) as usize;
                    turns[side][(current.1 == loops.long_turn) as usize] += 1;
                }
                _ => {}
            }
            current = (motion, 1);
        }
        runs.sort_unstable();
        let n = runs.len() as f64;
        let cdf = |k: u64| 1.0 - (-(k as f64 + 0.5) / m).exp();
        let mut d: f64 = 0.0;
        let mut below = 0usize;
        for k in 1..=runs[runs.len() - 1] {
            while below < runs.len() && runs[below] <= k {
                below += 1;
            }
            d = d.max((below as f64 / n - cdf(k)).abs());
        }
        let critical = kilobee_analysis::ks_critical(runs.len(), 0.001);
        assert!(d < critical, "KS distance {d} >= {critical} over {} runs", runs.len());
        // Each of left/right x short/long has probability 1/4: binomial, 4.5 sd.
        let total: u64 = turns.iter().flatten().sum();
        for (side, row) in turns.iter().enumerate() {
            for (length, &c) in row.iter().enumerate() {
                let sd = (total as f64 * 0.25 * 0.75).sqrt();
                assert!(
                    (c as f64 - 0.25 * total as f64).abs() < 4.5 * sd,
                    "side {side} length {length}: {c} of {total}"
                );
            }
        }
        let left = turns[0][0] + turns[0][1];
        assert!(
            (left as f64 - 0.5 * total as f64).abs() < 4.5 * (0.25 * total as f64).sqrt(),
            "left {left} of {total}"
        );
    }

    #[test]
    fn straight_runs_are_exponential_and_turns_fixed() {
        let loops = WalkLoops::new(&Params::default());
        let mut w = Walk::default();
        w.restart();
        let mut rng = stream::rng(1, 0, 0);
        let (mut runs, mut total, mut turns) = (0u64, 0u64, [0u64; 2]);
        let mut current = (Motion::Stop, 0u64);
        for _ in 0..5_000_000 {
            let m = w.tick(&loops, &mut rng);
            if m == current.0 {
                current.1 += 1;
                continue;
            }
            match current.0 {
                Motion::Straight => {
                    runs += 1;
                    total += current.1;
                }
                Motion::Left | Motion::Right => {
                    assert!(current.1 == loops.short_turn || current.1 == loops.long_turn, "turn of {}", current.1);
                    turns[(current.1 == loops.long_turn) as usize] += 1;
                }
                _ => {}
            }
            current = (m, 1);
        }
        // Mean straight run within 4 standard errors (exponential: sd = mean).
        let mean = total as f64 / runs as f64;
        let se = loops.straight_mean / (runs as f64).sqrt();
        assert!((mean - loops.straight_mean).abs() < 4.0 * se + 0.5, "{mean} vs {}", loops.straight_mean);
        let frac = turns[0] as f64 / (turns[0] + turns[1]) as f64;
        assert!((frac - 0.5).abs() < 4.0 * (0.25 / (turns[0] + turns[1]) as f64).sqrt());
    }
}
