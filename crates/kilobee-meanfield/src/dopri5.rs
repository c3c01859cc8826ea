//! Dormand–Prince 5(4): an explicit Runge–Kutta pair with adaptive,
//! error-controlled steps (Hairer, Nørsett & Wanner, *Solving ODEs I*, II.4).

use thiserror::Error;

/// Why an integration stopped early.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OdeError {
    /// An output time (first value) is not finite or comes before the previous
    /// output time or the start time (second value).
    #[error("output times must be finite, increasing and not before the start time (got {0} after {1})")]
    Times(f64, f64),
    #[error("step size underflow at t = {0}: the system is too stiff for an explicit method")]
    /// The step size shrank to rounding level at time `t` (the value) without
    /// meeting the tolerances.
    StepUnderflow(f64),
    #[error("more than {max} steps before t = {t}; raise max_steps or loosen the tolerances")]
    /// More than [`Dopri5::max_steps`] step attempts were needed.
    MaxSteps {
        /// The limit, [`Dopri5::max_steps`].
        max: usize,
        /// Time reached when the limit was hit.
        t: f64,
    },
    #[error("the solution is not finite at t = {0}")]
    /// The solution or its error estimate became NaN or infinite at time `t`
    /// (the value).
    NonFinite(f64),
}

/// Integration settings. Defaults suit the decision model's fractions, which
/// live in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5 {
    /// Relative tolerance per component. Default 1e-10: tight enough for the
    /// closed-form tests; 1e-6 is ~5x faster for plotting.
    pub rtol: f64,
    /// Absolute tolerance per component. Default 1e-12.
    pub atol: f64,
    /// Most accepted plus rejected steps before giving up. Default 10^7.
    pub max_steps: usize,
}

impl Default for Dopri5 {
    fn default() -> Self {
        Dopri5 { rtol: 1e-10, atol: 1e-12, max_steps: 10_000_000 }
    }
}

/// Counters of one integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct OdeStats {
    /// Steps that met the tolerances and advanced the solution.
    pub accepted: usize,
    /// Step attempts thrown away and retried with a smaller step.
    pub rejected: usize,
}

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
/// Fifth- minus fourth-order weights: the local error estimate.
const E: [f64; 7] =
    [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];

impl Dopri5 {
    /// Integrates `dy/dt = rhs(t, y)` from `(t0, y0)` and calls `out(t, y)` at
    /// each of `times` (the step size is cut to land on them exactly).
    ///
    /// # Errors
    ///
    /// [`OdeError`] when `times` are not increasing from `t0`, the step size
    /// underflows, `max_steps` is exceeded, or the solution stops being finite.
    ///
    /// # Complexity
    ///
    /// Six evaluations of `rhs` per step attempt, O(dim) memory.
    pub fn solve<F, O, T>(&self, mut rhs: F, t0: f64, y0: &[f64], times: T, mut out: O) -> Result<OdeStats, OdeError>
    where
        F: FnMut(f64, &[f64], &mut [f64]),
        O: FnMut(f64, &[f64]),
        T: IntoIterator<Item = f64>,
    {
        let dim = y0.len();
        let mut stats = OdeStats::default();
        let mut t = t0;
        let mut y = y0.to_vec();
        let mut k = vec![vec![0.0; dim]; 7];
        let mut ytmp = vec![0.0; dim];
        let mut ynew = vec![0.0; dim];
        rhs(t, &y, &mut k[0]);
        let mut h = self.initial_step(&mut rhs, t, &y, &k[0], &mut ytmp, &mut ynew);
        let mut last = t0;
        for target in times {
            if !(target.is_finite() && target >= last) {
                return Err(OdeError::Times(target, last));
            }
            last = target;
            while t < target {
                if stats.accepted + stats.rejected >= self.max_steps {
                    return Err(OdeError::MaxSteps { max: self.max_steps, t });
                }
                // Land on the output time; keep the natural step for later.
                let hit = t + h >= target;
                let step = if hit { target - t } else { h };
                if step <= 16.0 * f64::EPSILON * t.abs().max(1.0) && !hit {
                    return Err(OdeError::StepUnderflow(t));
                }
                for s in 1..7 {
                    for i in 0..dim {
                        let mut acc = y[i];
                        for (j, kj) in k.iter().enumerate().take(s) {
                            acc += step * A[s][j] * kj[i];
                        }
                        ytmp[i] = acc;
                    }
                    rhs(t + C[s] * step, &ytmp, &mut k[s]);
                }
                // k[6] was evaluated at the 5th-order solution (FSAL), which is ytmp.
                ynew.copy_from_slice(&ytmp);
                let mut err = 0.0;
                for i in 0..dim {
                    let e: f64 = (0..7).map(|s| E[s] * k[s][i]).sum::<f64>() * step;
                    let scale = self.atol + self.rtol * y[i].abs().max(ynew[i].abs());
                    err += (e / scale) * (e / scale);
                }
                let err = (err / dim.max(1) as f64).sqrt();
                if !err.is_finite() {
                    return Err(OdeError::NonFinite(t));
                }
                let factor = if err == 0.0 { 5.0 } else { (0.9 * err.powf(-0.2)).clamp(0.2, 5.0) };
                if err <= 1.0 {
                    stats.accepted += 1;
                    t = if hit { target } else { t + step };
                    std::mem::swap(&mut y, &mut ynew);
                    k.swap(0, 6);
                    // A step cut short to hit an output time says little about h.
                    if !hit || factor < 1.0 {
                        h = step * factor;
                    }
                } else {
                    stats.rejected += 1;
                    h = step * factor.min(1.0);
                }
            }
            if y.iter().any(|v| !v.is_finite()) {
                return Err(OdeError::NonFinite(t));
            }
            out(target, &y);
        }
        Ok(stats)
    }

