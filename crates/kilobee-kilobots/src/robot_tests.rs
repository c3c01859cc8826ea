//! The robot model against docs/channel.md.

use kilobee_model::{Dance, Model, Site, Swarm};
use kilobee_random::stream;
use kilobee_space::{Arena, Point};
use rand_distr::{Distribution, StandardNormal};

use crate::controller::{Controller, Kilo, Message, Motion, Reception};
use crate::emulator::Emulator;
use crate::params::{IrModel, Params};
use crate::swarm;

fn robot_params() -> Params {
    let mut p = Params::default();
    p.ir.model = IrModel::Robot;
    p
}

#[test]
fn a_robot_model_swarm_of_bees_runs_and_talks() {
    let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Fixed).unwrap();
    let s = Swarm::new(35, vec![5, 15, 15], 2).unwrap();
    let arena = Arena::new(20.0, 3.3).unwrap();
    let p = robot_params();
    let mut e = swarm::bees(&model, &s, &arena, None, &p, 3, 0).unwrap();
    let steps = 3000;
    for _ in 0..steps {
        e.step();
    }
    assert_eq!(e.ticks(), steps);
    let m = e.robot_model().unwrap();
    // Each robot's loops: the step's length on its own clock, steps * c_i, within one loop.
    let ids = e.bodies().ids().to_vec();
    for (k, loops) in m.loops().enumerate() {
        let c = m.draws()[ids[k] as usize].clock_rate;
        assert!((loops as f64 - steps as f64 * c).abs() <= 1.0, "robot {}: {loops} loops, c {c}", ids[k]);
    }
    // Dances went on: somebody is still committed.
    assert!(e.controllers().iter().any(|c| c.observed_state() != 0));
}

/// A still robot that broadcasts its id and keeps one message per loop (a
/// flag and the last sender), as real programs do; it counts loops, bytes
/// printed and the clock ticks it saw.
#[derive(Default, Clone)]
struct Listener {
    id: u32,
    flag: bool,
    last: u32,
    heard: Vec<u64>,
    received: u64,
    loops: u64,
    first_clock: Option<u32>,
    last_clock: u32,
    print: u32,
    estimates: Vec<(u32, u8)>,
}

impl Controller for Listener {
    fn setup(&mut self, kilo: &mut Kilo) {
        self.id = kilo.uid();
    }
    fn tick(&mut self, kilo: &mut Kilo) {
        kilo.set_motion(Motion::Stop);
        if self.flag {
            self.flag = false;
            let last = self.last as usize;
            if self.heard.len() <= last {
                self.heard.resize(last + 1, 0);
            }
            self.heard[last] += 1;
        }
        self.loops += 1;
        let t = kilo.clock_ticks().expect("the robot model's clock");
        self.first_clock.get_or_insert(t);
        self.last_clock = t;
        if self.print > 0 {
            kilo.printed(1, self.print);
        }
    }
    fn message_tx(&mut self, _: &mut Kilo) -> Option<Message> {
        let mut data = [0; 9];
        data[..4].copy_from_slice(&self.id.to_le_bytes());
        Some(Message::new(data))
    }
    fn message_rx(&mut self, kilo: &mut Kilo, message: &Message, reception: &Reception) {
        let from = u32::from_le_bytes([message.data[0], message.data[1], message.data[2], message.data[3]]);
        self.flag = true;
        self.last = from;
        self.received += 1;
        let raw = reception.measurement.expect("raw readings under the robot model");
        let mm = crate::channel::estimate_distance(kilo.calibration().unwrap(), &raw);
        assert_eq!(f64::from(mm) / 10.0, reception.distance);
        self.estimates.push((from, mm));
    }
    fn observed_state(&self) -> u8 {
        0
    }
}

#[test]
fn still_robots_hear_each_other_with_estimates_from_their_own_calibration() {
    let p = robot_params();
    let arena = Arena::new(20.0, 3.3).unwrap();
    let pts = [[0.0, 0.0], [5.0, 0.0], [0.0, 5.0]];
    let mut e = swarm::programs(3, &arena, Some(&pts), &p, 1, 0, |_| Listener::default()).unwrap();
    for _ in 0..5000 {
        e.step();
    }
    for c in e.controllers() {
        assert!(c.received > 50, "robot {}: {} messages", c.id, c.received);
    }
}

/// The centre of a hexagonal lattice of spacing 3.4 cm and its 29 nearest
/// sites: 6 at 3.4 cm, 6 at 5.9, 6 at 6.8 and 11 of the 12 at 9.0 (all in
/// `ir.range`, none touching).
fn hexagon_of_30() -> Vec<Point> {
    let a = 3.4;
    let mut pts: Vec<Point> = Vec::new();
    for i in -3i32..=3 {
        for j in -3i32..=3 {
            let p = [a * (f64::from(i) + 0.5 * f64::from(j)), a * f64::from(j) * 3f64.sqrt() / 2.0];
            if p[0].hypot(p[1]) < 9.5 {
                pts.push(p);
            }
        }
    }
    pts.sort_by(|p, q| p[0].hypot(p[1]).total_cmp(&q[0].hypot(q[1])));
    assert_eq!(pts.len(), 31);
    pts.truncate(30);
    pts
}

