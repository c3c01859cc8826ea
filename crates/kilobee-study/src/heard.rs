//! Section 11, who hears whom: percolation of the time-integrated heard
//! networks under both channel models. Robots i and j are linked in a window
//! of Delta_t loops when one received a message from the other in it with an
//! estimated distance below r (what the receiver's program sees: under the
//! robot model the estimate of its own calibration). Per window the smallest
//! estimate of each pair is kept, so one pass serves every r, as the contact
//! networks of section 4 keep the smallest true distance; the contact
//! networks of the same runs are recorded beside them.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use kilobee_kilobots::bee::{Bee, BeeSettings};
use kilobee_kilobots::contacts::{ContactRecorder, Network};
use kilobee_kilobots::controller::{Controller, Kilo, Message, Reception};
use kilobee_kilobots::emulator::Emulator;
use kilobee_kilobots::swarm;
use kilobee_network::percolation::{Percolation, Point};
use kilobee_plot::{Series, Style, lighten};
use kilobee_run::RunError;
use kilobee_run::percolation::{Recorded, run};
use kilobee_run::scenario::Scenario;
use rayon::prelude::*;

use super::channel::{LAMBDAS, MODELS, style_of};
use super::{Cell, Columns, Drawn, Out, ReproduceError, Study, figure, list};

/// Integration windows of the heard networks (loops). A single loop holds
/// about one broadcast of the whole swarm, so there is no heard snapshot.
const HEARD_DT: [u64; 2] = [400, 800];

/// Integration windows of the contact networks of the same runs (loops).
const CONTACT_DT: [u64; 3] = [0, 400, 800];

/// The lambda of the heard networks.
const LAMBDA: f64 = 0.6;

/// Replicates per model: the first of the section's runs at [`LAMBDA`],
/// 1500 configurations each.
const REPLICATES: u64 = 10;

/// A bee that notes every message it receives closer than `r_max` by its
/// estimate: the sender, the estimate and the swarm step (the robot model's
/// robots count their own loops, so the step comes from the stepping loop).
struct Listener {
    bee: Bee,
    uid: u32,
    step: Arc<AtomicU64>,
    r_max: f64,
    /// `(receiver, sender, estimated distance, step)` since the last window boundary.
    heard: Vec<(u32, u32, f64, u64)>,
}

/// The sender of a bee's message: its payload starts with the sender's uid,
/// little-endian (`Bee::message_tx`).
fn sender(m: &Message) -> u32 {
    u32::from_le_bytes([m.data[0], m.data[1], m.data[2], m.data[3]])
}

impl Controller for Listener {
    fn setup(&mut self, kilo: &mut Kilo) {
        self.uid = kilo.uid();
        self.bee.setup(kilo);
    }

    #[inline]
    fn tick(&mut self, kilo: &mut Kilo) {
        self.bee.tick(kilo);
    }

    fn message_tx(&mut self, kilo: &mut Kilo) -> Option<Message> {
        self.bee.message_tx(kilo)
    }

    fn message_rx(&mut self, kilo: &mut Kilo, message: &Message, reception: &Reception) {
        if reception.distance < self.r_max {
            let step = self.step.load(Ordering::Relaxed);
            self.heard.push((self.uid, sender(message), reception.distance, step));
        }
        self.bee.message_rx(kilo, message, reception);
    }

    fn observed_state(&self) -> u8 {
        self.bee.observed_state()
    }
}

/// The networks of one replicate, windows from the transient on.
#[derive(Debug, Clone, PartialEq)]
struct Networks {
    /// `heard[d][w]`, for `HEARD_DT[d]`.
    heard: Vec<Vec<Network>>,
    /// `contacts[d][w]`, for `CONTACT_DT[d]`.
    contacts: Vec<Vec<Network>>,
}

/// Smallest estimate per pair of one window, for each heard `delta_t`: dense
/// upper triangles (N = 35 here).
struct Minima {
    n: usize,
    min: Vec<Vec<f64>>,
}

