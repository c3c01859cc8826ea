//! The optimiser: Nelder–Mead in transformed coordinates, deterministic
//! (no random restarts; ties broken by vertex order), from the parameters'
//! current values.
//!
//! Each parameter is moved in coordinates where every real number is a
//! valid value: `log x` for positive ones (reach, spreads, rates), `logit x`
//! for probabilities (`ir.peak`, `ir.success`), `x` itself for
//! `ir.distance_bias` (a log already). The first simplex is the start and
//! one vertex per parameter [`NelderMead::step`] away along its axis (0.25:
//! about 28% in a log coordinate). Standard coefficients: reflection 1,
//! expansion 2, contraction 1/2, shrink 1/2. A round ends when the
//! simplex's values lie within [`NelderMead::tolerance`] of each other and
//! its vertices within `tolerance` in every coordinate; the next round
//! starts a fresh simplex at the best point, until a round improves on it by
//! no more than the tolerance or [`NelderMead::max_evaluations`]
//! evaluations are made.
//!
//! A candidate the scenario refuses (a spread above 3) has an infinite
//! loss, so the simplex turns away from it.

/// How a parameter is moved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transform {
    /// `log x`: a positive value.
    Log,
    /// `logit x`: a value in (0, 1).
    Logit,
    /// `x`: any value.
    Identity,
}

impl Transform {
    /// The transform of a dotted scenario key: logit for `ir.peak` and
    /// `ir.success`, identity for `ir.distance_bias`, log otherwise.
    pub fn of_key(key: &str) -> Transform {
        let last = key.rsplit('.').next().unwrap_or(key);
        match last {
            "peak" | "success" => Transform::Logit,
            "distance_bias" => Transform::Identity,
            _ => Transform::Log,
        }
    }

    /// The coordinate of value `x`. A value on the edge of its range (a
    /// spread of 0, a peak of 0 or 1) starts just inside it: 0.01 for a log,
    /// 0.01 or 0.99 for a logit.
    pub fn to_coordinate(self, x: f64) -> f64 {
        match self {
            Transform::Log => {
                if x > 0.0 {
                    x.ln()
                } else {
                    0.01f64.ln()
                }
            }
            Transform::Logit => {
                let p = if x > 0.0 && x < 1.0 { x } else { x.clamp(0.01, 0.99) };
                (p / (1.0 - p)).ln()
            }
            Transform::Identity => x,
        }
    }

    /// The value at coordinate `u`.
    pub fn value(self, u: f64) -> f64 {
        match self {
            Transform::Log => u.exp(),
            Transform::Logit => 1.0 / (1.0 + (-u).exp()),
            Transform::Identity => u,
        }
    }
}

/// Nelder–Mead's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NelderMead {
    /// Evaluations at most (the first simplex included).
    pub max_evaluations: usize,
    /// Size of the first simplex in each coordinate.
    pub step: f64,
    /// Convergence in values and coordinates.
    pub tolerance: f64,
}

impl Default for NelderMead {
    fn default() -> Self {
        NelderMead { max_evaluations: 80, step: 0.25, tolerance: 1e-3 }
    }
}

/// The best point found.
#[derive(Debug, Clone, PartialEq)]
pub struct Minimum {
    /// Its coordinates.
    pub x: Vec<f64>,
    /// Its value.
    pub value: f64,
    /// Evaluations made.
    pub evaluations: usize,
    /// Whether it stopped because a round no longer improved (rather than at
    /// the evaluation limit).
    pub converged: bool,
}

impl NelderMead {
    /// Minimises `f` from `x0`, in rounds: a round is a Nelder–Mead run from
    /// a fresh simplex around the best point so far, until it converges;
    /// after a round that improved the best value by more than the
    /// tolerance, another starts (a simplex that has collapsed along a steep
    /// direction, as the loop duration's is, may stop short of the minimum
    /// along the others; a fresh one checks). It stops when a round no
    /// longer improves, or at [`NelderMead::max_evaluations`]. `f` returns
    /// `Err` to stop (a failed simulation); a non-finite value is a point to
    /// avoid.
    ///
    /// # Errors
    ///
    /// The first error `f` returns.
    pub fn minimise<E>(&self, x0: &[f64], f: &mut dyn FnMut(&[f64]) -> Result<f64, E>) -> Result<Minimum, E> {
        self.minimise_with_steps(x0, &vec![self.step; x0.len()], f)
    }

