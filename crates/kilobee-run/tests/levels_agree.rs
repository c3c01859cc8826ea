//! Cross-level agreement: the well-mixed swarm against the mean field, and the
//! run's output against thread count and a pinned seed.

use kilobee_kilobots::controller::Controller;
use kilobee_kilobots::params::Params;
use kilobee_meanfield::stationary;
use kilobee_model::stats::Moments;
use kilobee_model::{Dance, Model, Site, Swarm};
use kilobee_random::stream;
use kilobee_run::Wants;
use kilobee_run::files::{Sinks, write};
use kilobee_run::run::run;
use kilobee_run::{Overrides, Scenario};
use kilobee_space::Arena;
use kilobee_swarm::Engine;

fn scenario(
    level: &str,
    dance: &str,
    pi: [f64; 2],
    lambda: f64,
    n: u64,
    replicates: u64,
    (steps, transient): (u64, u64),
) -> Scenario {
    let third = n / 3;
    let int = |x: u64| toml::Value::Integer(x as i64);
    let initial = toml::Value::Array(vec![int(n - 2 * third), int(third), int(third)]);
    Scenario::example()
        .edit([
            ("level", level.into()),
            ("seed", 11.into()),
            ("replicates", int(replicates)),
            ("model.lambda", lambda.into()),
            ("model.dance", dance.into()),
            ("model.sites.0.discovery", pi[0].into()),
            ("model.sites.1.discovery", pi[1].into()),
            ("swarm.n", int(n)),
            ("swarm.initial", initial),
            ("time.steps", int(steps)),
            ("time.transient", int(transient)),
        ])
        .unwrap()
}

#[test]
fn large_well_mixed_swarm_matches_the_mean_field() {
    // N = 10^6: finite-size bias of the stationary mean is O(1/N) ~ 1e-6, far
    // below the tolerance, which is 5 standard errors of the mean (from the
    // spread of the replicates' time averages) plus 1e-5. Fixed dances start as
    // synchronised cohorts whose echo decays slowly (period ~ q, still ~1e-4 at
    // step 400 for lambda = 0.9), hence their longer transient.
    for dance in ["geometric", "fixed"] {
        for pi in [[0.3, 0.3], [0.4, 0.2]] {
            for lambda in [0.0, 0.3, 0.6, 0.9] {
                let (steps, transient) = if dance == "fixed" { (2500, 1500) } else { (600, 200) };
                let s = scenario("well-mixed", dance, pi, lambda, 1_000_000, 8, (steps, transient));
                let summary = run(&s, Wants::default(), &|| {}).unwrap().summary;
                let exact = stationary(s.model().unwrap());
                let sem = summary.stationary.sem.clone().unwrap();
                for (j, ((mean, exact), sem)) in summary.stationary.mean.iter().zip(&exact.f).zip(&sem).enumerate() {
                    let tol = 5.0 * sem + 1e-5;
                    assert!(
                        (mean - exact).abs() < tol,
                        "{dance} {pi:?} lambda {lambda} f_{j}: {mean} vs {exact} (sem {sem})"
                    );
                }
                let q = (summary.consensus.mean - exact.consensus).abs();
                assert!(q < 5.0 * summary.consensus.sem.unwrap() + 3e-5, "{dance} {pi:?} {lambda}: Q");
            }
        }
    }
}

#[test]
fn mean_field_level_is_the_ode_stationary_point() {
    let s = scenario("mean-field", "geometric", [0.3, 0.3], 0.6, 35, 1, (3000, 2500));
    let summary = run(&s, Wants::default(), &|| {}).unwrap().summary;
    let exact = stationary(s.model().unwrap());
    for j in 0..3 {
        assert!((summary.stationary.mean[j] - exact.f[j]).abs() < 1e-8);
        assert!(summary.stationary.std[j] < 1e-8);
    }
}

fn output_with_threads(s: &Scenario, threads: usize) -> (Vec<u8>, String) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut buf = Vec::new();
        let summary = write(s, &mut Sinks::timeseries(&mut buf), &|| {}).unwrap();
        (buf, serde_json::to_string(&summary).unwrap())
    })
}

