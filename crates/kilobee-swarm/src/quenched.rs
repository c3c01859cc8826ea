//! The quenched level: agents at fixed positions, each using the fractions among
//! its own neighbours (`f_j = 0` with no neighbours). The neighbour lists are
//! made once per configuration and never change.

use kilobee_model::{Dance, Model, Swarm};
use kilobee_space::Csr;
use rand::Rng;

use crate::Engine;

/// One state per agent and a fixed neighbour list.
///
/// Agent `i` starts in the state given by its rank in `swarm.initial()` (the
/// first `n_0` agents uncommitted, the next `n_1` dancing for site 1, ...);
/// with random positions that is a random assignment.
#[derive(Debug, Clone)]
pub struct Quenched {
    model: Model,
    neighbours: Csr,
    site: Vec<u8>,
    next: Vec<u8>,
    /// Dance steps left, including the current one ([`Dance::Fixed`] only).
    remaining: Vec<u32>,
    counts: Vec<u64>,
    seen: Vec<u32>,
    p: Vec<f64>,
    dancing: Vec<f64>,
}

impl Quenched {
    /// A quenched swarm whose agent `i` hears the agents in
    /// `neighbours.neighbours(i)`; states start as in [`Swarm::states_by_rank`].
    ///
    /// # Panics
    ///
    /// When the neighbour list does not have `swarm.n()` nodes.
    pub fn new(model: &Model, swarm: &Swarm, neighbours: Csr) -> Self {
        assert_eq!(neighbours.len() as u64, swarm.n(), "one neighbour list per agent");
        let (site, remaining) = crate::initial_states(model, swarm);
        let k = model.k();
        Quenched {
            model: model.clone(),
            neighbours,
            next: site.clone(),
            site,
            remaining,
            counts: swarm.initial().to_vec(),
            seen: vec![0; k + 1],
            p: vec![0.0; k],
            dancing: vec![0.0; k],
        }
    }

    /// The fixed neighbour lists (who hears whom).
    pub fn neighbours(&self) -> &Csr {
        &self.neighbours
    }

    /// Each agent's state: 0 uncommitted, `j` dancing for site `j`.
    pub fn states(&self) -> &[u8] {
        &self.site
    }
}

impl Engine for Quenched {
    fn counts(&self) -> &[u64] {
        &self.counts
    }

    /// One synchronous step: every agent updates from its neighbours' states
    /// at time t.
    ///
    /// # Complexity
    ///
    /// O(N + edges) per step.
    fn step<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let k = self.model.k();
        self.counts.fill(0);
        for i in 0..self.site.len() {
            let s = self.site[i];
            let new = if s == 0 {
                let nb = self.neighbours.neighbours(i);
                self.seen.fill(0);
                for &j in nb {
                    self.seen[self.site[j as usize] as usize] += 1;
                }
                let deg = nb.len().max(1) as f64;
                for (f, &c) in self.dancing.iter_mut().zip(&self.seen[1..]) {
                    *f = c as f64 / deg;
                }
                self.model.commit_probabilities(&self.dancing, &mut self.p);
                let u = kilobee_random::uniform(rng);
                let mut cumulative = 0.0;
                let mut chosen = 0u8;
                for (j, &p) in self.p.iter().enumerate() {
                    cumulative += p;
                    if u < cumulative {
                        chosen = j as u8 + 1;
                        break;
                    }
                }
                if chosen != 0 && self.model.dance() == Dance::Fixed {
                    self.remaining[i] = self.model.quality(chosen as usize) as u32;
                }
                chosen
            } else {
                match self.model.dance() {
                    Dance::Geometric => {
                        let u = kilobee_random::uniform(rng);
                        if u < self.model.stop_rate(s as usize) { 0 } else { s }
                    }
                    Dance::Fixed => {
                        self.remaining[i] -= 1;
                        if self.remaining[i] == 0 { 0 } else { s }
                    }
                }
            };
            self.next[i] = new;
            self.counts[new as usize] += 1;
        }
        debug_assert_eq!(self.counts.len(), k + 1);
        std::mem::swap(&mut self.site, &mut self.next);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::well_mixed::Agents;
    use kilobee_model::Site;
    use kilobee_random::stream;
    use kilobee_space::Arena;

