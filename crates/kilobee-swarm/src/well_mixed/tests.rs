//! Both well-mixed engines against exact results and against each other.

use kilobee_model::stats::Moments;
use kilobee_model::{Dance, Model, Site, Swarm};

use super::{EngineKind, WellMixed};
use crate::Engine;
use kilobee_random::stream;

fn model(q: &[f64], pi: &[f64], lambda: f64, dance: Dance) -> Model {
    Model::new(q.iter().zip(pi).map(|(&q, &p)| Site::new(q, p)).collect(), lambda, dance).unwrap()
}

const KINDS: [EngineKind; 2] = [EngineKind::Agents, EngineKind::Counts];

#[test]
fn counts_add_up_to_n_at_every_step() {
    for dance in [Dance::Fixed, Dance::Geometric] {
        for kind in KINDS {
            let m = model(&[7.0, 10.0, 3.0], &[0.2, 0.3, 0.1], 0.7, dance);
            let swarm = Swarm::new(101, vec![1, 50, 30, 20], 3).unwrap();
            let mut e = WellMixed::new(kind, &m, &swarm).unwrap();
            let mut rng = stream::rng(1, 2, 3);
            for _ in 0..500 {
                e.step(&mut rng);
                assert_eq!(e.counts().iter().sum::<u64>(), 101, "{kind:?} {dance:?}");
            }
        }
    }
}

#[test]
fn fixed_dance_lasts_exactly_q_steps() {
    // Discovery 1 and no imitation: uncommitted agents always commit, so the
    // whole swarm dances q steps, rests one, and so on.
    for kind in KINDS {
        let m = model(&[3.0], &[1.0], 0.0, Dance::Fixed);
        let mut e = WellMixed::new(kind, &m, &Swarm::uncommitted(20, 1).unwrap()).unwrap();
        let mut rng = stream::rng(0, 0, 0);
        let mut dancing = vec![e.counts()[1]];
        for _ in 0..9 {
            e.step(&mut rng);
            dancing.push(e.counts()[1]);
        }
        assert_eq!(dancing, [0, 20, 20, 20, 0, 20, 20, 20, 0, 20], "{kind:?}");
        // Initial dancers dance steps 0..q-1.
        let mut e = WellMixed::new(kind, &m, &Swarm::new(20, vec![0, 20], 1).unwrap()).unwrap();
        let mut seq = vec![e.counts()[1]];
        for _ in 0..5 {
            e.step(&mut rng);
            seq.push(e.counts()[1]);
        }
        assert_eq!(seq, [20, 20, 20, 0, 20, 20], "{kind:?}");
    }
}

/// Critical value of chi-square with `df` degrees of freedom at p = 1e-4
/// (Wilson–Hilferty; accurate to a few percent for df >= 3).
fn chi2_critical(df: usize) -> f64 {
    let d = df as f64;
    let z = 3.719;
    d * (1.0 - 2.0 / (9.0 * d) + z * (2.0 / (9.0 * d)).sqrt()).powi(3)
}

fn binomial_pmf(n: u64, p: f64) -> Vec<f64> {
    let mut pmf = vec![0.0; n as usize + 1];
    let mut c = 1.0f64;
    for (k, slot) in pmf.iter_mut().enumerate() {
        *slot = c * p.powi(k as i32) * (1.0 - p).powi((n - k as u64) as i32);
        c = c * (n - k as u64) as f64 / (k + 1) as f64;
    }
    pmf
}

/// Pools bins with expected count < 5 and returns (statistic, degrees of freedom).
fn chi2_goodness(observed: &[u64], expected: &[f64]) -> (f64, usize) {
    let (mut stat, mut bins) = (0.0, 0);
    let (mut o, mut e) = (0.0, 0.0);
    for (&ob, &ex) in observed.iter().zip(expected) {
        o += ob as f64;
        e += ex;
        if e >= 5.0 {
            stat += (o - e) * (o - e) / e;
            bins += 1;
            o = 0.0;
            e = 0.0;
        }
    }
    if e > 0.0 {
        stat += (o - e) * (o - e) / e;
        bins += 1;
    }
    (stat, bins - 1)
}

#[test]
fn one_step_law_is_exact_for_both_engines() {
    // Geometric, one site: n_1' = n_1 - Bin(n_1, r) + Bin(n_0, p), where
    // p = (1 - lambda) pi + lambda n_1 / N. Exact pmf by convolution.
    let (n0, n1) = (20u64, 15u64);
    let (q, pi, lambda) = (4.0, 0.3, 0.5);
    let m = model(&[q], &[pi], lambda, Dance::Geometric);
    let p = (1.0 - lambda) * pi + lambda * n1 as f64 / 35.0;
    let stay = binomial_pmf(n1, 1.0 - 1.0 / q);
    let join = binomial_pmf(n0, p);
    let mut exact = vec![0.0; 36];
    for (a, pa) in stay.iter().enumerate() {
        for (b, pb) in join.iter().enumerate() {
            exact[a + b] += pa * pb;
        }
    }
    let reps = 40_000u64;
    for kind in KINDS {
        let mut hist = vec![0u64; 36];
        for rep in 0..reps {
            let mut e = WellMixed::new(kind, &m, &Swarm::new(35, vec![n0, n1], 1).unwrap()).unwrap();
            e.step(&mut stream::rng(11, rep, 0));
            hist[e.counts()[1] as usize] += 1;
        }
        let expected: Vec<f64> = exact.iter().map(|p| p * reps as f64).collect();
        let (stat, df) = chi2_goodness(&hist, &expected);
        assert!(stat < chi2_critical(df), "{kind:?}: chi2 = {stat:.1} with {df} df");
    }
}