    /// As [`NelderMead::minimise`], with the first simplex `steps[k]` away
    /// from `x0` along coordinate `k` (each round's).
    ///
    /// # Errors
    ///
    /// The first error `f` returns.
    pub fn minimise_with_steps<E>(
        &self,
        x0: &[f64],
        steps: &[f64],
        f: &mut dyn FnMut(&[f64]) -> Result<f64, E>,
    ) -> Result<Minimum, E> {
        let mut evaluations = 1;
        let v0 = finite(f(x0)?);
        let mut best = (x0.to_vec(), v0);
        if x0.is_empty() {
            return Ok(Minimum { x: best.0, value: best.1, evaluations, converged: true });
        }
        loop {
            let budget = self.max_evaluations.saturating_sub(evaluations);
            if budget == 0 {
                return Ok(Minimum { x: best.0, value: best.1, evaluations, converged: false });
            }
            let (x, v, used, converged) = self.run(&best.0, best.1, steps, budget, f)?;
            evaluations += used;
            let improved = v < best.1 - self.tolerance;
            if v < best.1 {
                best = (x, v);
            }
            if !converged || !improved {
                return Ok(Minimum { x: best.0, value: best.1, evaluations, converged });
            }
        }
    }

    /// One round from `x0` (whose value `v0` is known) with at most
    /// `budget` evaluations: (best point, its value, evaluations, converged).
    fn run<E>(
        &self,
        x0: &[f64],
        v0: f64,
        steps: &[f64],
        budget: usize,
        f: &mut dyn FnMut(&[f64]) -> Result<f64, E>,
    ) -> Result<(Vec<f64>, f64, usize, bool), E> {
        let n = x0.len();
        let mut evaluations = 0;
        let mut eval = |x: &[f64], evaluations: &mut usize| -> Result<f64, E> {
            *evaluations += 1;
            Ok(finite(f(x)?))
        };
        let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
        simplex.push((x0.to_vec(), v0));
        for i in 0..n {
            if evaluations >= budget {
                break;
            }
            let mut x = x0.to_vec();
            x[i] += steps[i];
            let v = eval(&x, &mut evaluations)?;
            simplex.push((x, v));
        }
        let mut converged = false;
        while simplex.len() == n + 1 && evaluations < budget {
            // Stable sort: ties keep their order, so the run is reproducible.
            simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
            let (best, worst) = (simplex[0].1, simplex[n].1);
            let spread = (0..n)
                .map(|k| simplex.iter().map(|s| (s.0[k] - simplex[0].0[k]).abs()).fold(0.0, f64::max))
                .fold(0.0, f64::max);
            if (worst - best).abs() <= self.tolerance && spread <= self.tolerance {
                converged = true;
                break;
            }
            let centroid: Vec<f64> =
                (0..n).map(|k| simplex[..n].iter().map(|s| s.0[k]).sum::<f64>() / n as f64).collect();
            let along =
                |t: f64| -> Vec<f64> { (0..n).map(|k| centroid[k] + t * (simplex[n].0[k] - centroid[k])).collect() };
            let xr = along(-1.0);
            let vr = eval(&xr, &mut evaluations)?;
            if vr < simplex[0].1 {
                if evaluations >= budget {
                    simplex[n] = (xr, vr);
                    break;
                }
                let xe = along(-2.0);
                let ve = eval(&xe, &mut evaluations)?;
                simplex[n] = if ve < vr { (xe, ve) } else { (xr, vr) };
                continue;
            }
            if vr < simplex[n - 1].1 {
                simplex[n] = (xr, vr);
                continue;
            }
            if evaluations >= budget {
                break;
            }
            // Contraction: outside when the reflection beats the worst, inside otherwise.
            let t = if vr < simplex[n].1 { -0.5 } else { 0.5 };
            let xc = along(t);
            let vc = eval(&xc, &mut evaluations)?;
            if vc < simplex[n].1.min(vr) {
                simplex[n] = (xc, vc);
                continue;
            }
            // Shrink towards the best.
            for i in 1..=n {
                if evaluations >= budget {
                    break;
                }
                let x: Vec<f64> = (0..n).map(|k| simplex[0].0[k] + 0.5 * (simplex[i].0[k] - simplex[0].0[k])).collect();
                let v = eval(&x, &mut evaluations)?;
                simplex[i] = (x, v);
            }
        }
        let best = simplex.into_iter().min_by(|a, b| a.1.total_cmp(&b.1)).expect("a simplex has a vertex");
        Ok((best.0, best.1, evaluations, converged))
    }
}

