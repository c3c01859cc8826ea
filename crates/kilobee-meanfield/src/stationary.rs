//! Stationary points of Galla's equations.
//!
//! With `a_j = (1 - lambda) pi_j` and `r_j = 1 / q_j`, a stationary point has
//! `f_j (r_j - lambda f_0) = a_j f_0` for every site. For sites with `a_j > 0`
//! this gives `f_j = a_j f_0 / (r_j - lambda f_0)`, and `f_0 = x` solves
//!
//! ```text
//! h(x) = 1 - x - sum_j a_j x / (r_j - lambda x) = 0,
//! ```
//!
//! the degree-(k+1) polynomial equation of docs/levels.md (mean field) divided by
//! `prod_j (r_j - lambda x)`. A root is physical only where every
//! `r_j - lambda x > 0`, i.e. on `(0, x_max)` with `x_max = min(1, min_j r_j / lambda)`;
//! there `h` is strictly decreasing and concave with `h(0) = 1` and `h < 0` at
//! the right end, so exactly one physical root exists. Safeguarded Newton finds
//! it to machine precision. The other `k` roots of the polynomial are
//! unphysical (some fraction negative or above 1).
//!
//! Sites with `a_j = 0` (no discovery, or `lambda = 1`) allow a second family of
//! stationary points, `x = r_j / lambda` with `f_j > 0`: the swarm sustains a dance
//! for j by imitation alone. These candidates are checked too, and the one that
//! is linearly stable is returned: at `lambda = 1` that is the best site's
//! `f_0 = r_b`, `f_b = 1 - r_b`.

use kilobee_model::{Model, consensus};

use crate::stability;

/// A stationary point `[f_0, f_1, .., f_k]` with its consensus and stability.
#[derive(Debug, Clone, PartialEq)]
pub struct Stationary {
    /// Fractions `[f_0, f_1, .., f_k]`.
    pub f: Vec<f64>,
    /// `Q = f_b - 2 max_{j != b} f_j` for the best site b.
    pub consensus: f64,
    /// Whether every Jacobian eigenvalue is strictly negative.
    pub stable: bool,
}

/// The physical, linearly stable stationary point of the mean-field equations.
///
/// When no candidate is strictly stable (a marginal case, such as two
/// imitation-only sites of equal quality at `lambda = 1`), the physical point of
/// the polynomial is returned with `stable = false`.
///
/// # Complexity
///
/// O(k) per Newton step, about 5-10 steps; O(k^2) with imitation-only sites.
pub fn stationary(model: &Model) -> Stationary {
    let generic = generic_point(model);
    if stability::is_stable(model, &generic) {
        return finish(model, generic, true);
    }
    for candidate in imitation_points(model) {
        if stability::is_stable(model, &candidate) {
            return finish(model, candidate, true);
        }
    }
    finish(model, generic, false)
}

fn finish(model: &Model, f: Vec<f64>, stable: bool) -> Stationary {
    Stationary { consensus: consensus(&f, model.best_site()), f, stable }
}