/// Distinct senders robot 0 has kept (one message a loop) after `steps`.
fn heard_by_centre(e: &mut Emulator<Listener>, steps: u64) -> usize {
    for _ in 0..steps {
        e.step();
    }
    let c = &e.controllers()[e.bodies().slot(0)];
    c.heard.iter().filter(|&&k| k > 0).count()
}

#[test]
fn jitter_and_clock_spread_let_a_still_robot_hear_all_29_neighbours() {
    // Reception made certain (peak 1, a sharp fall-off far beyond range, equal
    // gains) and a period of exactly 47 steps: without jitter and clock
    // spread, senders whose broadcasts fall in the same step mask one another
    // for ever in a program that keeps one message per loop (the issue's
    // masking). 29 senders in 47 steps: some share one with probability
    // 1 - 47! / (18! 47^29) > 0.9999.
    let mut p = robot_params();
    p.ir.peak = 1.0;
    p.ir.reach = 20.0;
    p.ir.softness = 0.05;
    p.ir.tx_spread = 0.0;
    p.ir.rx_spread = 0.0;
    p.ir.period = 47.0 * p.robot.loop_s;
    let arena = Arena::new(20.0, 3.3).unwrap();
    let pts = hexagon_of_30();
    let build = |p: &Params| swarm::programs(30, &arena, Some(&pts), p, 5, 0, |_| Listener::default()).unwrap();
    let mut jittered = build(&p);
    assert_eq!(heard_by_centre(&mut jittered, 10_000), 29);
    let mut fixed = p;
    fixed.ir.jitter = 0.0;
    fixed.robot.clock_spread = 0.0;
    let mut e = build(&fixed);
    let early = heard_by_centre(&mut e, 5_000);
    let late = heard_by_centre(&mut e, 5_000);
    assert!(late < 29, "heard {late} of 29 without jitter");
    assert_eq!(early, late, "masking is permanent");
}

#[test]
fn with_the_default_channel_a_still_robot_hears_all_29_given_time() {
    // Default robot parameters: the weakest pair's reception probability
    // p_min sets the time; run until the weakest sender's expected
    // unmasked receptions reach 20 (at least half of its messages are
    // unmasked: about 0.3 of them share a step with a later sender), after
    // which missing one has probability below e^-20 * ... ~ 1e-8.
    let p = robot_params();
    let arena = Arena::new(20.0, 3.3).unwrap();
    let pts = hexagon_of_30();
    let mut e = swarm::programs(30, &arena, Some(&pts), &p, 5, 0, |_| Listener::default()).unwrap();
    let draws = e.robot_model().unwrap().draws().to_vec();
    let p_min = (1..30)
        .map(|i| {
            let d = pts[i][0].hypot(pts[i][1]);
            crate::channel::reception_probability(&p.ir, d, draws[i].tx_power, draws[0].rx_sensitivity, draws[0].peak)
        })
        .fold(1.0, f64::min);
    let periods = 20.0 / (0.5 * p_min);
    let steps = (periods * p.ir.period / p.robot.loop_s).ceil() as u64;
    assert!(steps < 2_000_000, "p_min {p_min}: {steps} steps");
    assert_eq!(heard_by_centre(&mut e, steps), 29, "p_min {p_min}, {steps} steps");
}

/// One message as a receiver got it: (sender, estimate mm, raw readings).
type Got = (u32, u8, crate::controller::DistanceMeasurement);

/// A still robot that broadcasts its id and tallies every message by sender.
#[derive(Default, Clone)]
struct Tally {
    id: u32,
    sent: u64,
    /// (sender, estimate mm, raw readings) of every message.
    got: Vec<Got>,
}

impl Controller for Tally {
    fn setup(&mut self, kilo: &mut Kilo) {
        self.id = kilo.uid();
    }
    fn tick(&mut self, kilo: &mut Kilo) {
        kilo.set_motion(Motion::Stop);
    }
    fn message_tx(&mut self, _: &mut Kilo) -> Option<Message> {
        self.sent += 1;
        let mut data = [0; 9];
        data[..4].copy_from_slice(&self.id.to_le_bytes());
        Some(Message::new(data))
    }
    fn message_rx(&mut self, _: &mut Kilo, message: &Message, reception: &Reception) {
        let from = u32::from_le_bytes([message.data[0], message.data[1], message.data[2], message.data[3]]);
        let mm = (reception.distance * 10.0).round() as u8;
        self.got.push((from, mm, reception.measurement.unwrap()));
    }
    fn observed_state(&self) -> u8 {
        0
    }
}

/// `pairs` pairs of robots `d` cm apart (robots 2k and 2k + 1), 30 cm from
/// any other pair, in an arena large enough to hold them.
fn pairs(distances: &[f64]) -> (Arena, Vec<Point>) {
    let side = (distances.len() as f64).sqrt().ceil() as usize;
    let spacing = 30.0;
    let mut pts = Vec::new();
    for (k, &d) in distances.iter().enumerate() {
        let (x, y) = ((k % side) as f64 * spacing, (k / side) as f64 * spacing);
        let c = 0.5 * (side as f64 - 1.0) * spacing;
        pts.push([x - c - 0.5 * d, y - c]);
        pts.push([x - c + 0.5 * d, y - c]);
    }
    (Arena::new(spacing * side as f64, 3.3).unwrap(), pts)
}

