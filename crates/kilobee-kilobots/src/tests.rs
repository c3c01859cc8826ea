//! The emulator against its parameters and against the well-mixed limit.

use kilobee_model::{Dance, Model, Site, Swarm};
use kilobee_random::stream;
use kilobee_space::Arena;

use crate::controller::{Controller, Kilo, Message, Motion, Reception};
use crate::emulator::Emulator;
use crate::medium::Medium;
use crate::params::Params;
use crate::swarm;
use crate::world::World;

fn exact_params() -> Params {
    let mut p = Params::default();
    p.robot.speed_spread = 0.0;
    p.robot.turn_spread = 0.0;
    p
}

fn lone_robot(p: &Params, heading: f64) -> World {
    World::new(20.0, 3.3, p, &[[0.0, 0.0]], &[heading], &[p.robot.speed], &[p.robot.turn_rate.to_radians()])
}

#[test]
fn straight_speed_matches_the_parameter() {
    let p = exact_params();
    let mut w = lone_robot(&p, 0.7);
    w.bodies_mut().motion[0] = Motion::Straight;
    let loops = 1000;
    for _ in 0..loops {
        w.step();
    }
    let [x, y] = w.bodies().position(0);
    let dist = x.hypot(y);
    let expect = p.robot.speed * p.robot.loop_s * loops as f64;
    assert!((dist - expect).abs() < 1e-9, "{dist} vs {expect}");
    assert!((w.bodies().heading(0) - 0.7).abs() < 1e-12);
}

#[test]
fn turns_pivot_on_the_rear_leg_at_the_turn_rate() {
    let p = exact_params();
    for (motion, sign) in [(Motion::Left, 1.0), (Motion::Right, -1.0)] {
        let mut w = lone_robot(&p, 0.0);
        w.bodies_mut().motion[0] = motion;
        let loops = p.loops(p.walk.short_turn);
        for _ in 0..loops {
            w.step();
        }
        let turned = w.bodies().heading(0);
        let expect = sign * (p.robot.turn_rate * p.robot.loop_s * loops as f64).to_radians();
        assert!(
            (turned - expect).abs() < 1e-9,
            "{motion:?}: {} vs {} degrees",
            turned.to_degrees(),
            expect.to_degrees()
        );
        // The pivot leg has not moved: it is at (px, +-py) in the initial frame.
        let [px, py] = p.robot.pivot;
        let (leg_x, leg_y) = (px, sign * py);
        let [hx, hy] = w.bodies().direction(0);
        let [x, y] = w.bodies().position(0);
        let now_x = x + px * hx - sign * py * hy;
        let now_y = y + px * hy + sign * py * hx;
        assert!((now_x - leg_x).abs() < 1e-9 && (now_y - leg_y).abs() < 1e-9);
    }
    // 2.8 s at 45 deg/s is the study's short turn of about 125 degrees.
    assert!((p.loops(2.8) as f64 * p.robot.loop_s * 45.0 - 126.07).abs() < 0.01);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(12))]
    /// Walking robots never leave the arena, and no overlap exceeds the
    /// tolerance after any loop.
    #[test]
    fn robots_stay_inside_and_apart(n in 2u64..120, seed in 0u64..10_000, radius in 12.0f64..30.0) {
        let params = Params::default();
        let arena = Arena::new(radius, 3.3).unwrap();
        let n = n.min((0.45 * radius * radius / (1.65f64 * 1.65)) as u64);
        let mut e = swarm::walkers(n, &arena, None, &params, seed, 0).unwrap();
        for _ in 0..3000 {
            e.step();
            for &[x, y] in e.bodies().positions() {
                proptest::prop_assert!(x.hypot(y) <= radius - 1.65 + 1e-9);
            }
            let overlap = e.world.max_overlap();
            proptest::prop_assert!(overlap <= params.collision.tolerance, "overlap {} at loop {}", overlap, e.ticks());
        }
    }
}