impl Minima {
    fn new(n: usize, windows: usize) -> Self {
        Minima { n, min: vec![vec![f64::INFINITY; n * n]; windows] }
    }

    /// Folds in the messages received up to the boundary `boundary` and clears them.
    fn drain(&mut self, listeners: &mut [Listener], boundary: u64, delta_t: &[u64]) {
        for l in listeners {
            for (a, b, d, step) in l.heard.drain(..) {
                // Window w's last delta_t loops: boundary - delta_t < step <= boundary.
                let age = boundary - step;
                let k = a.min(b) as usize * self.n + a.max(b) as usize;
                for (m, &dt) in self.min.iter_mut().zip(delta_t) {
                    if age < dt {
                        m[k] = m[k].min(d);
                    }
                }
            }
        }
    }

    /// The networks of the window (sorted by pair) and reset.
    fn take(&mut self) -> Vec<Network> {
        let n = self.n;
        self.min
            .iter_mut()
            .map(|m| {
                let mut net = Network::new();
                for i in 0..n {
                    for j in i + 1..n {
                        let d = std::mem::replace(&mut m[i * n + j], f64::INFINITY);
                        if d.is_finite() {
                            net.push((i as u32, j as u32, d));
                        }
                    }
                }
                net
            })
            .collect()
    }
}

/// The swarm of replicate `replicate`, built as kilobee-run builds a bee
/// swarm (`swarm::bees`), each bee wrapped in a [`Listener`].
fn listeners(
    scenario: &Scenario,
    replicate: u64,
    step: &Arc<AtomicU64>,
    r_max: f64,
) -> Result<Emulator<Listener>, RunError> {
    let p = scenario.kilobots();
    let positions = scenario.positions().map(|p| p.points.as_slice());
    let settings = BeeSettings::new(scenario.model().expect("the study's swarm has a model"), p);
    let states = swarm::initial_states(scenario.swarm(), positions.is_some(), scenario.seed(), replicate);
    let bee = |i: u64| Listener {
        bee: Bee::new(settings.clone(), states[i as usize]),
        uid: 0,
        step: step.clone(),
        r_max,
        heard: Vec::new(),
    };
    Ok(swarm::programs(scenario.swarm().n(), scenario.arena(), positions, p, scenario.seed(), replicate, bee)?)
}

/// Runs replicate `replicate` for the scenario's windows, recording the heard
/// networks for `heard_dt` and the contact networks for `contact_dt` up to
/// `r_max` of every window from the transient on; `each(loop, swarm)` is
/// called after every loop.
fn networks(
    scenario: &Scenario,
    replicate: u64,
    (heard_dt, contact_dt): (&[u64], &[u64]),
    r_max: f64,
    mut each: impl FnMut(u64, &Emulator<Listener>),
) -> Result<Networks, RunError> {
    let step = Arc::new(AtomicU64::new(0));
    let mut e = listeners(scenario, replicate, &step, r_max)?;
    let window = scenario.kilobots().decision.window;
    let skin = scenario.kilobots().collision.skin;
    let mut contacts = ContactRecorder::new(window, contact_dt, r_max, skin);
    let mut minima = Minima::new(scenario.swarm().n() as usize, heard_dt.len());
    let mut out = Networks { heard: vec![Vec::new(); heard_dt.len()], contacts: vec![Vec::new(); contact_dt.len()] };
    let from = scenario.transient();
    for l in 0..=scenario.steps() * window {
        step.store(l, Ordering::Relaxed);
        e.step();
        if let Some((w, nets)) = contacts.observe(l, &e.world)
            && w >= from
        {
            out.contacts.iter_mut().zip(nets).for_each(|(o, n)| o.push(n));
        }
        if l > 0 && l % window == 0 {
            minima.drain(e.controllers_mut(), l, heard_dt);
            let nets = minima.take();
            if l / window > from {
                out.heard.iter_mut().zip(nets).for_each(|(o, n)| o.push(n));
            }
        }
        each(l, &e);
    }
    Ok(out)
}