/// Coefficient of variation (sample standard deviation over mean).
fn cv(x: &[f64]) -> f64 {
    let m = kilobee_model::stats::Moments::of(x.iter().copied());
    m.std() / m.mean
}

/// Sample standard deviation.
fn std(x: &[f64]) -> f64 {
    kilobee_model::stats::Moments::of(x.iter().copied()).std()
}

/// The fraction each robot received of its partner's messages, with what
/// the drawn gains imply for it: (received, sent, p_ij).
fn pair_successes(p: &Params, distance: f64, n_pairs: usize, steps: u64) -> Vec<(u64, u64, f64)> {
    let (arena, pts) = pairs(&vec![distance; n_pairs]);
    let n = pts.len() as u64;
    let mut e = swarm::programs(n, &arena, Some(&pts), p, 21, 0, |_| Tally::default()).unwrap();
    for _ in 0..steps {
        e.step();
    }
    let draws = e.robot_model().unwrap().draws().to_vec();
    let by_id = |id: u32| &e.controllers()[e.bodies().slot(id)];
    (0..n as u32)
        .map(|j| {
            let i = j ^ 1;
            let got = by_id(j).got.iter().filter(|g| g.0 == i).count() as u64;
            let (a, b, peak) = (draws[i as usize].tx_power, draws[j as usize].rx_sensitivity, draws[j as usize].peak);
            // docs/channel.md, written out here rather than called; the
            // plateau is the receiver's.
            let p_ij = peak / (1.0 + (distance / (p.ir.reach * (a * b).sqrt())).powf(2.0 / p.ir.softness));
            (got, by_id(i).sent, p_ij)
        })
        .collect()
}

#[test]
fn per_robot_gains_give_each_receiver_the_rate_its_pair_implies() {
    // 150 isolated pairs 7 cm apart, 240 s (about 500 messages a sender).
    // Each receiver's count is Binomial(sent, p_ij) for the drawn a_i, b_j:
    // every z-score within 5, and their squares' sum within 5 standard
    // deviations of chi^2(300).
    let p = robot_params();
    let steps = (240.0 / p.robot.loop_s) as u64;
    let rows = pair_successes(&p, 7.0, 150, steps);
    let mut chi2 = 0.0;
    for &(got, sent, q) in &rows {
        assert!(sent > 450, "{sent} messages sent");
        let z = (got as f64 - sent as f64 * q) / (sent as f64 * q * (1.0 - q)).sqrt();
        assert!(z.abs() < 5.0, "received {got} of {sent}, p_ij {q}: z {z}");
        chi2 += z * z;
    }
    let dof = rows.len() as f64;
    assert!((chi2 - dof).abs() < 5.0 * (2.0 * dof).sqrt(), "chi^2 {chi2} over {dof}");
}

/// The first two moments of `f(Z)`, `Z` standard normal (quadrature over
/// 4001 points within 8 standard deviations).
fn normal_moments(f: impl Fn(f64) -> f64) -> (f64, f64) {
    let (mut w, mut m1, mut m2) = (0.0, 0.0, 0.0);
    for k in -2000..=2000 {
        let z = f64::from(k) * 8.0 / 2000.0;
        let weight = (-0.5 * z * z).exp();
        let q = f(z);
        w += weight;
        m1 += weight * q;
        m2 += weight * q * q;
    }
    (m1 / w, m2 / w)
}

/// The coefficient of variation across receivers of the fraction received
/// that `tx_spread`, `rx_spread` and `peak_spread` imply at `d` cm, with
/// binomial noise of `sent` messages: log(a b) is normal with variance
/// tx^2 + rx^2, the receiver's plateau independent of it.
fn implied_cv(p: &Params, d: f64, sent: f64) -> f64 {
    let sigma = (p.ir.tx_spread.powi(2) + p.ir.rx_spread.powi(2)).sqrt();
    let (f1, f2) =
        normal_moments(|z| 1.0 / (1.0 + (d / (p.ir.reach * (sigma * z).exp().sqrt())).powf(2.0 / p.ir.softness)));
    let logit = (p.ir.peak / (1.0 - p.ir.peak)).ln();
    let (p1, p2) = normal_moments(|z| 1.0 / (1.0 + (-(logit + p.ir.peak_spread * z)).exp()));
    let (m1, m2) = (f1 * p1, f2 * p2);
    (m2 - m1 * m1 + (m1 - m2) / sent).sqrt() / m1
}

#[test]
fn the_spread_of_rates_across_receivers_is_the_one_the_gain_spreads_imply() {
    // The measured CV across the 300 receivers of their fraction received
    // against the CV implied by tx_spread and rx_spread, within 4 bootstrap
    // standard errors (2000 resamples of receivers); and equal gains would
    // be told apart: their implied CV lies beyond 4 standard errors.
    let p = robot_params();
    let steps = (240.0 / p.robot.loop_s) as u64;
    let rows = pair_successes(&p, 7.0, 150, steps);
    let fractions: Vec<f64> = rows.iter().map(|r| r.0 as f64 / r.1 as f64).collect();
    let sent = rows.iter().map(|r| r.1 as f64).sum::<f64>() / rows.len() as f64;
    let measured = cv(&fractions);
    let mut rng = stream::rng(21, 0, stream::BOOTSTRAP);
    let boot = kilobee_analysis::bootstrap(fractions.len(), 2000, &mut rng, |idx| {
        cv(&idx.iter().map(|&i| fractions[i]).collect::<Vec<f64>>())
    });
    let se = std(&boot);
    let implied = implied_cv(&p, 7.0, sent);
    assert!((measured - implied).abs() < 4.0 * se, "CV {measured} against {implied} (se {se})");
    let mut equal = p;
    equal.ir.tx_spread = 0.0;
    equal.ir.rx_spread = 0.0;
    equal.ir.peak_spread = 0.0;
    let flat = implied_cv(&equal, 7.0, sent);
    assert!((measured - flat).abs() > 4.0 * se, "CV {measured}, equal robots {flat} (se {se})");
}