/// A program that stands still, broadcasts every time, and counts receptions.
#[derive(Default)]
struct Counter {
    sent: u64,
    received: u64,
    max_distance: f64,
    distances: Vec<f64>,
}

impl Controller for Counter {
    fn setup(&mut self, _: &mut Kilo) {}
    fn tick(&mut self, kilo: &mut Kilo) {
        kilo.set_motion(Motion::Stop);
    }
    fn message_tx(&mut self, _: &mut Kilo) -> Option<Message> {
        self.sent += 1;
        Some(Message::default())
    }
    fn message_rx(&mut self, _: &mut Kilo, _: &Message, reception: &Reception) {
        let distance = reception.distance;
        self.received += 1;
        self.max_distance = self.max_distance.max(distance);
        self.distances.push(distance);
    }
    fn observed_state(&self) -> u8 {
        0
    }
}

fn pair(distance: f64, params: &Params) -> Emulator<Counter> {
    let pts = [[-0.5 * distance, 0.0], [0.5 * distance, 0.0]];
    let world = World::new(20.0, 3.3, params, &pts, &[0.0, 0.0], &[0.9, 0.9], &[0.8, 0.8]);
    let medium = Medium::new(
        2,
        params.loops(params.ir.period),
        params.ir.range,
        params.ir.success,
        params.ir.distance_noise,
        stream::rng(3, 0, 4),
    );
    Emulator::new(
        world,
        medium,
        vec![Counter::default(), Counter::default()],
        vec![stream::rng(3, 0, 5), stream::rng(3, 0, 6)],
        0,
    )
}

/// The standard normal distribution function (Abramowitz and Stegun 7.1.26,
/// error below 1.5e-7: far below the Kolmogorov-Smirnov tolerances here).
fn normal_cdf(z: f64) -> f64 {
    let x = z.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let poly =
        t * (0.254_829_592 + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-x * x).exp();
    if z >= 0.0 { 0.5 * (1.0 + erf) } else { 0.5 * (1.0 - erf) }
}

#[test]
fn distance_estimates_are_normal_around_the_true_distance() {
    // Two still robots 5 cm apart: every estimate is 5 + noise * Z (clipped at
    // 0, ten standard deviations away). Kolmogorov-Smirnov against N(5, 0.5^2)
    // at the 0.1% level, and the sample mean within 4 standard errors.
    let mut params = Params::default();
    params.ir.success = 1.0;
    let noise = params.ir.distance_noise;
    let mut e = pair(5.0, &params);
    for _ in 0..100_000 {
        e.step();
    }
    let mut all: Vec<f64> = e.controllers().iter().flat_map(|c| c.distances.iter().copied()).collect();
    let n = all.len();
    assert!(n > 3000, "{n} messages");
    let mean = all.iter().sum::<f64>() / n as f64;
    assert!((mean - 5.0).abs() < 4.0 * noise / (n as f64).sqrt(), "mean {mean}");
    let d = kilobee_analysis::kolmogorov_smirnov(&mut all, |x| normal_cdf((x - 5.0) / noise));
    let critical = kilobee_analysis::ks_critical(n, 0.001);
    assert!(d < critical, "KS distance {d} >= {critical} over {n} estimates");
    // A wrong noise level is detected by the same test.
    let d_wrong = kilobee_analysis::kolmogorov_smirnov(&mut all, |x| normal_cdf((x - 5.0) / (0.8 * noise)));
    assert!(d_wrong > critical, "{d_wrong}");
}

#[test]
fn messages_arrive_at_the_success_rate_and_never_beyond_range() {
    let params = Params::default();
    let mut e = pair(6.0, &params);
    for _ in 0..200_000 {
        e.step();
    }
    for c in e.controllers() {
        // Binomial(sent, 0.5): within 4.5 standard deviations.
        let (n, k) = (c.sent as f64, c.received as f64);
        let sd = (n * 0.25).sqrt();
        assert!((k - 0.5 * n).abs() < 4.5 * sd, "received {k} of {n}");
        assert!(n > 4000.0);
    }
    let mut far = pair(params.ir.range + 0.01, &params);
    for _ in 0..20_000 {
        far.step();
    }
    assert!(far.controllers().iter().all(|c| c.received == 0 && c.sent > 0));
    // Distance estimates are noisy around the truth.
    let mut exact = params;
    exact.ir.distance_noise = 0.0;
    exact.ir.success = 1.0;
    let mut e = pair(6.0, &exact);
    for _ in 0..500 {
        e.step();
    }
    assert!(e.controllers().iter().all(|c| (c.max_distance - 6.0).abs() < 1e-12 && c.received == c.sent));
}