/// The unique root of `h` on `(0, x_max)` and its fractions.
fn generic_point(model: &Model) -> Vec<f64> {
    let lambda = model.lambda();
    let spont = 1.0 - lambda;
    let sites = model.sites();
    let mut x_max: f64 = 1.0;
    if lambda > 0.0 {
        for s in sites.iter().filter(|s| spont * s.discovery > 0.0) {
            x_max = x_max.min(1.0 / (s.quality * lambda));
        }
    }
    // h and h' at x, with h = +inf / -inf outside the domain
    let eval = |x: f64| -> (f64, f64) {
        let mut h = 1.0 - x;
        let mut dh = -1.0;
        for s in sites {
            let a = spont * s.discovery;
            if a > 0.0 {
                let r = 1.0 / s.quality;
                let den = r - lambda * x;
                if den <= 0.0 {
                    return (f64::NEG_INFINITY, f64::NEG_INFINITY);
                }
                h -= a * x / den;
                dh -= a * r / (den * den);
            }
        }
        (h, dh)
    };
    if sites.iter().all(|s| spont * s.discovery == 0.0) {
        // h(x) = 1 - x: nobody discovers, so nobody dances.
        return fractions_at(model, 1.0, None);
    }
    let (mut lo, mut hi) = (0.0, x_max);
    // Start from the lambda = 0 solution, clamped into the bracket.
    let guess = 1.0 / (1.0 + sites.iter().map(|s| spont * s.discovery * s.quality).sum::<f64>());
    let mut x = guess.min(0.5 * (lo + hi)).max(lo);
    for _ in 0..200 {
        let (h, dh) = eval(x);
        if h == 0.0 {
            lo = x;
            hi = x;
            break;
        }
        if h > 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let newton = x - h / dh;
        let inside = newton > lo && newton < hi && newton.is_finite();
        // Next to a pole h ~ 1/den and h' ~ 1/den^2, so Newton's step is tiny
        // although h is far from 0: a tiny step only means convergence when h
        // is small too; otherwise bisect away from the pole.
        let tiny = (newton - x).abs() <= 2.0 * f64::EPSILON * x.abs();
        let converged = inside && tiny && h.abs() <= 1e-9;
        let next = if inside && (!tiny || converged) { newton } else { 0.5 * (lo + hi) };
        if converged || hi - lo <= 2.0 * f64::EPSILON * hi {
            x = next;
            break;
        }
        x = next;
    }
    let x = if lo == hi { lo } else { x };
    // The site with the smallest r_j - lambda x is the ill-conditioned one (near
    // lambda = 1 its denominator cancels): give it the remainder 1 - sum instead.
    let stiff = (1..=model.k()).filter(|&j| spont * sites[j - 1].discovery > 0.0).min_by(|&i, &j| {
        let den = |j: usize| 1.0 / sites[j - 1].quality - lambda * x;
        den(i).total_cmp(&den(j))
    });
    fractions_at(model, x, stiff)
}

/// `[f_0 = x, f_j = a_j x / (r_j - lambda x)]`, with `rest` giving the
/// remainder `1 - sum` of the others to one site.
fn fractions_at(model: &Model, x: f64, rest: Option<usize>) -> Vec<f64> {
    let lambda = model.lambda();
    let spont = 1.0 - lambda;
    let mut f = Vec::with_capacity(model.k() + 1);
    f.push(x);
    for s in model.sites() {
        let a = spont * s.discovery;
        f.push(if a > 0.0 { a * x / (1.0 / s.quality - lambda * x) } else { 0.0 });
    }
    if let Some(j) = rest {
        f[j] = 0.0;
        let others: f64 = f.iter().sum();
        f[j] = (1.0 - others).max(0.0);
    }
    f
}