#[test]
fn receivers_plateaus_spread_their_rates_close_by() {
    // 150 isolated pairs 3.4 cm apart (the nearest touching), 120 s, with
    // ir.peak_spread 0.8: at that distance p_ij is near the receiver's
    // plateau for every pair, so the gains alone spread the receivers'
    // fractions received little. The measured CV across the 300 receivers
    // against the CV their drawn p_ij imply (their sample spread plus the
    // binomial noise of the messages sent), within 4 standard errors of the
    // difference (2000 bootstrap resamples of receivers, both CVs over the
    // same resample: the run's own binomial noise); the same receivers with
    // every plateau at ir.peak are told apart by as many of their standard
    // errors.
    let mut p = robot_params();
    p.ir.peak_spread = 0.8;
    let steps = (120.0 / p.robot.loop_s) as u64;
    let rows = pair_successes(&p, 3.4, 150, steps);
    let (arena, pts) = pairs(&[3.4; 150]);
    let e = swarm::programs(pts.len() as u64, &arena, Some(&pts), &p, 21, 0, |_| Tally::default()).unwrap();
    let draws = e.robot_model().unwrap().draws().to_vec();
    let flat: Vec<f64> = rows.iter().enumerate().map(|(j, r)| r.2 * p.ir.peak / draws[j].peak).collect();
    let cv_implied = |idx: &[usize], q: &[f64]| {
        let (m1, m2, binomial) = idx.iter().fold((0.0, 0.0, 0.0), |acc, &i| {
            (acc.0 + q[i], acc.1 + q[i] * q[i], acc.2 + q[i] * (1.0 - q[i]) / rows[i].1 as f64)
        });
        let n = idx.len() as f64;
        let (m1, m2, binomial) = (m1 / n, m2 / n, binomial / n);
        // The sample variance's n - 1, as `cv`'s.
        ((m2 - m1 * m1) * n / (n - 1.0) + binomial).sqrt() / m1
    };
    let fractions: Vec<f64> = rows.iter().map(|r| r.0 as f64 / r.1 as f64).collect();
    let drawn: Vec<f64> = rows.iter().map(|r| r.2).collect();
    let all: Vec<usize> = (0..rows.len()).collect();
    let measured = cv(&fractions);
    let (implied, equal) = (cv_implied(&all, &drawn), cv_implied(&all, &flat));
    let boot_se = |q: &[f64]| {
        let mut rng = stream::rng(21, 1, stream::BOOTSTRAP);
        let diffs = kilobee_analysis::bootstrap(rows.len(), 2000, &mut rng, |idx| {
            cv(&idx.iter().map(|&i| fractions[i]).collect::<Vec<f64>>()) - cv_implied(idx, q)
        });
        std(&diffs)
    };
    let se = boot_se(&drawn);
    assert!((measured - implied).abs() < 4.0 * se, "CV {measured} against {implied} (se {se})");
    let se_equal = boot_se(&flat);
    assert!((measured - equal).abs() > 4.0 * se_equal, "CV {measured}, plateaus at ir.peak {equal} (se {se_equal})");
    // And the drawn plateaus spread as ir.peak_spread says, within 4 of
    // their standard errors.
    let logits: Vec<f64> = draws.iter().map(|d| (d.peak / (1.0 - d.peak)).ln()).collect();
    let m = kilobee_model::stats::Moments::of(logits.iter().copied());
    let n = logits.len() as f64;
    assert!((m.mean - (p.ir.peak / (1.0 - p.ir.peak)).ln()).abs() < 4.0 * 0.8 / n.sqrt(), "mean logit {}", m.mean);
    assert!((m.std() / 0.8 - 1.0).abs() < 4.0 / (2.0 * (n - 1.0)).sqrt(), "sd of logits {}", m.std());
}

/// The fraction of `sorted` at or below `x`.
fn cdf(sorted: &[f64], x: f64) -> f64 {
    sorted.partition_point(|&v| v <= x) as f64 / sorted.len() as f64
}

/// Whether two samples agree at their 10th, 50th and 90th percentiles: at the
/// second sample's percentile `q`, the first's distribution function is
/// within 4.5 standard errors of the second's, `sqrt(F (1 - F) (1/n1 + 1/n2))`.
fn same_quantiles(a: &[f64], b: &[f64]) -> Result<(), String> {
    for q in [0.1, 0.5, 0.9] {
        let x = kilobee_analysis::percentile(b, q);
        let (fa, fb) = (cdf(a, x), cdf(b, x));
        let se = (fb * (1.0 - fb) * (1.0 / a.len() as f64 + 1.0 / b.len() as f64)).sqrt();
        if (fa - fb).abs() > 4.5 * se.max(1e-3) {
            return Err(format!("at the {q} quantile {x} mm: F {fa} against {fb} (se {se})"));
        }
    }
    Ok(())
}