/// One network analysed: model, `"heard"` or `"contact"`, delta_t.
type Analysed = (&'static str, &'static str, u64, Percolation);

/// Section 11's heard networks: `11_heard_percolation.csv`,
/// `11_heard_thresholds.csv` and their figures.
pub(crate) fn percolation(out: &mut Out, study: Study) -> Result<(), ReproduceError> {
    let l = LAMBDAS.iter().position(|&x| x == LAMBDA).expect("a lambda of the section");
    let scenarios: Vec<Scenario> = MODELS
        .iter()
        .map(|m| super::channel::swarm(study, l, m, study.pick(REPLICATES, 2)))
        .collect::<Result<_, _>>()?;
    let radii = super::networks::radii(study);
    let r_max = *radii.last().expect("radii");
    let tasks: Vec<(usize, u64)> =
        (0..scenarios.len()).flat_map(|m| (0..scenarios[m].replicates()).map(move |r| (m, r))).collect();
    // Replicates in parallel, combined in task order.
    let runs: Vec<Networks> = tasks
        .par_iter()
        .map(|&(m, r)| networks(&scenarios[m], r, (&HEARD_DT, &CONTACT_DT), r_max, |_, _| {}))
        .collect::<Result<_, _>>()?;
    let mut sources = Vec::new();
    for (m, s) in scenarios.iter().enumerate() {
        let of = || runs.iter().zip(&tasks).filter(move |(_, t)| t.0 == m).map(|(n, _)| n);
        let recorded =
            |networks: Vec<Network>| Recorded { n: s.swarm().n() as usize, radius: s.arena().radius(), networks };
        for (d, &dt) in HEARD_DT.iter().enumerate() {
            sources.push((MODELS[m], "heard", dt, recorded(of().flat_map(|n| n.heard[d].clone()).collect()), s.seed()));
        }
        for (d, &dt) in CONTACT_DT.iter().enumerate() {
            let nets = of().flat_map(|n| n.contacts[d].clone()).collect();
            sources.push((MODELS[m], "contact", dt, recorded(nets), s.seed()));
        }
    }
    let analysed: Vec<Analysed> = sources
        .par_iter()
        .map(|(model, kind, dt, src, seed)| {
            let Ok(p) = run(src, src.networks.len() as u64, &radii, study.pick(200, 20), *seed);
            (*model, *kind, *dt, p)
        })
        .collect();
    write(out, &scenarios[0], &analysed)
}

fn network_cells(a: &Analysed) -> Vec<Cell> {
    vec![a.0.into(), a.1.into(), a.3.n.into(), a.2.into()]
}

const NETWORK: [&str; 4] = ["model", "network", "n", "delta_t"];

fn write(out: &mut Out, s: &Scenario, analysed: &[Analysed]) -> Result<(), ReproduceError> {
    let curves = Columns::new(&NETWORK).then(&["r", "eta", "mean_size", "mean_size_se"]);
    let curves = curves.then(&["largest_fraction", "largest_fraction_se", "mean_degree", "mean_degree_se"]);
    let mut curves = curves.rows();
    let mut thresholds = Columns::new(&NETWORK).then(&["configs", "r_star", "r_star_err", "eta_star"]).rows();
    for a in analysed {
        super::networks::push_percolation(&mut curves, &mut thresholds, &network_cells(a), &a.3);
    }
    let n = s.swarm().n();
    let what = format!(
        "N = {n} Rust bees in R = {} cm at lambda = {LAMBDA}, {} replicates of {} windows per model (both models sharing a seed, the first replicates of the lambda = {LAMBDA} runs above), every window from the transient of {} on a configuration",
        s.arena().radius(),
        s.replicates(),
        s.steps(),
        s.transient()
    );
    out.csv(
        "11_heard_percolation",
        &format!(
            "heard networks (i, j linked when one received a message from the other within the last delta_t loops of a window with an estimated distance below r) and contact networks (centre distance below r at some loop of them) of the same runs, under each channel model: <S> (largest excluded), S_max/N and <k> against r, mean and standard error over configurations; {what}"
        ),
        &curves,
    )?;
    out.csv(
        "11_heard_thresholds",
        "percolation threshold r* (peak of <S>) of each network of 11_heard_percolation.csv, with its error (grid and bootstrap) and eta* = N r*^2 / R^2",
        &thresholds,
    )?;
    out.figures(&figures(analysed, &what))
}