    /// Hairer's starting step estimate.
    fn initial_step<F>(&self, rhs: &mut F, t: f64, y: &[f64], f0: &[f64], ytmp: &mut [f64], f1: &mut [f64]) -> f64
    where
        F: FnMut(f64, &[f64], &mut [f64]),
    {
        let dim = y.len().max(1) as f64;
        let norm = |v: &[f64], y: &[f64]| -> f64 {
            (v.iter().zip(y).map(|(a, b)| (a / (self.atol + self.rtol * b.abs())).powi(2)).sum::<f64>() / dim).sqrt()
        };
        let d0 = norm(y, y);
        let d1 = norm(f0, y);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
        for i in 0..y.len() {
            ytmp[i] = y[i] + h0 * f0[i];
        }
        rhs(t + h0, ytmp, f1);
        let diff: Vec<f64> = f1.iter().zip(f0).map(|(a, b)| a - b).collect();
        let d2 = norm(&diff, y) / h0;
        let h1 = if d1.max(d2) <= 1e-15 { (h0 * 1e-3).max(1e-6) } else { (0.01 / d1.max(d2)).powf(0.2) };
        (100.0 * h0).min(h1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(rhs: impl FnMut(f64, &[f64], &mut [f64]), y0: &[f64], times: &[f64], solver: Dopri5) -> Vec<Vec<f64>> {
        let mut v = Vec::new();
        solver.solve(rhs, 0.0, y0, times.iter().copied(), |_, y| v.push(y.to_vec())).unwrap();
        v
    }

    #[test]
    fn fifth_order_weights_are_consistent() {
        // The fifth-order weights are the last row of A (FSAL).
        assert!((A[6].iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!(E.iter().sum::<f64>().abs() < 1e-15);
        for (s, row) in A.iter().enumerate() {
            assert!((row.iter().sum::<f64>() - C[s]).abs() < 1e-14, "row {s}");
        }
    }

    #[test]
    fn exponential_decay() {
        let times: Vec<f64> = (1..=20).map(|i| i as f64 * 0.5).collect();
        let v = run(|_, y, dy| dy[0] = -0.7 * y[0], &[2.0], &times, Dopri5::default());
        for (t, y) in times.iter().zip(&v) {
            assert!((y[0] - 2.0 * (-0.7 * t).exp()).abs() < 1e-10, "t = {t}");
        }
    }

    #[test]
    fn harmonic_oscillator_and_time_dependent_rhs() {
        let times = [1.0, 3.0, 2.0 * std::f64::consts::PI, 10.0];
        let v = run(
            |_, y, dy| {
                dy[0] = y[1];
                dy[1] = -y[0];
            },
            &[1.0, 0.0],
            &times,
            Dopri5::default(),
        );
        for (t, y) in times.iter().zip(&v) {
            assert!((y[0] - t.cos()).abs() < 1e-9 && (y[1] + t.sin()).abs() < 1e-9);
        }
        // dy/dt = 2t: y = t^2, exact for any RK method of order >= 2
        let v = run(|t, _, dy| dy[0] = 2.0 * t, &[0.0], &[3.0], Dopri5::default());
        assert!((v[0][0] - 9.0).abs() < 1e-12);
    }

    #[test]
    fn logistic_growth() {
        let times = [1.0, 5.0, 20.0];
        let v = run(|_, y, dy| dy[0] = y[0] * (1.0 - y[0]), &[0.01], &times, Dopri5::default());
        for (t, y) in times.iter().zip(&v) {
            let exact = 1.0 / (1.0 + 99.0 * (-t).exp());
            assert!((y[0] - exact).abs() < 1e-9);
        }
    }

    #[test]
    fn output_at_start_time_and_bad_times() {
        let v = run(|_, y, dy| dy[0] = -y[0], &[1.0], &[0.0, 0.0, 1.0], Dopri5::default());
        assert_eq!(v[0], vec![1.0]);
        assert_eq!(v[1], vec![1.0]);
        let e = Dopri5::default().solve(|_, y, dy| dy[0] = -y[0], 0.0, &[1.0], [1.0, 0.5], |_, _| {});
        assert!(matches!(e, Err(OdeError::Times(..))));
        let e = Dopri5 { max_steps: 3, ..Dopri5::default() }.solve(
            |_, y, dy| dy[0] = -y[0],
            0.0,
            &[1.0],
            [100.0],
            |_, _| {},
        );
        assert!(matches!(e, Err(OdeError::MaxSteps { .. })));
    }
}