#[test]
fn distance_estimates_follow_the_documented_signal_and_calibration() {
    // 30 pairs at each of 4, 6 and 8 cm, 120 s. For every message received,
    // an independent draw of the documented model for the same pair:
    // s = 10 d (d / 7)^(falloff / 2 - 1) / sqrt(a_i b_j) exp(signal_noise Z)
    // mm, the readings of s, the receiver's table for k_j and kilolib's
    // estimate. The samples agree at their 10th, 50th and 90th percentiles
    // per distance; a model without the calibration bias (k_j /
    // exp(distance_bias)) and one with the inverse-square law (falloff 2)
    // are told apart.
    let p = robot_params();
    assert!((p.ir.falloff - 2.0).abs() > 0.5, "the default fall-off {} is near the inverse square", p.ir.falloff);
    let set = [4.0, 6.0, 8.0];
    let distances: Vec<f64> = set.iter().flat_map(|&d| std::iter::repeat_n(d, 30)).collect();
    let (arena, pts) = pairs(&distances);
    let n = pts.len() as u64;
    let mut e = swarm::programs(n, &arena, Some(&pts), &p, 8, 0, |_| Tally::default()).unwrap();
    for _ in 0..(120.0 / p.robot.loop_s) as u64 {
        e.step();
    }
    let draws = e.robot_model().unwrap().draws().to_vec();
    let mut rng = stream::rng(8, 0, stream::BOOTSTRAP);
    for (g, &d) in set.iter().enumerate() {
        let (mut emulated, mut model, mut unbiased, mut square) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for j in (60 * g as u32)..(60 * (g as u32 + 1)) {
            let c = &e.controllers()[e.bodies().slot(j)];
            let i = j ^ 1;
            let (a, b, k) =
                (draws[i as usize].tx_power, draws[j as usize].rx_sensitivity, draws[j as usize].calibration_error);
            let table = crate::channel::calibration(k);
            let flat = crate::channel::calibration(k / p.ir.distance_bias.exp());
            for &(from, mm, raw) in &c.got {
                assert_eq!(from, i);
                assert!(mm >= 33, "an estimate below the diameter: {mm}");
                assert_eq!(crate::channel::estimate_distance(&table, &raw), mm);
                emulated.push(f64::from(mm));
                let z: f64 = StandardNormal.sample(&mut rng);
                let noise = (p.ir.signal_noise * z).exp();
                let s = 10.0 * d * (d / 7.0).powf(p.ir.falloff / 2.0 - 1.0) / (a * b).sqrt() * noise;
                assert!((crate::channel::signal(&p.ir, d, a, b, z) / s - 1.0).abs() < 1e-12);
                let raw = crate::channel::measurement(s);
                model.push(f64::from(crate::channel::estimate_distance(&table, &raw)));
                unbiased.push(f64::from(crate::channel::estimate_distance(&flat, &raw)));
                let raw = crate::channel::measurement(10.0 * d / (a * b).sqrt() * noise);
                square.push(f64::from(crate::channel::estimate_distance(&table, &raw)));
            }
        }
        for v in [&mut emulated, &mut model, &mut unbiased, &mut square] {
            v.sort_by(f64::total_cmp);
        }
        assert!(emulated.len() > 3000, "{d} cm: {} messages", emulated.len());
        same_quantiles(&emulated, &model).unwrap_or_else(|m| panic!("{d} cm: {m}"));
        assert!(same_quantiles(&emulated, &unbiased).is_err(), "{d} cm: the bias is not seen");
        // At 6 cm the two laws are 8% apart (at 4 and 8 cm, more than 20%).
        if d != 6.0 {
            assert!(same_quantiles(&emulated, &square).is_err(), "{d} cm: the fall-off is not seen");
        }
        // Estimates are about exp(distance_bias) too long at 7 cm: the median
        // within the spread of the receivers' tables and gains.
        let median = kilobee_analysis::percentile(&emulated, 0.5);
        let nominal = 10.0 * d * (d / 7.0).powf(p.ir.falloff / 2.0 - 1.0) * p.ir.distance_bias.exp();
        assert!((median / nominal - 1.0).abs() < 0.25, "{d} cm: median {median} against {nominal}");
    }
}

