//! Per-agent well-mixed engine: the reference implementation.

use kilobee_model::{Dance, Model, ParamError, Swarm};
use rand::Rng;

use super::commit_probabilities;
use crate::Engine;

/// Largest swarm for the per-agent engine (1 byte per agent, plus 4 with
/// [`Dance::Fixed`]); use [`Counts`](super::Counts) beyond.
pub const MAX_AGENTS: u64 = 1_000_000_000;

/// 2^53: draws are `kilobee_random::bits53`, the top 53 bits of a u64.
const SCALE: f64 = 9_007_199_254_740_992.0;

/// `u < threshold(p)` for a 53-bit `u` has probability `p` (to 2^-53).
fn threshold(p: f64) -> u64 {
    (p.clamp(0.0, 1.0) * SCALE).ceil() as u64
}

/// One state per agent; every step each agent draws at most one random number.
#[derive(Debug, Clone)]
pub struct Agents {
    model: Model,
    /// 0 = uncommitted, j = dancing for site j.
    site: Vec<u8>,
    /// Dance steps left, including the current one ([`Dance::Fixed`] only).
    remaining: Vec<u32>,
    counts: Vec<u64>,
    next: Vec<u64>,
    dancing: Vec<f64>,
    p: Vec<f64>,
    commit: Vec<u64>,
    stop: Vec<u64>,
}

impl Agents {
    /// Agents in the initial states of `swarm`; dancers start a fresh dance.
    ///
    /// # Errors
    ///
    /// When `swarm.n` exceeds [`MAX_AGENTS`].
    pub fn new(model: &Model, swarm: &Swarm) -> Result<Self, ParamError> {
        if swarm.n() > MAX_AGENTS {
            return Err(ParamError::new(
                "swarm.n",
                swarm.n(),
                format!("at most {MAX_AGENTS} with engine = \"agents\" (engine = \"counts\" has no limit)"),
            ));
        }
        let k = model.k();
        let (site, remaining) = crate::initial_states(model, swarm);
        // Index 0 unused so that `stop[site]` needs no offset.
        let stop = std::iter::once(0).chain((1..=k).map(|j| threshold(model.stop_rate(j)))).collect();
        Ok(Agents {
            model: model.clone(),
            site,
            remaining,
            counts: swarm.initial().to_vec(),
            next: vec![0; k + 1],
            dancing: vec![0.0; k],
            p: vec![0.0; k],
            commit: vec![0; k],
            stop,
        })
    }

    /// The state of every agent, `0` = uncommitted.
    pub fn sites(&self) -> &[u8] {
        &self.site
    }
}

/// The first site whose cumulative threshold exceeds `u`, or 0 (stay).
#[inline]
fn choose(commit: &[u64], u: u64) -> u8 {
    for (j, &t) in commit.iter().enumerate() {
        if u < t {
            return j as u8 + 1;
        }
    }
    0
}

impl Engine for Agents {
    fn counts(&self) -> &[u64] {
        &self.counts
    }

    fn step<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        commit_probabilities(&self.model, &self.counts, &mut self.dancing, &mut self.p);
        let mut cumulative = 0.0;
        for (t, &p) in self.commit.iter_mut().zip(&self.p) {
            cumulative += p;
            *t = threshold(cumulative);
        }
        self.next.fill(0);
        let commit = &self.commit[..];
        match self.model.dance() {
            Dance::Geometric => {
                for s in self.site.iter_mut() {
                    let u = kilobee_random::bits53(rng);
                    if *s == 0 {
                        *s = choose(commit, u);
                    } else if u < self.stop[*s as usize] {
                        *s = 0;
                    }
                    self.next[*s as usize] += 1;
                }
            }
            Dance::Fixed => {
                let quality: Vec<u32> = (1..=self.model.k()).map(|j| self.model.quality(j) as u32).collect();
                for (s, left) in self.site.iter_mut().zip(self.remaining.iter_mut()) {
                    if *s == 0 {
                        *s = choose(commit, kilobee_random::bits53(rng));
                        if *s != 0 {
                            *left = quality[*s as usize - 1];
                        }
                    } else {
                        *left -= 1;
                        if *left == 0 {
                            *s = 0;
                        }
                    }
                    self.next[*s as usize] += 1;
                }
            }
        }
        std::mem::swap(&mut self.counts, &mut self.next);
    }
}