/// A value, or infinity for a point to avoid.
fn finite(v: f64) -> f64 {
    if v.is_finite() { v } else { f64::INFINITY }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_finds_the_minimum_of_rosenbrock_and_of_a_quadratic() {
        let nm = NelderMead { max_evaluations: 5000, step: 0.5, tolerance: 1e-9 };
        let mut rosen =
            |x: &[f64]| -> Result<f64, ()> { Ok((1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2)) };
        let m = nm.minimise(&[-1.2, 1.0], &mut rosen).unwrap();
        assert!(m.converged, "{m:?}");
        assert!((m.x[0] - 1.0).abs() < 1e-4 && (m.x[1] - 1.0).abs() < 1e-4, "{m:?}");
        let mut quad = |x: &[f64]| -> Result<f64, ()> {
            Ok((x[0] - 3.0).powi(2) + 2.0 * (x[1] + 1.0).powi(2) + (x[2] - 0.5).powi(2))
        };
        let m = nm.minimise(&[0.0, 0.0, 0.0], &mut quad).unwrap();
        assert!(m.value < 1e-12, "{m:?}");
        // The same start gives the same path: deterministic.
        let again = nm.minimise(&[0.0, 0.0, 0.0], &mut quad).unwrap();
        assert_eq!(m, again);
    }

    #[test]
    fn it_stops_at_the_evaluation_limit_and_avoids_refused_points() {
        let nm = NelderMead { max_evaluations: 25, ..NelderMead::default() };
        let mut count = 0;
        // Refused (infinite) left of 0.
        let mut f = |x: &[f64]| -> Result<f64, ()> {
            count += 1;
            Ok(if x[0] < 0.0 { f64::NAN } else { (x[0] - 0.1).powi(2) + (x[1] - 2.0).powi(2) })
        };
        let m = nm.minimise(&[1.0, 1.0], &mut f).unwrap();
        assert_eq!(m.evaluations, 25);
        assert!(m.x[0] >= 0.0 && m.value < 0.05, "{m:?}");
        assert_eq!(count, 25);
        let e = nm.minimise(&[1.0], &mut |_| Err::<f64, &str>("failed")).unwrap_err();
        assert_eq!(e, "failed");
    }

    #[test]
    fn transforms_round_trip_and_keep_values_in_range() {
        for (key, x) in
            [("ir.peak", 0.8), ("ir.rx_spread", 0.5), ("ir.distance_bias", -0.2), ("robot.serial_baud", 38400.0)]
        {
            let t = Transform::of_key(key);
            assert!((t.value(t.to_coordinate(x)) - x).abs() < 1e-9 * x.abs().max(1.0), "{key}");
        }
        assert_eq!(Transform::of_key("ir.peak"), Transform::Logit);
        assert!(Transform::Logit.value(40.0) <= 1.0 && Transform::Log.value(-40.0) > 0.0);
        assert_eq!(Transform::Log.to_coordinate(0.0), 0.01f64.ln());
        // A small positive value is its own: a loop of 0.3 ms.
        assert_eq!(Transform::Log.to_coordinate(0.0003), 0.0003f64.ln());
        assert_eq!(Transform::Logit.to_coordinate(1.0), Transform::Logit.to_coordinate(0.99));
    }
}