#[test]
fn the_inverse_square_fall_off_gives_the_first_models_readings_exactly() {
    // Without signal noise every message of a pair has one signal. At
    // falloff 2 its readings are those of the first robot model's
    // arithmetic, `10 sqrt(d^2) g` with `g = a^-1/2 b^-1/2` bit for bit
    // (exp(0) = 1); at falloff 1.2 the same messages arrive (the fall-off
    // changes readings, not receptions) with the readings of
    // channel::signal. 10 pairs at each of 3.4, 5, 7 and 9 cm, 20 s.
    let mut p = robot_params();
    p.ir.signal_noise = 0.0;
    let set = [3.4, 5.0, 7.0, 9.0];
    let distances: Vec<f64> = set.iter().flat_map(|&d| std::iter::repeat_n(d, 10)).collect();
    let (arena, pts) = pairs(&distances);
    let n = pts.len() as u64;
    let run = |falloff: f64| {
        let mut q = p.clone();
        q.ir.falloff = falloff;
        let mut e = swarm::programs(n, &arena, Some(&pts), &q, 9, 0, |_| Tally::default()).unwrap();
        for _ in 0..(20.0 / q.robot.loop_s) as u64 {
            e.step();
        }
        let draws = e.robot_model().unwrap().draws().to_vec();
        let pos = e.bodies().positions().to_vec();
        let slots: Vec<usize> = (0..n as u32).map(|id| e.bodies().slot(id)).collect();
        (tallies(&e), draws, pos, slots)
    };
    let (legacy, draws, pos, slots) = run(2.0);
    let (bent, ..) = run(1.2);
    let mut bent_ir = p.ir;
    bent_ir.falloff = 1.2;
    let mut messages = 0;
    for j in 0..n as usize {
        let i = j ^ 1;
        let (pi, pj) = (pos[slots[i]], pos[slots[j]]);
        let (dx, dy) = (pj[0] - pi[0], pj[1] - pi[1]);
        let d2 = dx * dx + dy * dy;
        let (a, b) = (draws[i].tx_power, draws[j].rx_sensitivity);
        let g = a.sqrt().recip() * b.sqrt().recip();
        let old = crate::channel::measurement(10.0 * d2.sqrt() * g);
        let new = crate::channel::measurement(crate::channel::signal(&bent_ir, d2.sqrt(), a, b, 0.0));
        assert_eq!(legacy[j].1.len(), bent[j].1.len(), "robot {j}: the fall-off changed receptions");
        for (l, m) in legacy[j].1.iter().zip(&bent[j].1) {
            assert_eq!(l.2, old, "robot {j}");
            assert_eq!(m.2, new, "robot {j}");
            assert_eq!(l.0, m.0);
        }
        messages += legacy[j].1.len();
        if d2 < 16.0 {
            // Close by, the slower fall-off reads dimmer: a longer estimate.
            assert!(new.high_gain < old.high_gain || new.high_gain == 1023, "robot {j}: {new:?} against {old:?}");
        }
    }
    assert!(messages > 2000, "{messages} messages");
}

/// A still robot that prints `bytes` a loop and notes its clock.
#[derive(Default, Clone)]
struct Printer {
    bytes: u32,
    loops: u64,
    first: Option<u32>,
    last: u32,
}

impl Controller for Printer {
    fn setup(&mut self, _: &mut Kilo) {}
    fn tick(&mut self, kilo: &mut Kilo) {
        assert_eq!(kilo.ticks(), self.loops, "Kilo::ticks is the robot's own loop count");
        self.loops += 1;
        let t = kilo.clock_ticks().unwrap();
        self.first.get_or_insert(t);
        self.last = t;
        if self.bytes > 0 {
            kilo.printed(1, self.bytes);
        }
    }
    fn message_tx(&mut self, _: &mut Kilo) -> Option<Message> {
        None
    }
    fn message_rx(&mut self, _: &mut Kilo, _: &Message, _: &Reception) {}
    fn observed_state(&self) -> u8 {
        0
    }
}

#[test]
fn kilo_ticks_per_loop_follow_the_loop_and_its_printing() {
    // kilo_ticks per loop = (loop_s + bytes * 10 / baud) * 30.52 on the
    // robot's own clock, whatever its rate: floor() makes the mean over L
    // loops exact to 1 / L tick.
    let p = robot_params();
    let arena = Arena::new(40.0, 3.3).unwrap();
    let bytes = [0u32, 40, 200, 0];
    let pts: Vec<Point> = (0..4).map(|i| [-15.0 + 10.0 * f64::from(i), 0.0]).collect();
    let mut e = swarm::programs(4, &arena, Some(&pts), &p, 2, 0, |i| Printer {
        bytes: bytes[i as usize],
        ..Printer::default()
    })
    .unwrap();
    e.set_loop_s(&[p.robot.loop_s, p.robot.loop_s, p.robot.loop_s, 0.02]).unwrap();
    let steps = 20_000;
    for _ in 0..steps {
        e.step();
    }
    let draws = e.robot_model().unwrap().draws().to_vec();
    let hz = 8e6 / 1024.0 / 256.0;
    for id in 0..4u32 {
        let c = &e.controllers()[e.bodies().slot(id)];
        let loop_s = if id == 3 { 0.02 } else { p.robot.loop_s };
        let own = loop_s + f64::from(c.bytes) * 10.0 / p.robot.serial_baud;
        let spans = (c.loops - 1) as f64;
        let per_loop = f64::from(c.last - c.first.unwrap()) / spans;
        assert!(
            (per_loop - own * hz).abs() <= 1.0 / spans + 1e-9,
            "robot {id}: {per_loop} ticks a loop, not {}",
            own * hz
        );
        // Loops in the run's swarm time: T c_i / own, within one.
        let expect = steps as f64 * p.robot.loop_s * draws[id as usize].clock_rate / own;
        assert!((c.loops as f64 - expect).abs() <= 1.0, "robot {id}: {} loops, not {expect}", c.loops);
    }
    // Printing is free at serial_baud 0.
    let mut free = p;
    free.robot.serial_baud = 0.0;
    let mut e =
        swarm::programs(1, &arena, Some(&pts[..1]), &free, 2, 0, |_| Printer { bytes: 200, ..Printer::default() })
            .unwrap();
    for _ in 0..1000 {
        e.step();
    }
    let c = &e.controllers()[0];
    assert!((c.loops as f64 - 1000.0 * e.robot_model().unwrap().draws()[0].clock_rate).abs() <= 1.0);
}