#[test]
fn output_is_identical_for_any_thread_count() {
    for engine_dance in [("counts", "fixed"), ("agents", "geometric")] {
        let s = scenario("well-mixed", engine_dance.1, [0.3, 0.3], 0.6, 35, 150, (200, 50));
        let s = s.edit([("swarm.engine", engine_dance.0.into())]).unwrap();
        let one = output_with_threads(&s, 1);
        let three = output_with_threads(&s, 3);
        assert!(one == three, "{engine_dance:?}: output differs between 1 and 3 threads");
    }
}

#[test]
fn quenched_output_is_identical_for_any_thread_count() {
    let s = scenario("quenched", "fixed", [0.3, 0.3], 0.6, 35, 100, (200, 50));
    let s = s.edit([("network.r_int", 6.5.into())]).unwrap();
    let one = output_with_threads(&s, 1);
    let three = output_with_threads(&s, 3);
    assert!(one == three, "quenched output differs between 1 and 3 threads");
    // A different r_int changes the result: the network is really used.
    let s = s.edit([("network.r_int", 12.0.into())]).unwrap();
    assert!(output_with_threads(&s, 2) != one);
}

#[test]
fn value_stability_of_a_run() {
    // Pinned: the stationary summary of a small fixed-seed run. Any change to
    // the random streams, the engines or the statistics shows up here.
    let s = scenario("well-mixed", "geometric", [0.3, 0.3], 0.6, 35, 4, (100, 50));
    let (csv, json) = output_with_threads(&s, 2);
    let text = String::from_utf8(csv).unwrap();
    let last = text.lines().last().unwrap().to_string();
    let summary: serde_json::Value = serde_json::from_str(&json).unwrap();
    let got = format!("{last} | {} | {}", summary["stationary"]["mean"], summary["consensus"]["mean"]);
    assert_eq!(got, PINNED);
}

const PINNED: &str = "3,100,0.14285714285714285,0.4,0.45714285714285713 | [0.14019607843137255,0.2840336134453782,0.5757703081232493] | 0.007703081232492998";

fn kilobots_scenario(extra_record: &str) -> Scenario {
    let text = format!(
        r#"
level = "kilobots"
seed = 5
replicates = 5
[model]
lambda = 0.6
dance = "fixed"
sites = [ {{ quality = 3, discovery = 0.3 }}, {{ quality = 4, discovery = 0.3 }} ]
[swarm]
n = 20
initial = [4, 8, 8]
[time]
steps = 6
transient = 2
[arena]
radius = 15.0
[decision]
window = 200
[record]
{extra_record}
"#
    );
    Scenario::from_toml(&text, "kb.toml", &Overrides::default()).unwrap()
}

/// Every output of a kilobots run, as bytes.
fn kilobots_outputs(s: &Scenario, threads: usize, spool: Option<&std::path::Path>) -> Vec<Vec<u8>> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let (mut ts, mut det, mut traj, mut cont) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let summary = {
            let mut sinks = Sinks {
                timeseries: &mut ts,
                detections: Some(&mut det),
                trajectory: Some(&mut traj),
                contacts: Some(&mut cont),
                serial: None,
                botinfo: None,
                spool,
            };
            write(s, &mut sinks, &|| {}).unwrap()
        };
        vec![ts, det, traj, cont, serde_json::to_vec(&summary).unwrap()]
    })
}

#[test]
fn kilobots_outputs_are_identical_for_any_thread_count_and_spooling() {
    let s = kilobots_scenario("trajectory_every = 50\ncontacts_delta_t = [0, 100, 200]");
    let one = kilobots_outputs(&s, 1, None);
    let temp = tempfile::tempdir().unwrap();
    let dir = temp.path();
    let three = kilobots_outputs(&s, 3, Some(dir));
    assert!(one == three, "kilobots outputs differ between 1 thread in memory and 3 threads spooled");
    assert!(std::fs::read_dir(dir).unwrap().next().is_none(), "spool files left behind");
    let text = |i: usize| String::from_utf8(one[i].clone()).unwrap();
    assert_eq!(text(0).lines().count(), 1 + 5 * 7);
    assert!(text(1).starts_with("replicate,window,robot,detected,site_1,site_2\n"));
    // 20 robots every 50 loops over 6 windows of 200 loops: 25 frames per replicate.
    assert_eq!(text(2).lines().count(), 1 + 5 * 25 * 20);
    for row in text(3).lines().skip(1) {
        let cols: Vec<&str> = row.split(',').collect();
        let d: f64 = cols[5].parse().unwrap();
        assert!((3.3 - 0.01..12.0).contains(&d), "{row}");
    }
    // Detections per site never exceed the robots detected.
    for row in text(1).lines().skip(1) {
        let c: Vec<u32> = row.split(',').map(|x| x.parse().unwrap()).collect();
        assert!(c[4] + c[5] <= c[3] && c[3] < 20, "{row}");
    }
}

