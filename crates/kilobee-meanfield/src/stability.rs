//! Linear stability of a stationary point of Galla's equations.
//!
//! With `f_0 = 1 - sum f`, the Jacobian of
//! `F_j = f_0 (a_j + lambda f_j) - r_j f_j` (where `a_j = (1 - lambda) pi_j`) is
//! `J = D - u 1^T` with `D = diag(lambda f_0 - r_j)` and `u_j = a_j + lambda f_j >= 0`.
//! Rows with `u_j = 0` give the eigenvalue `d_j` directly. On the rest, `J` is
//! similar to the symmetric `D - sqrt(u) sqrt(u)^T`, so every eigenvalue is real
//! and solves the secular equation `sum_j u_j / (d_j - mu) = 1`: one root below
//! the smallest pole and one between consecutive poles (interlacing). That gives
//! all eigenvalues by bisection, and the stability verdict from signs alone.

use kilobee_model::Model;

/// Diagonal `d` and rank-one weights `u` of the Jacobian at `f = [f_0..f_k]`.
fn jacobian_parts<'a>(model: &'a Model, f: &'a [f64]) -> impl Iterator<Item = (f64, f64)> + 'a {
    let lambda = model.lambda();
    let f0 = f[0];
    model.sites().iter().zip(&f[1..]).map(move |(s, &fj)| {
        let d = lambda * f0 - 1.0 / s.quality;
        let u = (1.0 - lambda) * s.discovery + lambda * fj;
        (d, u)
    })
}

/// The dense Jacobian `J[j][m] = dF_j / df_m` (sites 1..k), for checks and reports.
pub fn jacobian(model: &Model, f: &[f64]) -> Vec<Vec<f64>> {
    let parts: Vec<(f64, f64)> = jacobian_parts(model, f).collect();
    parts
        .iter()
        .enumerate()
        .map(|(j, &(d, u))| (0..parts.len()).map(|m| if m == j { d - u } else { -u }).collect())
        .collect()
}

/// Poles with merged weights, and eigenvalues that sit exactly on a pole.
fn split(model: &Model, f: &[f64]) -> (Vec<(f64, f64)>, Vec<f64>) {
    let mut poles: Vec<(f64, f64)> = Vec::with_capacity(model.k());
    let mut exact = Vec::new();
    for (d, u) in jacobian_parts(model, f) {
        if u == 0.0 {
            exact.push(d);
        } else {
            poles.push((d, u));
        }
    }
    poles.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut merged: Vec<(f64, f64)> = Vec::with_capacity(poles.len());
    for (d, u) in poles {
        match merged.last_mut() {
            // A repeated pole keeps one eigenvalue on itself per repetition.
            Some(last) if last.0 == d => {
                last.1 += u;
                exact.push(d);
            }
            _ => merged.push((d, u)),
        }
    }
    (merged, exact)
}

fn secular(poles: &[(f64, f64)], mu: f64) -> f64 {
    poles.iter().map(|&(d, u)| u / (d - mu)).sum()
}

/// Root of the increasing `secular(mu) - 1` on the open interval (lo, hi).
fn bisect(poles: &[(f64, f64)], mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if secular(poles, mid) < 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// All `k` eigenvalues of the Jacobian at `f = [f_0..f_k]`, ascending.
///
/// # Complexity
///
/// O(k^2) per bisection step, O(k^2 log(1/eps)) in all.
pub fn eigenvalues(model: &Model, f: &[f64]) -> Vec<f64> {
    let (poles, mut eig) = split(model, f);
    if let Some(&(p1, _)) = poles.first() {
        let total: f64 = poles.iter().map(|p| p.1).sum();
        eig.push(bisect(&poles, p1 - total, p1));
        for w in poles.windows(2) {
            eig.push(bisect(&poles, w[0].0, w[1].0));
        }
    }
    eig.sort_by(f64::total_cmp);
    eig
}

/// Whether every eigenvalue is strictly negative, decided from signs without
/// computing the eigenvalues.
///
/// # Complexity
///
/// O(k log k).
pub fn is_stable(model: &Model, f: &[f64]) -> bool {
    let (poles, exact) = split(model, f);
    if exact.iter().any(|&d| d >= 0.0) {
        return false;
    }
    let Some(&(top, _)) = poles.last() else { return true };
    if top < 0.0 {
        // The largest eigenvalue lies below the largest pole.
        return true;
    }
    if poles.len() >= 2 && poles[poles.len() - 2].0 >= 0.0 {
        return false;
    }
    // The largest eigenvalue is in (previous pole, top) where the secular
    // function increases: it is negative iff the function already exceeds 1 at 0.
    top == 0.0 || secular(&poles, 0.0) > 1.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobee_model::{Dance, Site};

    fn det(mut m: Vec<Vec<f64>>) -> f64 {
        let n = m.len();
        let mut d = 1.0;
        for c in 0..n {
            let p = (c..n).max_by(|&a, &b| m[a][c].abs().total_cmp(&m[b][c].abs())).unwrap();
            if m[p][c] == 0.0 {
                return 0.0;
            }
            if p != c {
                m.swap(p, c);
                d = -d;
            }
            d *= m[c][c];
            let (top, rest) = m.split_at_mut(c + 1);
            let pivot = &top[c];
            for row in rest {
                let factor = row[c] / pivot[c];
                for (x, &p) in row[c..].iter_mut().zip(&pivot[c..]) {
                    *x -= factor * p;
                }
            }
        }
        d
    }

    #[test]
    fn eigenvalues_solve_the_characteristic_equation() {
        let model = Model::new(
            vec![Site::new(7.0, 0.1), Site::new(10.0, 0.2), Site::new(3.0, 0.0), Site::new(4.5, 0.3)],
            0.7,
            Dance::Geometric,
        )
        .unwrap();
        let f = [0.3, 0.1, 0.25, 0.05, 0.3];
        let j = jacobian(&model, &f);
        let eig = eigenvalues(&model, &f);
        assert_eq!(eig.len(), 4);
        let trace: f64 = (0..4).map(|i| j[i][i]).sum();
        assert!((eig.iter().sum::<f64>() - trace).abs() < 1e-12);
        let scale = det(j.clone()).abs().max(1e-3);
        for &mu in &eig {
            let shifted: Vec<Vec<f64>> = j
                .iter()
                .enumerate()
                .map(|(r, row)| row.iter().enumerate().map(|(c, &x)| if r == c { x - mu } else { x }).collect())
                .collect();
            assert!(det(shifted).abs() < 1e-9 * scale.max(1.0), "mu = {mu}");
        }
        assert_eq!(is_stable(&model, &f), eig.last().unwrap() < &0.0);
    }

    #[test]
    fn stability_verdict_matches_eigenvalues() {
        // Sweep many (lambda, f) points, stable and unstable alike.
        let sites = vec![Site::new(7.0, 0.3), Site::new(10.0, 0.0), Site::new(2.0, 0.1)];
        for li in 0..=20 {
            let model = Model::new(sites.clone(), li as f64 / 20.0, Dance::Geometric).unwrap();
            for a in 0..=10 {
                for b in 0..=(10 - a) {
                    let f1 = a as f64 / 10.0;
                    let f2 = b as f64 / 10.0;
                    let f3 = (1.0 - f1 - f2) * 0.5;
                    let f = [1.0 - f1 - f2 - f3, f1, f2, f3];
                    let top = *eigenvalues(&model, &f).last().unwrap();
                    if top.abs() > 1e-12 {
                        assert_eq!(is_stable(&model, &f), top < 0.0, "lambda {li}/20, f = {f:?}, top {top}");
                    }
                }
            }
        }
    }
}