#[test]
fn loops_per_robot_are_set_by_id_and_checked() {
    let mut p = robot_params();
    p.robot.clock_spread = 0.0;
    let arena = Arena::new(40.0, 3.3).unwrap();
    let pts: Vec<Point> = (0..3).map(|i| [-10.0 + 10.0 * f64::from(i), 0.0]).collect();
    let mut e = swarm::programs(3, &arena, Some(&pts), &p, 2, 0, |_| Printer::default()).unwrap();
    let l = p.robot.loop_s;
    e.set_loop_s(&[l, 2.0 * l, 0.5 * l]).unwrap();
    for _ in 0..1000 {
        e.step();
    }
    let loops: Vec<u64> = (0..3).map(|id| e.controllers()[e.bodies().slot(id)].loops).collect();
    assert_eq!(loops, [1000, 500, 2000]);
    let err = e.set_loop_s(&[l, l]).unwrap_err();
    assert_eq!((err.field.as_str(), err.value.as_str()), ("loop_s", "2 values"));
    let err = e.set_loop_s(&[l, l, 0.0]).unwrap_err();
    assert_eq!(err.value, "0");
    assert!(err.allowed.contains("robot.loop_s / 100"), "{}", err.allowed);
    assert!(e.set_loop_s(&[l, l, f64::NAN]).is_err());
    // The ideal model runs one loop for every robot.
    let ideal = Params::default();
    let mut e = swarm::programs(3, &arena, Some(&pts), &ideal, 2, 0, |_| Printer::default()).unwrap();
    assert!(e.set_loop_s(&[l; 3]).is_ok());
    let err = e.set_loop_s(&[l, 2.0 * l, l]).unwrap_err();
    assert_eq!(err.value, (2.0 * l).to_string());
    assert!(err.allowed.contains("ideal"), "{}", err.allowed);
}

#[test]
fn a_period_shorter_than_a_step_is_refused_under_the_robot_model() {
    let mut p = robot_params();
    p.ir.period = 0.5 * p.robot.loop_s;
    p.ir.jitter = 0.0;
    let arena = Arena::new(20.0, 3.3).unwrap();
    let Err(swarm::BuildError::Param(e)) = swarm::walkers(3, &arena, None, &p, 1, 0) else { panic!("accepted") };
    assert_eq!(e.field, "ir.period");
}

/// Everything a run of `Tally` robots heard, by receiver id.
fn tallies(e: &Emulator<Tally>) -> Vec<(u64, Vec<Got>)> {
    (0..e.controllers().len() as u32)
        .map(|id| {
            let c = &e.controllers()[e.bodies().slot(id)];
            (c.sent, c.got.clone())
        })
        .collect()
}

#[test]
fn one_seed_gives_one_run_whatever_the_storage_order() {
    // Still robots (their physics does not depend on storage order): 60
    // robots in a 5 x 12 block, renumbered every 37 steps or never, give the
    // same messages, estimates and raw readings by id; so does a rerun.
    let p = robot_params();
    let arena = Arena::new(30.0, 3.3).unwrap();
    let pts: Vec<Point> = (0..60).map(|k| [-20.0 + 3.6 * f64::from(k % 12), -8.0 + 3.6 * f64::from(k / 12)]).collect();
    let run = |reorder: u64, seed: u64| {
        let mut q = p.clone();
        q.collision.reorder_every = reorder;
        let mut e = swarm::programs(60, &arena, Some(&pts), &q, seed, 0, |_| Tally::default()).unwrap();
        for _ in 0..3000 {
            e.step();
        }
        (tallies(&e), e.world.generation())
    };
    let (plain, g0) = run(0, 4);
    let (renumbered, g1) = run(37, 4);
    assert_eq!(g0, 0);
    assert!(g1 >= 80, "{g1} reorders");
    assert!(plain.iter().map(|t| t.1.len()).sum::<usize>() > 10_000);
    assert!(plain == renumbered, "storage order changed the run");
    assert!(plain == run(0, 4).0);
    assert!(plain != run(0, 5).0, "another seed, another run");
}

#[test]
fn bees_under_the_robot_model_repeat_exactly() {
    let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Fixed).unwrap();
    let s = Swarm::new(35, vec![5, 15, 15], 2).unwrap();
    let arena = Arena::new(20.0, 3.3).unwrap();
    let p = robot_params();
    let run = || {
        let mut e = swarm::bees(&model, &s, &arena, None, &p, 3, 1).unwrap();
        let mut c = crate::record::Collect::default();
        crate::record::record(&mut e, &crate::record::Plan::windows(2, 800, 8), &mut c).unwrap();
        (c, format!("{:?}", e.world))
    };
    let (a, world) = run();
    assert!(!a.detections.is_empty());
    assert!(run() == (a, world));
}