/// Heard networks by model (robot black and solid, ideal blue and dashed),
/// lighter for the shorter delta_t; the contact network of the robot
/// model's runs as grey points.
fn series(analysed: &[Analysed], y: impl Fn(&Point) -> (f64, f64), with_r_star: bool) -> Vec<Series> {
    let mut out = Vec::new();
    for a in analysed {
        let (model, kind, dt, p) = (a.0, a.1, a.2, &a.3);
        let label = if with_r_star {
            format!("{kind}, {model}, dt = {dt} (r* = {:.2} +- {:.2} cm)", p.threshold.r_star, p.threshold.r_star_err)
        } else {
            format!("{kind}, {model}, dt = {dt}")
        };
        let shade = 0.35 * HEARD_DT.iter().position(|&x| x == dt).map_or(0.0, |i| (HEARD_DT.len() - 1 - i) as f64);
        let pts = |every: usize| p.points.iter().step_by(every).map(|q| (q.r_int, y(q).0, y(q).1)).collect();
        if kind == "heard" {
            let colour = if model == MODELS[0] { (20, 20, 20) } else { (31, 119, 180) };
            out.push(Series::new(label, lighten(colour, shade), pts(1)).with_style(style_of(model)));
        } else if model == MODELS[0] && dt == *CONTACT_DT.last().expect("delta_t") {
            // One contact network for reference: the models' differ only through the bees' decisions.
            out.push(Series::new(label, (150, 150, 150), pts(4)).with_style(Style::Points));
        }
    }
    out
}