#[test]
fn value_stability_of_a_kilobots_run() {
    // Pinned: the last window of the last replicate and the detection mean.
    let s = kilobots_scenario("");
    let out = kilobots_outputs(&s, 2, None);
    let ts = String::from_utf8(out[0].clone()).unwrap();
    let summary: serde_json::Value = serde_json::from_slice(&out[4]).unwrap();
    let got = format!("{} | {}", ts.lines().last().unwrap(), summary["detected"]["mean"]);
    assert_eq!(got, KILOBOTS_PINNED);
}

// Last changed by the faster emulator (issue 14): pairs pushed apart are
// left at the slack instead of exact contact, Gauss-Seidel passes after the
// first follow the pushed robots' cached partners, and a broadcast draws
// every receiver's reception before the distance noises, over candidates from
// the contact cell list. Against the previous emulator the stationary
// fractions agree within the combined standard errors (README, benchmarks).
const KILOBOTS_PINNED: &str = "4,6,0.5,0.1,0.4 | 3.3862068965517245";

/// Stationary mean of f_2 over windows `transient..windows` of each replicate,
/// with its standard error over replicates.
fn stationary_f2(mut window_counts: impl FnMut(u64) -> Vec<f64>, reps: u64) -> (f64, f64) {
    let mut means = Moments::default();
    for r in 0..reps {
        let mut one = Moments::default();
        window_counts(r).into_iter().for_each(|x| one.push(x));
        means.push(one.mean);
    }
    (means.mean, means.sem().unwrap_or(f64::INFINITY))
}

#[test]
fn all_hearing_all_is_the_self_excluded_well_mixed_swarm() {
    // Range over the whole arena, every message received, no distance filter:
    // an uncommitted robot hears all N - 1 others each window, so its f_j is
    // n_j / (N - 1) — exactly the quenched engine on a complete graph (the
    // well-mixed rule up to self-exclusion). Same law: tolerance 5 combined
    // standard errors.
    let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Fixed).unwrap();
    let swarm = Swarm::new(35, vec![5, 15, 15], 2).unwrap();
    let arena = Arena::new(20.0, 3.3).unwrap();
    let mut params = Params::default();
    params.ir.range = 100.0;
    params.ir.success = 1.0;
    params.decision.max_distance = 1000.0;
    params.decision.window = 200; // 4 broadcasts per robot per window suffice with success 1
    let (windows, transient, reps) = (160u64, 30u64, 40u64);
    let (bee, se_bee) = stationary_f2(
        |r| {
            let mut e = kilobee_kilobots::swarm::bees(&model, &swarm, &arena, None, &params, 9, r).unwrap();
            let mut f2 = Vec::new();
            for l in 0..=windows * params.decision.window {
                e.step();
                if l % params.decision.window == 0 && l / params.decision.window >= transient {
                    f2.push(e.controllers().iter().filter(|b| b.observed_state() == 2).count() as f64 / 35.0);
                }
            }
            f2
        },
        reps,
    );
    let (quenched, se_q) = stationary_f2(
        |r| {
            let all: Vec<(u32, u32)> = (0..35u32).flat_map(|i| (i + 1..35).map(move |j| (i, j))).collect();
            let mut e =
                kilobee_swarm::quenched::Quenched::new(&model, &swarm, kilobee_space::Csr::from_edges(35, &all));
            let mut rng = stream::rng(9, r, 0);
            let mut f2 = Vec::new();
            for t in 0..windows {
                e.step(&mut rng);
                if t + 1 >= transient {
                    f2.push(e.counts()[2] as f64 / 35.0);
                }
            }
            f2
        },
        200,
    );
    let tol = 5.0 * (se_bee * se_bee + se_q * se_q).sqrt();
    assert!((bee - quenched).abs() < tol, "emulated {bee} vs quenched complete graph {quenched} (tol {tol})");
}