    fn mean_f2<E: Engine>(mut make: impl FnMut(u64) -> E, n: f64, reps: u64, steps: u64, transient: u64) -> (f64, f64) {
        let mut means = Vec::new();
        for rep in 0..reps {
            let mut e = make(rep);
            let mut rng = stream::rng(21, rep, stream::DYNAMICS);
            let mut sum = 0.0;
            for t in 0..steps {
                e.step(&mut rng);
                if t >= transient {
                    sum += e.counts()[2] as f64 / n;
                }
            }
            means.push(sum / (steps - transient) as f64);
        }
        let m = kilobee_model::stats::Moments::of(means);
        (m.mean, m.sem().unwrap_or(f64::INFINITY))
    }

    fn config(n: u64, r_int: f64, rep: u64) -> Csr {
        let arena = Arena::new(20.0, 3.3).unwrap();
        let pts = arena.place(n, &mut stream::rng(21, rep, stream::PLACEMENT)).unwrap();
        Csr::within(&pts, r_int)
    }

    #[test]
    fn below_contact_range_every_agent_is_isolated() {
        // r_int < d: nobody has neighbours, so p_j = (1 - lambda) pi_j and the
        // stationary state is the isolated closed form. Tolerance: 5 standard errors.
        for dance in [Dance::Geometric, Dance::Fixed] {
            let m = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, dance).unwrap();
            let swarm = Swarm::new(35, vec![5, 15, 15], 2).unwrap();
            let (mean, se) = mean_f2(|rep| Quenched::new(&m, &swarm, config(35, 3.0, rep)), 35.0, 200, 600, 100);
            let exact = m.isolated_stationary()[2];
            assert!((mean - exact).abs() < 5.0 * se, "{dance:?}: {mean} vs {exact} (se {se})");
        }
    }

    #[test]
    fn complete_graph_is_well_mixed_up_to_self_exclusion() {
        // r_int > 2R links everyone. An uncommitted agent then sees n_j / (N - 1)
        // instead of the well-mixed n_j / N: a relative shift of 1/N in the
        // imitation term. Tolerance: 5 combined standard errors plus that shift
        // bounded by lambda * f_2 / N.
        let m = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Geometric).unwrap();
        let swarm = Swarm::new(35, vec![5, 15, 15], 2).unwrap();
        let (q, se_q) = mean_f2(|rep| Quenched::new(&m, &swarm, config(35, 100.0, rep)), 35.0, 300, 800, 100);
        let (w, se_w) = mean_f2(|_| Agents::new(&m, &swarm).unwrap(), 35.0, 300, 800, 100);
        let tol = 5.0 * (se_q * se_q + se_w * se_w).sqrt() + 0.6 * w / 35.0;
        assert!((q - w).abs() < tol, "quenched {q} vs well-mixed {w} (tol {tol})");
    }

    #[test]
    fn lambda_zero_ignores_neighbours() {
        let m = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.0, Dance::Geometric).unwrap();
        let swarm = Swarm::uncommitted(35, 2).unwrap();
        let (mean, se) = mean_f2(|rep| Quenched::new(&m, &swarm, config(35, 6.5, rep)), 35.0, 200, 600, 100);
        let exact = m.isolated_stationary()[2];
        assert!((mean - exact).abs() < 5.0 * se, "{mean} vs {exact}");
    }

    #[test]
    fn counts_add_up() {
        let m = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.9, Dance::Fixed).unwrap();
        let swarm = Swarm::new(35, vec![5, 15, 15], 2).unwrap();
        let mut e = Quenched::new(&m, &swarm, config(35, 6.5, 0));
        let mut rng = stream::rng(0, 0, 0);
        for _ in 0..300 {
            e.step(&mut rng);
            assert_eq!(e.counts().iter().sum::<u64>(), 35);
        }
    }
}