#[test]
fn engines_agree_in_distribution_after_many_steps() {
    // Two-sample chi-square on n_2 after 40 steps, both dance variants.
    for dance in [Dance::Fixed, Dance::Geometric] {
        let m = model(&[7.0, 10.0], &[0.3, 0.3], 0.6, dance);
        let swarm = Swarm::new(35, vec![5, 15, 15], 2).unwrap();
        let reps = 20_000u64;
        let mut hists = Vec::new();
        for kind in KINDS {
            let mut hist = vec![0u64; 36];
            for rep in 0..reps {
                let mut e = WellMixed::new(kind, &m, &swarm).unwrap();
                let mut rng = stream::rng(5, rep, 0);
                for _ in 0..40 {
                    e.step(&mut rng);
                }
                hist[e.counts()[2] as usize] += 1;
            }
            hists.push(hist);
        }
        // Pool sparse bins, then sum (a - b)^2 / (a + b) (equal sample sizes).
        let (mut stat, mut bins, mut a, mut b) = (0.0, 0usize, 0.0, 0.0);
        for (&x, &y) in hists[0].iter().zip(&hists[1]) {
            a += x as f64;
            b += y as f64;
            if a + b >= 10.0 {
                stat += (a - b) * (a - b) / (a + b);
                bins += 1;
                a = 0.0;
                b = 0.0;
            }
        }
        assert!(bins > 5);
        assert!(stat < chi2_critical(bins - 1), "{dance:?}: chi2 = {stat:.1} with {} df", bins - 1);
    }
}

#[test]
fn lambda_zero_stationary_mean_is_exact_at_small_n() {
    // Without imitation agents are independent, so E[f_j] = pi_j q_j f_0 for any
    // N, not only as N grows. Tolerance: 5 standard errors of the mean over
    // replicate time averages.
    for dance in [Dance::Fixed, Dance::Geometric] {
        let m = model(&[7.0, 10.0], &[0.3, 0.3], 0.0, dance);
        let exact = m.isolated_stationary();
        for kind in KINDS {
            let reps = 200;
            let mut means = Vec::new();
            for rep in 0..reps {
                let mut e = WellMixed::new(kind, &m, &Swarm::uncommitted(35, 2).unwrap()).unwrap();
                let mut rng = stream::rng(3, rep, 0);
                let mut sum = 0.0;
                for t in 0..600 {
                    e.step(&mut rng);
                    if t >= 100 {
                        sum += e.counts()[2] as f64 / 35.0;
                    }
                }
                means.push(sum / 500.0);
            }
            let m = Moments::of(means);
            let (mean, se) = (m.mean, m.sem().unwrap_or(f64::INFINITY));
            assert!((mean - exact[2]).abs() < 5.0 * se, "{dance:?} {kind:?}: {mean} vs {} (se {se})", exact[2]);
        }
    }
}

#[test]
fn value_stability() {
    // Pinned: n_0 and n_2 over the first 12 steps for a fixed seed, for each
    // dance variant and engine. A change here changes every published number.
    let mut got = Vec::new();
    for dance in [Dance::Fixed, Dance::Geometric] {
        let m = model(&[7.0, 10.0], &[0.3, 0.3], 0.6, dance);
        let swarm = Swarm::new(35, vec![5, 15, 15], 2).unwrap();
        for kind in KINDS {
            let mut e = WellMixed::new(kind, &m, &swarm).unwrap();
            let mut rng = stream::rng(42, 0, 0);
            let mut seq = Vec::new();
            for _ in 0..12 {
                e.step(&mut rng);
                seq.push([e.counts()[0], e.counts()[2]]);
            }
            got.push(seq);
        }
    }
    assert_eq!(got, PINNED);
}

#[rustfmt::skip]
const PINNED: [[[u64; 2]; 12]; 4] = [
    [[1, 16], [0, 16], [0, 16], [0, 16], [0, 16], [0, 16], [15, 16], [11, 21], [7, 25], [17, 14], [4, 22], [0, 25]],
    [[2, 17], [1, 18], [0, 19], [0, 19], [0, 19], [0, 19], [15, 19], [10, 25], [5, 27], [18, 14], [10, 20], [3, 24]],
    [[4, 15], [6, 15], [5, 15], [3, 17], [5, 16], [6, 16], [4, 18], [3, 19], [3, 19], [4, 17], [3, 18], [7, 16]],
    [[5, 15], [2, 18], [5, 17], [5, 16], [5, 18], [6, 17], [9, 16], [5, 17], [5, 18], [4, 20], [4, 20], [2, 23]],
];

#[test]
fn agents_engine_rejects_huge_swarms() {
    let m = model(&[7.0], &[0.3], 0.6, Dance::Geometric);
    let e = WellMixed::new(EngineKind::Agents, &m, &Swarm::uncommitted(2_000_000_000, 1).unwrap()).unwrap_err();
    assert_eq!(e.field, "swarm.n");
    assert!(WellMixed::new(EngineKind::Counts, &m, &Swarm::uncommitted(2_000_000_000, 1).unwrap()).is_ok());
}