fn figures(analysed: &[Analysed], what: &str) -> Vec<Drawn> {
    let r_star = |model: &str, kind: &str, dt: u64| {
        analysed.iter().find(|a| a.0 == model && a.1 == kind && a.2 == dt).map_or(f64::NAN, |a| a.3.threshold.r_star)
    };
    let dt = *HEARD_DT.last().expect("delta_t");
    let summary = format!(
        "at dt = {dt} r* = {:.2} cm (robot model) and {:.2} cm (ideal) against {:.2} cm for the contact network",
        r_star(MODELS[0], "heard", dt),
        r_star(MODELS[1], "heard", dt),
        r_star(MODELS[0], "contact", dt)
    );
    vec![
        Drawn::new(
            "11_heard_mean_size",
            format!(
                "mean cluster size <S> of the heard networks against the estimated distance r, integrated over delta_t = {} loops, robot channel model black and solid, ideal blue and dashed, lighter for the shorter delta_t (bars one standard error), the contact network of the robot model's runs at delta_t = {dt} grey; {what}; {summary}",
                list(&HEARD_DT)
            ),
            figure(
                "Mean cluster size of the heard networks",
                "estimated distance r (cm)",
                "<S> (largest cluster excluded)",
                series(analysed, |q| (q.mean_size.mean, q.mean_size.se), true),
            ),
        ),
        Drawn::new(
            "11_heard_largest",
            "largest cluster S_max / N of the same networks against r".to_string(),
            figure(
                "Largest cluster of the heard networks",
                "estimated distance r (cm)",
                "S_max / N",
                series(analysed, |q| (q.largest_fraction.mean, q.largest_fraction.se), false),
            ),
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(model: &str, edits: Vec<(&str, toml::Value)>) -> Scenario {
        let s = super::super::channel::swarm(Study { quick: true }, 2, model, 1).unwrap();
        let mut s = s.edit(edits).unwrap();
        s = s.edit(vec![("time.steps", super::super::int(8)), ("time.transient", super::super::int(2))]).unwrap();
        s
    }

    #[test]
    fn the_listening_swarm_runs_as_kilobee_runs_the_bees() {
        // The wrapper forwards every call: the fractions per window are those
        // of kilobee-run's own run of the scenario, bit for bit, under both models.
        for model in MODELS {
            let s = scenario(model, vec![]);
            let sim = super::super::simulate(&s, false).unwrap();
            let mut fractions = Vec::new();
            let window = s.kilobots().decision.window;
            networks(&s, 0, (&HEARD_DT, &CONTACT_DT), 12.0, |l, e| {
                if l % window == 0 {
                    let mut counts = [0u64; 3];
                    e.controllers().iter().for_each(|c| counts[c.observed_state() as usize] += 1);
                    fractions.push(counts.iter().map(|&c| c as f64 / 35.0).collect::<Vec<_>>());
                }
            })
            .unwrap();
            assert_eq!(fractions, sim.series.replicates[0], "{model}");
        }
    }

    #[test]
    fn ideal_heard_links_without_noise_are_contacts_no_closer_than_their_estimate() {
        // A message is sent after the loop's motion, at the distance the
        // contact recorder sees in that loop; without noise its estimate is
        // that distance, so every heard pair was in contact at least as close.
        let s = scenario("ideal", vec![("ir.distance_noise", super::super::f(0.0))]);
        let nets = networks(&s, 0, (&HEARD_DT, &HEARD_DT), 12.0, |_, _| {}).unwrap();
        let mut links = 0;
        for (heard, contacts) in nets.heard.iter().zip(&nets.contacts) {
            assert_eq!(heard.len(), 6);
            for (h, c) in heard.iter().zip(contacts) {
                for &(i, j, d) in h {
                    let found = c.iter().find(|e| (e.0, e.1) == (i, j));
                    assert!(found.is_some_and(|e| e.2 <= d), "{i}-{j} heard at {d}, contact {found:?}");
                    links += 1;
                }
            }
        }
        assert!(links > 1000, "{links} heard links");
    }

    #[test]
    fn every_pair_closer_than_r_for_a_whole_window_is_heard_when_every_message_arrives() {
        // success 1, no noise, r below the range: a pair within r for the
        // whole last delta_t loops (longer than the broadcast period) hears
        // each other's broadcasts at their true distance.
        let r = 7.0;
        let s =
            scenario("ideal", vec![("ir.distance_noise", super::super::f(0.0)), ("ir.success", super::super::f(1.0))]);
        assert!(s.kilobots().ir.range >= r && s.kilobots().loops(s.kilobots().ir.period) < 400);
        let window = s.kilobots().decision.window;
        let n = 35;
        // Largest distance per pair over each window's last 400 loops.
        let mut far = vec![0.0f64; n * n];
        let mut within = Vec::new();
        let nets = networks(&s, 0, (&[400], &[]), 12.0, |l, e| {
            let to_boundary = (window - l % window) % window;
            if l == 0 || to_boundary >= 400 {
                return;
            }
            let b = e.bodies();
            for i in 0..n {
                for j in i + 1..n {
                    let (p, q) = (b.position(e.slots()[i] as usize), b.position(e.slots()[j] as usize));
                    let d = (p[0] - q[0]).hypot(p[1] - q[1]);
                    far[i * n + j] = far[i * n + j].max(d);
                }
            }
            if to_boundary == 0 {
                if l / window > s.transient() {
                    let pairs: Vec<(u32, u32)> = (0..n)
                        .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
                        .filter(|&(i, j)| far[i * n + j] < r)
                        .map(|(i, j)| (i as u32, j as u32))
                        .collect();
                    within.push(pairs);
                }
                far.fill(0.0);
            }
        })
        .unwrap();
        assert_eq!(within.len(), nets.heard[0].len());
        let mut pairs = 0;
        for (w, h) in within.iter().zip(&nets.heard[0]) {
            for &(i, j) in w {
                assert!(h.iter().any(|e| (e.0, e.1) == (i, j) && e.2 < r), "{i}-{j} not heard");
                pairs += 1;
            }
        }
        assert!(pairs > 100, "{pairs} pairs within r");
    }
}
