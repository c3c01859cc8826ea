//! Aggregated well-mixed engine: binomial draws on counts.
//!
//! Agents in the same state are exchangeable under global fractions, so a step
//! only needs how many of them move:
//! - geometric dances: `Bin(n_j, r_j)` dancers stop;
//! - fixed dances: agents are kept per remaining dance step in a ring of `q_j`
//!   slots, indexed by the step their dance ends; the slot that ends now empties
//!   and takes the new recruits, so a step is O(k) and not O(sum q_j);
//! - uncommitted agents commit as a multinomial `(n_0; p_1, .., p_k, rest)`,
//!   drawn as successive conditional binomials.
//!
//! `rand_distr`'s binomial sampler (BTPE) has O(1) expected cost, so a step costs
//! the same at N = 35 and N = 10^9.

use kilobee_model::{Dance, Model, Swarm};
use rand::Rng;
use rand_distr::{Binomial, Distribution};

use super::commit_probabilities;
use crate::Engine;

/// Counts per state; see the module docs.
#[derive(Debug, Clone)]
pub struct Counts {
    model: Model,
    counts: Vec<u64>,
    /// Fixed dances: `rings[j - 1][t mod q_j]` = dancers whose last step is t.
    rings: Vec<Vec<u64>>,
    t: u64,
    dancing: Vec<f64>,
    p: Vec<f64>,
    recruits: Vec<u64>,
}

fn binomial<R: Rng + ?Sized>(rng: &mut R, n: u64, p: f64) -> u64 {
    if n == 0 {
        return 0;
    }
    Binomial::new(n, p.clamp(0.0, 1.0)).expect("p clamped to [0, 1]").sample(rng)
}

impl Counts {
    /// The initial counts of `swarm`; dancers start a fresh dance at step 0.
    pub fn new(model: &Model, swarm: &Swarm) -> Self {
        let k = model.k();
        let rings = match model.dance() {
            Dance::Fixed => (1..=k)
                .map(|j| {
                    let q = model.quality(j) as usize;
                    let mut ring = vec![0; q];
                    // A fresh dance covers steps 0..q-1.
                    ring[(q - 1) % q] = swarm.initial()[j];
                    ring
                })
                .collect(),
            Dance::Geometric => Vec::new(),
        };
        Counts {
            model: model.clone(),
            counts: swarm.initial().to_vec(),
            rings,
            t: 0,
            dancing: vec![0.0; k],
            p: vec![0.0; k],
            recruits: vec![0; k],
        }
    }

    /// Draws how many uncommitted agents commit to each site.
    fn recruit<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        commit_probabilities(&self.model, &self.counts, &mut self.dancing, &mut self.p);
        let mut left = self.counts[0];
        let mut p_left = 1.0;
        for (r, &p) in self.recruits.iter_mut().zip(&self.p) {
            *r = if p_left > 0.0 { binomial(rng, left, p / p_left) } else { 0 };
            left -= *r;
            p_left -= p;
        }
    }
}

impl Engine for Counts {
    fn counts(&self) -> &[u64] {
        &self.counts
    }

    fn step<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        self.recruit(rng);
        let mut freed = 0;
        for j in 1..=self.model.k() {
            let recruits = self.recruits[j - 1];
            let stopping = match self.model.dance() {
                Dance::Geometric => binomial(rng, self.counts[j], self.model.stop_rate(j)),
                Dance::Fixed => {
                    let ring = &mut self.rings[j - 1];
                    let slot = (self.t % ring.len() as u64) as usize;
                    std::mem::replace(&mut ring[slot], recruits)
                }
            };
            self.counts[j] = self.counts[j] - stopping + recruits;
            self.counts[0] -= recruits;
            freed += stopping;
        }
        self.counts[0] += freed;
        self.t += 1;
    }
}