#[test]
fn contact_networks_match_brute_force() {
    // Record windows of 0, 50 and 100 loops and compare with a brute-force
    // minimum over stored positions (by robot id: storage is renumbered every
    // 37 loops here, so the recorder must follow it).
    let mut params = Params::default();
    params.collision.reorder_every = 37;
    let arena = Arena::new(15.0, 3.3).unwrap();
    let mut e = swarm::walkers(30, &arena, None, &params, 4, 0).unwrap();
    let window = 100;
    assert!(e.world.generation() == 0);
    let mut rec = crate::contacts::ContactRecorder::new(window, &[0, 50, 100], 8.0, params.collision.skin);
    let mut history: Vec<Vec<[f64; 2]>> = Vec::new();
    for l in 0..=3 * window {
        e.step();
        let slots = e.slots();
        history.push(slots.iter().map(|&k| e.bodies().position(k as usize)).collect());
        if let Some((w, nets)) = rec.observe(l, &e.world) {
            assert_eq!((w + 1) * window, l);
            for (net, dt) in nets.iter().zip([0u64, 50, 100]) {
                let first = if dt == 0 { l } else { l + 1 - dt };
                let mut expect = Vec::new();
                for i in 0..30usize {
                    for j in i + 1..30 {
                        let d = (first..=l)
                            .map(|t| {
                                let p = &history[t as usize];
                                ((p[i][0] - p[j][0]).powi(2) + (p[i][1] - p[j][1]).powi(2)).sqrt()
                            })
                            .fold(f64::INFINITY, f64::min);
                        if d < 8.0 {
                            expect.push((i as u32, j as u32, d));
                        }
                    }
                }
                assert_eq!(net, &expect, "window {w}, delta_t {dt}");
            }
        }
    }
    assert!(e.world.generation() >= 8, "storage was renumbered");
}

#[test]
fn renumbering_storage_keeps_robots_and_their_programs_together() {
    // Robot ids, positions and controller states move together in a reorder.
    let params = Params::default();
    let arena = Arena::new(20.0, 3.3).unwrap();
    let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Fixed).unwrap();
    let swarm_ = Swarm::new(35, vec![5, 15, 15], 2).unwrap();
    let mut e = swarm::bees(&model, &swarm_, &arena, None, &params, 3, 0).unwrap();
    for _ in 0..500 {
        e.step();
    }
    let by_id = |e: &Emulator<crate::bee::Bee>| {
        let slots = e.slots();
        slots.iter().map(|&k| (e.bodies().position(k as usize), e.controllers()[k as usize].site())).collect::<Vec<_>>()
    };
    let before = by_id(&e);
    e.reorder();
    assert_eq!(by_id(&e), before);
    // The id -> slot map follows the slots.
    let b = e.bodies();
    assert!(b.ids().iter().enumerate().all(|(k, &id)| b.slot(id) == k && b.id(k) == id));
    let mut ids = e.bodies().ids().to_vec();
    ids.sort_unstable();
    assert_eq!(ids, (0..35).collect::<Vec<u32>>());
}

#[test]
fn squeeze_against_the_wall_regression() {
    // Found by the property test: 7 robots in R = 12 cm.
    let params = Params::default();
    let arena = Arena::new(12.0, 3.3).unwrap();
    let mut e = swarm::walkers(7, &arena, None, &params, 7086, 0).unwrap();
    for _ in 0..3000 {
        e.step();
        let overlap = e.world.max_overlap();
        assert!(overlap <= params.collision.tolerance, "overlap {} at loop {}", overlap, e.ticks());
    }
}