/// Stationary points sustained by imitation alone: `f_0 = r_j / lambda` for a
/// site with `a_j = 0`.
fn imitation_points(model: &Model) -> impl Iterator<Item = Vec<f64>> + '_ {
    let lambda = model.lambda();
    let spont = 1.0 - lambda;
    (1..=model.k()).filter_map(move |j| {
        let site = model.sites()[j - 1];
        if lambda == 0.0 || spont * site.discovery > 0.0 {
            return None;
        }
        let x = 1.0 / (site.quality * lambda);
        if x > 1.0 {
            return None;
        }
        // Sites with discovery need r_m > lambda x = r_j to stay positive.
        let blocked = model.sites().iter().any(|s| spont * s.discovery > 0.0 && 1.0 / s.quality <= 1.0 / site.quality);
        if blocked {
            return None;
        }
        let f = fractions_at(model, x, Some(j));
        (f[j] > 0.0).then_some(f)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobee_model::{Dance, Site};

    fn model(q: &[f64], pi: &[f64], lambda: f64) -> Model {
        let sites = q.iter().zip(pi).map(|(&q, &p)| Site::new(q, p)).collect();
        Model::new(sites, lambda, Dance::Geometric).unwrap()
    }

    fn assert_close(a: &[f64], b: &[f64], tol: f64) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= tol, "{a:?} vs {b:?}");
        }
    }

    /// `max_j |df_j/dt|` at `f`: zero at a stationary point.
    fn residual(m: &Model, f: &[f64]) -> f64 {
        let (lambda, f0) = (m.lambda(), f[0]);
        m.sites()
            .iter()
            .enumerate()
            .map(|(j, s)| (f0 * ((1.0 - lambda) * s.discovery + lambda * f[j + 1]) - f[j + 1] / s.quality).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn newton_next_to_a_pole_does_not_stop_there() {
        // Newton's third step lands on the pole r_2 / lambda, where its step is
        // tiny although h is -6e14; this once returned f_0 = r_2 / lambda.
        let m = model(&[8.0, 10.0], &[0.16, 0.16], 332.0 / 512.0);
        let s = stationary(&m);
        assert!(residual(&m, &s.f) < 1e-12, "{s:?}");
        assert!((s.f[0] - 0.1362).abs() < 1e-3 && s.consensus > 0.2, "{s:?}");
    }

    #[test]
    fn every_point_of_the_study_planes_is_stationary() {
        // The grids of `kilobee reproduce` (crossover curves and phase planes).
        for q1 in [2.0, 4.0, 6.0, 7.0, 8.0, 9.0] {
            for i in 0..=100 {
                let pi = 0.005 * i as f64;
                for (a, b) in [(pi, pi), (2.0 * pi / 1.5, pi / 1.5)] {
                    for l in 0..512 {
                        let m = model(&[q1, 10.0], &[a, b], l as f64 / 512.0);
                        let s = stationary(&m);
                        assert!(residual(&m, &s.f) < 1e-10, "q1 {q1} pi ({a}, {b}) lambda {l}/512: {s:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn lambda_zero_closed_form() {
        for (q, pi) in [
            (vec![7.0, 10.0], vec![0.3, 0.3]),
            (vec![7.0, 10.0], vec![0.4, 0.2]),
            (vec![2.0, 3.0, 50.0], vec![0.1, 0.5, 0.01]),
        ] {
            let s = stationary(&model(&q, &pi, 0.0));
            let f0 = 1.0 / (1.0 + q.iter().zip(&pi).map(|(q, p)| q * p).sum::<f64>());
            let mut expect = vec![f0];
            expect.extend(q.iter().zip(&pi).map(|(q, p)| p * q * f0));
            assert_close(&s.f, &expect, 1e-12);
            assert!(s.stable);
        }
    }

    #[test]
    fn lambda_one_limit() {
        let exact = [0.1, 1.0 - 0.1, 0.0];
        // at lambda = 1 exactly, and approaching it
        let s = stationary(&model(&[10.0, 7.0], &[0.3, 0.3], 1.0));
        assert_close(&s.f, &exact, 1e-12);
        assert!(s.stable);
        let s = stationary(&model(&[10.0, 7.0], &[0.3, 0.3], 1.0 - 1e-10));
        assert_close(&s.f, &exact, 1e-9);
        // k = 3, best site in the middle
        let s = stationary(&model(&[3.0, 8.0, 5.0], &[0.2, 0.2, 0.2], 1.0));
        assert_close(&s.f, &[0.125, 0.0, 0.875, 0.0], 1e-12);
    }

    #[test]
    fn isolated_agents_are_the_lambda_scaled_model() {
        // p_j = (1 - lambda) pi_j: the lambda = 0 model with discovery scaled.
        let m = model(&[7.0, 10.0], &[0.3, 0.3], 0.6);
        let scaled = model(&[7.0, 10.0], &[0.4 * 0.3, 0.4 * 0.3], 0.0);
        assert_close(&stationary(&scaled).f, &m.isolated_stationary(), 1e-12);
    }

    #[test]
    fn imitation_only_site_takes_over() {
        // Site 2 is never discovered, but imitation sustains it when lambda q_2 f_0 > 1.
        let m = model(&[5.0, 10.0], &[0.3, 0.0], 0.9);
        let s = stationary(&m);
        assert!(s.stable);
        assert!((s.f[0] - 1.0 / (10.0 * 0.9)).abs() < 1e-12);
        assert!(s.f[2] > 0.0);
        assert!((s.f.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        // ...but not when imitation is weak.
        let s = stationary(&model(&[5.0, 10.0], &[0.3, 0.0], 0.1));
        assert!(s.stable);
        assert_eq!(s.f[2], 0.0);
    }

    #[test]
    fn no_discovery_at_all() {
        let s = stationary(&model(&[7.0, 10.0], &[0.0, 0.0], 0.0));
        assert_close(&s.f, &[1.0, 0.0, 0.0], 0.0);
        assert!(s.stable);
    }

    #[test]
    fn stationary_point_is_a_root_of_the_rhs() {
        for lambda in [0.05, 0.3, 0.6, 0.9, 0.99] {
            let m = model(&[7.0, 10.0, 4.0], &[0.2, 0.1, 0.3], lambda);
            let s = stationary(&m);
            let mut dy = vec![0.0; 3];
            crate::ode::rhs(&m, &s.f[1..], &mut dy);
            assert!(dy.iter().all(|d| d.abs() < 1e-13), "{dy:?}");
            assert!(s.stable);
        }
    }

    /// The degree-(k+1) polynomial of docs/levels.md (stationary points), multiplied out.
    fn polynomial(m: &Model, x: f64) -> f64 {
        let l = m.lambda();
        let den: Vec<f64> = m.sites().iter().map(|s| 1.0 / s.quality - l * x).collect();
        let a: Vec<f64> = m.sites().iter().map(|s| (1.0 - l) * s.discovery).collect();
        let prod = |skip: Option<usize>| {
            den.iter().enumerate().filter(|&(i, _)| Some(i) != skip).map(|(_, d)| d).product::<f64>()
        };
        (1.0 - x) * prod(None) - x * (0..den.len()).map(|j| a[j] * prod(Some(j))).sum::<f64>()
    }

    proptest::proptest! {
        /// Brute force: every root of the polynomial in [0, 1] by a fine sign
        /// scan; exactly one is physical, and it is the solver's.
        #[test]
        fn unique_physical_root_of_the_polynomial(
            k in 1usize..5,
            q in proptest::collection::vec(1.0f64..20.0, 5),
            w in proptest::collection::vec(0.05f64..1.0, 5),
            total in 0.05f64..1.0,
            lambda in 0.0f64..0.995,
        ) {
            let sum: f64 = w[..k].iter().sum();
            let pi: Vec<f64> = w[..k].iter().map(|x| x / sum * total).collect();
            let m = model(&q[..k], &pi, lambda);
            let grid = 20_000;
            let mut physical = Vec::new();
            for i in 0..grid {
                let (mut lo, mut hi) = (i as f64 / grid as f64, (i + 1) as f64 / grid as f64);
                if polynomial(&m, lo).signum() == polynomial(&m, hi).signum() {
                    continue;
                }
                for _ in 0..100 {
                    let mid = 0.5 * (lo + hi);
                    if polynomial(&m, mid).signum() == polynomial(&m, lo).signum() { lo = mid } else { hi = mid }
                }
                let x = 0.5 * (lo + hi);
                let f = fractions_at(&m, x, None);
                if m.sites().iter().all(|s| 1.0 / s.quality - lambda * x > 0.0) && f.iter().all(|v| (0.0..=1.0).contains(v)) {
                    physical.push(x);
                }
            }
            proptest::prop_assert_eq!(physical.len(), 1, "roots {:?}", physical);
            let s = stationary(&m);
            proptest::prop_assert!(s.stable);
            proptest::prop_assert!((s.f[0] - physical[0]).abs() < 1e-9, "{} vs {}", s.f[0], physical[0]);
            proptest::prop_assert!((s.f.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }

        /// Long integration from a random start lands on the stationary point, any k.
        #[test]
        fn long_integration_agrees_for_any_k(
            k in 1usize..5,
            q in proptest::collection::vec(1.0f64..15.0, 5),
            w in proptest::collection::vec(0.05f64..1.0, 5),
            start in proptest::collection::vec(0.0f64..1.0, 6),
            total in 0.05f64..1.0,
            lambda in 0.0f64..0.9,
        ) {
            let sum: f64 = w[..k].iter().sum();
            let pi: Vec<f64> = w[..k].iter().map(|x| x / sum * total).collect();
            let m = model(&q[..k], &pi, lambda);
            let ssum: f64 = start[..=k].iter().sum::<f64>().max(1e-9);
            let mut init: Vec<f64> = start[..=k].iter().map(|x| x / ssum).collect();
            init[0] = (1.0 - init[1..].iter().sum::<f64>()).max(0.0);
            let out = crate::ode::integrate(&m, &init, &[20_000.0], &crate::Dopri5::default()).unwrap();
            let s = stationary(&m);
            for (a, b) in out[0].iter().zip(&s.f) {
                proptest::prop_assert!((a - b).abs() < 1e-7, "{:?} vs {:?}", out[0], s.f);
            }
        }
    }
}
