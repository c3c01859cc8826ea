//! Galla's deterministic equations and their time integration.
//!
//! `df_j/dt = f_0 ((1 - lambda) pi_j + lambda f_j) - r_j f_j`, `f_0 = 1 - sum_j f_j`.
//! The state integrated is `[f_1..f_k]`; `f_0` follows from it, so the fractions
//! add up to one by construction.

use kilobee_model::{Model, ParamError};
use thiserror::Error;

use crate::dopri5::{Dopri5, OdeError};

/// Why a mean-field integration could not run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IntegrateError {
    /// The initial fractions are invalid (wrong length, outside [0, 1], or
    /// not adding up to 1).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The solver stopped early.
    #[error(transparent)]
    Ode(#[from] OdeError),
}

/// Right-hand side for `y = [f_1..f_k]`.
pub fn rhs(model: &Model, y: &[f64], dy: &mut [f64]) {
    let lambda = model.lambda();
    let spont = 1.0 - lambda;
    let f0 = 1.0 - y.iter().sum::<f64>();
    for ((d, &f), s) in dy.iter_mut().zip(y).zip(model.sites()) {
        *d = f0 * (spont * s.discovery + lambda * f) - f / s.quality;
    }
}

/// Integrates from `initial = [f_0..f_k]` at t = 0 and returns `[f_0..f_k]` at
/// each of `times`.
///
/// # Errors
///
/// [`IntegrateError::Param`] when `initial` does not have `k + 1` entries in
/// [0, 1] adding up to 1 (within 1e-9); [`IntegrateError::Ode`] when the solver
/// fails or `times` are not increasing from 0.
///
/// # Complexity
///
/// O(k) per right-hand-side evaluation; the number of steps depends on the
/// tolerances and not on the number of output times beyond one step each.
pub fn integrate(
    model: &Model,
    initial: &[f64],
    times: &[f64],
    solver: &Dopri5,
) -> Result<Vec<Vec<f64>>, IntegrateError> {
    let mut out = Vec::with_capacity(times.len());
    integrate_with(model, initial, times.iter().copied(), solver, |_, f| out.push(f.to_vec()))?;
    Ok(out)
}

/// As [`integrate`], but hands `[f_0..f_k]` at each time to `out` instead of
/// collecting them, so a long trajectory needs O(k) memory.
///
/// # Errors
///
/// As [`integrate`].
pub fn integrate_with(
    model: &Model,
    initial: &[f64],
    times: impl IntoIterator<Item = f64>,
    solver: &Dopri5,
    mut out: impl FnMut(f64, &[f64]),
) -> Result<(), IntegrateError> {
    check_initial(initial, model.k())?;
    let mut f = vec![0.0; initial.len()];
    solver.solve(
        |_, y, dy| rhs(model, y, dy),
        0.0,
        &initial[1..],
        times,
        |t, y| {
            f[0] = 1.0 - y.iter().sum::<f64>();
            f[1..].copy_from_slice(y);
            out(t, &f);
        },
    )?;
    Ok(())
}

fn check_initial(initial: &[f64], k: usize) -> Result<(), ParamError> {
    let show = || format!("{initial:?}");
    if initial.len() != k + 1 {
        return Err(ParamError::new("initial", show(), format!("{} fractions (f_0, then one per site)", k + 1)));
    }
    if initial.iter().any(|f| !(0.0..=1.0).contains(f)) {
        return Err(ParamError::new("initial", show(), "fractions in [0, 1]"));
    }
    let sum: f64 = initial.iter().sum();
    if (sum - 1.0).abs() > 1e-9 {
        return Err(ParamError::new("initial", show(), "fractions that add up to 1"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stationary;
    use kilobee_model::{Dance, Site};

    #[test]
    fn one_site_lambda_zero_closed_form() {
        // df/dt = pi (1 - f) - r f  =>  f(t) = f* + (f(0) - f*) exp(-(pi + r) t)
        let (q, pi) = (4.0, 0.3);
        let m = Model::new(vec![Site::new(q, pi)], 0.0, Dance::Geometric).unwrap();
        let times: Vec<f64> = (0..=40).map(|t| t as f64 * 0.5).collect();
        let out = integrate(&m, &[0.2, 0.8], &times, &Dopri5::default()).unwrap();
        let fstar = pi / (pi + 1.0 / q);
        for (t, f) in times.iter().zip(&out) {
            let exact = fstar + (0.8 - fstar) * (-(pi + 1.0 / q) * t).exp();
            assert!((f[1] - exact).abs() < 1e-9, "t {t}");
        }
    }

    #[test]
    fn long_integration_reaches_the_stationary_point() {
        for (pi, lambda) in [([0.3, 0.3], 0.6), ([0.4, 0.2], 0.6), ([0.3, 0.3], 0.95), ([0.05, 0.02], 0.3)] {
            let m = Model::new(vec![Site::new(7.0, pi[0]), Site::new(10.0, pi[1])], lambda, Dance::Geometric).unwrap();
            let out = integrate(&m, &[5.0 / 35.0, 15.0 / 35.0, 15.0 / 35.0], &[5000.0], &Dopri5::default()).unwrap();
            let s = stationary::stationary(&m);
            for (a, b) in out[0].iter().zip(&s.f) {
                assert!((a - b).abs() < 1e-8, "{pi:?} {lambda}: {:?} vs {:?}", out[0], s.f);
            }
        }
    }

    #[test]
    fn fractions_stay_in_the_simplex() {
        let m = Model::new(vec![Site::new(7.0, 0.5), Site::new(10.0, 0.5)], 0.9, Dance::Geometric).unwrap();
        let times: Vec<f64> = (0..=300).map(f64::from).collect();
        for f in integrate(&m, &[1.0, 0.0, 0.0], &times, &Dopri5::default()).unwrap() {
            assert!(f.iter().all(|&x| (-1e-12..=1.0 + 1e-12).contains(&x)), "{f:?}");
            assert!((f.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn bad_initial_fractions() {
        let m = Model::new(vec![Site::new(7.0, 0.3)], 0.5, Dance::Geometric).unwrap();
        let e = integrate(&m, &[0.5, 0.6], &[1.0], &Dopri5::default()).unwrap_err();
        assert!(e.to_string().contains("add up to 1"), "{e}");
        assert!(integrate(&m, &[1.0], &[1.0], &Dopri5::default()).is_err());
    }
}