#[test]
fn controller_state_stays_small() {
    // The bee's per-loop state is read by every tick: keep it within a cache line.
    assert!(std::mem::size_of::<crate::bee::Bee>() <= 64, "{}", std::mem::size_of::<crate::bee::Bee>());
}

/// Robots per state at each window of `reps` replicates of a bee swarm.
fn bee_windows(model: &Model, swarm: &Swarm, window: u64, windows: u64, reps: u64) -> Vec<Vec<Vec<u64>>> {
    let mut params = Params::default();
    params.decision.window = window;
    let arena = Arena::new(20.0, 3.3).unwrap();
    (0..reps)
        .map(|r| {
            let mut e = swarm::bees(model, swarm, &arena, None, &params, 17, r).unwrap();
            let mut c = crate::record::Collect::default();
            crate::record::record(&mut e, &crate::record::Plan::windows(model.k(), window, windows), &mut c).unwrap();
            c.windows
        })
        .collect()
}

#[test]
fn geometric_dances_end_with_probability_one_over_quality_each_window() {
    // Nobody commits (lambda = 0, no discovery): every robot starts dancing for
    // site 1 and stops at each window's end with probability 1/q, so the
    // expected dancers at window w are N (1 - 1/q)^w. 300 replicates of 35
    // robots; each window's mean within 4.5 standard errors (binomial).
    let q = 4.0;
    let model = Model::new(vec![Site::new(q, 0.0)], 0.0, Dance::Geometric).unwrap();
    let swarm = Swarm::new(35, vec![0, 35], 1).unwrap();
    let reps = 300;
    let runs = bee_windows(&model, &swarm, 40, 6, reps);
    for w in 0..=6usize {
        let p = (1.0 - 1.0 / q).powi(w as i32);
        let total: u64 = runs.iter().map(|r| r[w][1]).sum();
        let n = (reps * 35) as f64;
        let sd = (n * p * (1.0 - p)).sqrt().max(1e-9);
        assert!((total as f64 - n * p).abs() <= 4.5 * sd, "window {w}: {total} dancing, expected {}", n * p);
    }
    // Fixed dances of the same length end exactly at window q.
    let fixed = Model::new(vec![Site::new(q, 0.0)], 0.0, Dance::Fixed).unwrap();
    for r in bee_windows(&fixed, &swarm, 40, 6, 2) {
        let dancing: Vec<u64> = r.iter().map(|c| c[1]).collect();
        assert_eq!(dancing, [35, 35, 35, 35, 0, 0, 0]);
    }
}

#[test]
fn three_sites_without_imitation_reach_the_isolated_stationary_state() {
    // lambda = 0: robots decide alone, and the stationary fractions of three
    // sites are f_0 = 1 / (1 + sum pi_m q_m), f_j = pi_j q_j f_0 for either
    // dance. Mean over windows 40..400 and 16 replicates, within 5 standard
    // errors of the replicate means.
    for dance in [Dance::Fixed, Dance::Geometric] {
        let sites = vec![Site::new(3.0, 0.1), Site::new(5.0, 0.2), Site::new(2.0, 0.3)];
        let model = Model::new(sites, 0.0, dance).unwrap();
        let swarm = Swarm::new(35, vec![8, 9, 9, 9], 3).unwrap();
        let exact = model.isolated_stationary();
        let runs = bee_windows(&model, &swarm, 20, 400, 16);
        for (j, &f) in exact.iter().enumerate() {
            let means: Vec<f64> =
                runs.iter().map(|r| r[40..].iter().map(|c| c[j] as f64 / 35.0).sum::<f64>() / 361.0).collect();
            let m = kilobee_model::stats::Moments::of(means.iter().copied());
            let se = m.sem().unwrap();
            assert!((m.mean - f).abs() < 5.0 * se, "{dance:?} f_{j}: {} vs {f} (se {se})", m.mean);
        }
    }
}