/// FNV-1a over 64-bit words: a fingerprint of a run that stays the same
/// across platforms and Rust versions.
#[derive(Clone, Copy)]
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn add(&mut self, v: u64) {
        for b in v.to_le_bytes() {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// A controller `C` whose every call (robot, its loop count and clock, and
/// what it sent or received, estimate and raw readings) goes into a
/// fingerprint.
#[derive(Clone)]
struct Pinned<C> {
    inner: C,
    fp: Fnv,
    events: u64,
}

impl<C: Controller> Pinned<C> {
    fn new(inner: C) -> Self {
        Pinned { inner, fp: Fnv::new(), events: 0 }
    }
    fn note(&mut self, kind: u64, kilo: &Kilo) {
        self.events += 1;
        self.fp.add(kind);
        self.fp.add(u64::from(kilo.uid()));
        self.fp.add(kilo.ticks());
        self.fp.add(kilo.clock_ticks().map_or(u64::MAX, u64::from));
    }
}

impl<C: Controller> Controller for Pinned<C> {
    fn setup(&mut self, kilo: &mut Kilo) {
        self.note(0, kilo);
        self.inner.setup(kilo);
    }
    fn tick(&mut self, kilo: &mut Kilo) {
        self.note(1, kilo);
        self.inner.tick(kilo);
    }
    fn message_tx(&mut self, kilo: &mut Kilo) -> Option<Message> {
        self.note(2, kilo);
        let m = self.inner.message_tx(kilo);
        if let Some(m) = &m {
            m.data.iter().for_each(|&b| self.fp.add(u64::from(b)));
        }
        m
    }
    fn message_rx(&mut self, kilo: &mut Kilo, message: &Message, reception: &Reception) {
        self.note(3, kilo);
        message.data.iter().for_each(|&b| self.fp.add(u64::from(b)));
        self.fp.add(reception.distance.to_bits());
        let raw = reception.measurement.expect("raw readings");
        self.fp.add(raw.high_gain as u64);
        self.fp.add(raw.low_gain as u64);
        self.inner.message_rx(kilo, message, reception);
    }
    fn observed_state(&self) -> u8 {
        self.inner.observed_state()
    }
}

/// A run's fingerprint: every robot's calls (by id) and its final position,
/// LED and state; and the number of calls.
fn fingerprint<C: Controller>(e: &Emulator<Pinned<C>>) -> (u64, u64) {
    let mut fp = Fnv::new();
    let mut events = 0;
    let b = e.bodies();
    for id in 0..e.controllers().len() as u32 {
        let k = b.slot(id);
        let c = &e.controllers()[k];
        fp.add(c.fp.0);
        events += c.events;
        fp.add(b.positions()[k][0].to_bits());
        fp.add(b.positions()[k][1].to_bits());
        fp.add(e.leds()[k] as u64);
        fp.add(u64::from(c.observed_state()));
    }
    (fp.0, events)
}

#[test]
fn robot_model_runs_are_pinned_exactly() {
    // Fingerprints of the per-receiver plateau and fall-off exponent
    // (issue 22) at their fitted defaults; the first robot model's (commit
    // 6f948cb) held until then, and held with the plateau's draw skipped,
    // peak_spread 0 and falloff 2. Optimisations must leave every call,
    // estimate, reading and final position as they are.
    let rule = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Fixed).unwrap();
    let p = robot_params();
    let bee_run = |n: u64, steps: u64, loops: Option<fn(u32) -> f64>| {
        let d = n * 3 / 7;
        let s = Swarm::new(n, vec![n - 2 * d, d, d], 2).unwrap();
        let arena = Arena::with_density(n, 0.028, 3.3).unwrap();
        let settings = crate::bee::BeeSettings::new(&rule, &p);
        let states = swarm::initial_states(&s, false, 7, 2);
        let mut e = swarm::programs(n, &arena, None, &p, 7, 2, |i| {
            Pinned::new(crate::bee::Bee::new(settings.clone(), states[i as usize]))
        })
        .unwrap();
        if let Some(f) = loops {
            let by_id: Vec<f64> = (0..n as u32).map(f).collect();
            e.set_loop_s(&by_id).unwrap();
        }
        for _ in 0..steps {
            e.step();
        }
        fingerprint(&e)
    };
    let bees = bee_run(35, 4000, None);
    // Loops from a third of a step to two steps: none, one or several a step.
    let mixed = bee_run(35, 3000, Some(|id| 0.0103 * (0.34 + 0.05 * f64::from(id % 34))));
    let big = bee_run(400, 1000, None);
    // A still cluster of listeners, some printing.
    let pts = hexagon_of_30();
    let arena = Arena::new(20.0, 3.3).unwrap();
    let mut e = swarm::programs(30, &arena, Some(&pts), &p, 5, 1, |i| {
        Pinned::new(Listener { print: (i % 4) as u32 * 7, ..Listener::default() })
    })
    .unwrap();
    for _ in 0..3000 {
        e.step();
    }
    let still = fingerprint(&e);
    assert_eq!(bees, (10757592993513388288, 160021));
    assert_eq!(mixed, (5493310534538511900, 135652));
    assert_eq!(big, (5859170895745747544, 463839));
    assert_eq!(still, (8352462876643358611, 103144));
}
