//! A whole calibration: logs read, standard errors bootstrapped, set-ups
//! simulated with candidate parameters, the loss minimised, and the three
//! models compared (the ideal channel, the robot model at its starting
//! values, and fitted).

use std::cell::{Cell, RefCell};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use kilobee_random::stream;
use kilobee_run::program::Programs;

use crate::CalibrateError;
use crate::bootstrap::{self, RESAMPLES};
use crate::format::LogFormat;
use crate::logs::read_log;
use crate::loss::{self, Target};
use crate::optimiser::{Minimum, NelderMead, Transform};
use crate::quantities::{Observed, Quantity};
use crate::simulate::{Edit, Setup, Simulated};

/// The probe step of each coordinate for the residuals' slopes (the warm
/// start's and the first simplex's).
pub const PROBE: f64 = 0.05;

/// Levenberg–Marquardt steps of the warm start, at most.
pub const WARM: usize = 2;

/// How long a set-up is simulated when its logs have no clock (estimates
/// only): 120 s.
pub const SPAN_WITHOUT_CLOCK: f64 = 120.0;

/// One data set: the logs of one experiment and the set-up that simulates it.
#[derive(Debug, Clone)]
pub struct DataSpec {
    /// The log files.
    pub logs: Vec<PathBuf>,
    /// The set-up scenario.
    pub setup: PathBuf,
    /// The logs' format; `None`: the built-in format of the program the
    /// set-up runs (logs of kilobee's own calibration programs).
    pub format: Option<LogFormat>,
    /// Senders left out of each log (by position in `logs`; missing: none).
    pub leave_out: Vec<Vec<i64>>,
}

/// What to calibrate and how.
#[derive(Debug, Clone)]
pub struct Options {
    /// The data sets, fitted together.
    pub data: Vec<DataSpec>,
    /// Dotted scenario keys to fit; `None`: those the data identify
    /// ([`identified`]).
    pub fit: Option<Vec<String>>,
    /// Edits of every set-up before the fit (`--set`): parameters held at
    /// given values, the fit's start.
    pub edits: Vec<Edit>,
    /// Seed of every simulation (common random numbers: one seed for every
    /// evaluation) and of the bootstrap; `None`: the first set-up's seed.
    pub seed: Option<u64>,
    /// The optimiser's settings (its evaluation limit).
    pub optimiser: NelderMead,
    /// Bootstrap resamples.
    pub resamples: usize,
    /// Receivers logged for less than this are left out, s.
    pub min_seconds: f64,
}

impl Options {
    /// Options for `data` with the defaults: the identified parameters, 80
    /// evaluations, 200 resamples, receivers of 5 s or more.
    pub fn new(data: Vec<DataSpec>) -> Self {
        Options {
            data,
            fit: None,
            edits: Vec::new(),
            seed: None,
            optimiser: NelderMead::default(),
            resamples: RESAMPLES,
            min_seconds: 5.0,
        }
    }
}

/// Where a calibration is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Progress {
    /// Logs read and set-ups built: `evaluations` simulations of every data
    /// set to come at most (the fit's, then the ideal channel's).
    Started {
        /// Evaluations at most.
        evaluations: usize,
    },
    /// One evaluation done.
    Evaluated {
        /// Evaluations done.
        done: usize,
        /// Its loss.
        loss: f64,
        /// The best loss so far.
        best: f64,
    },
}

/// A fitted parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Fitted {
    /// Its dotted scenario key.
    pub key: String,
    /// Its value in the first set-up, where the fit started.
    pub start: f64,
    /// Its fitted value.
    pub value: f64,
}

/// A model's quantities of one data set and what figures need of it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Modelled {
    /// Every quantity.
    pub quantities: BTreeMap<Quantity, f64>,
    /// Per-pair rates without a set distance, sorted.
    pub rates: Vec<f64>,
    /// Distance estimates without a set distance, sorted.
    pub distances: Vec<f64>,
}

impl Modelled {
    fn measured(obs: &Observed) -> Self {
        Modelled { quantities: obs.quantities(), rates: obs.sorted_rates(), distances: obs.sorted_distances() }
    }

    fn simulated(sim: &Simulated, bytes: Option<f64>) -> Self {
        let obs = &sim.observed;
        Modelled { quantities: sim.quantities(bytes), rates: obs.sorted_rates(), distances: obs.sorted_distances() }
    }
}

/// One data set's result.
#[derive(Debug, Clone, PartialEq)]
pub struct DataResult {
    /// The set-up file.
    pub setup: String,
    /// The log files.
    pub logs: Vec<String>,
    /// The logs' format.
    pub format: String,
    /// Swarm time simulated, s.
    pub seconds: f64,
    /// What the logs hold.
    pub measured: Modelled,
    /// Bootstrap standard errors of the measured quantities.
    pub se: BTreeMap<Quantity, f64>,
    /// The set-up under the ideal channel (`ir.model = "ideal"`).
    pub ideal: Modelled,
    /// Under the robot model at the starting values. The models' loop
    /// durations are taken to the logged bytes a loop ([`Simulated::quantities`]).
    pub start: Modelled,
    /// Under the robot model with the fitted values.
    pub fitted: Modelled,
    /// What was left out of the logs, one line each.
    pub notes: Vec<String>,
}

/// A calibration's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The fitted parameters, in the order fitted.
    pub parameters: Vec<Fitted>,
    /// Every data set.
    pub data: Vec<DataResult>,
    /// The loss at the start and fitted.
    pub loss_start: f64,
    /// The loss at the fitted values.
    pub loss: f64,
    /// Evaluations made by the optimiser.
    pub evaluations: usize,
    /// Whether it converged before its evaluation limit.
    pub converged: bool,
    /// The seed used.
    pub seed: u64,
    /// Wall time, s.
    pub seconds: f64,
    /// The first set-up's `[ir]` and `[robot]` tables with the fitted
    /// values, complete, as TOML (`fitted.toml`).
    pub tables: String,
}

/// The best evaluation so far: its loss, coordinates and simulations.
type Best = (f64, Vec<f64>, Vec<Simulated>);

/// A data set ready to simulate.
struct Prepared {
    setup: Setup,
    spec_logs: Vec<String>,
    format: String,
    measured: Observed,
    se: BTreeMap<Quantity, f64>,
    targets: Vec<Target>,
    /// The logged bytes printed a loop, for the simulated loop durations.
    bytes: Option<f64>,
    seconds: f64,
    notes: Vec<String>,
}

/// The parameters a data set's quantities identify: `ir.peak`,
/// `ir.tx_spread`, `ir.rx_spread`, `ir.peak_spread` from per-pair rates
/// (their level, and their spread between pairs and between receivers, far
/// and close by); `ir.reach` and `ir.softness` from rates at two or more set
/// distances (the fall-off); `robot.serial_baud` from loop durations (the
/// printing a loop does); `ir.distance_bias`, `ir.calibration_spread`,
/// `ir.signal_noise`, `ir.falloff` from distance estimates (their level,
/// spread and compression).
pub fn identified(measured: &[BTreeMap<Quantity, f64>]) -> Vec<String> {
    let has = |f: &dyn Fn(&Quantity) -> bool| measured.iter().any(|m| m.keys().any(f));
    let mut keys: Vec<&str> = Vec::new();
    if has(&|q| *q == Quantity::RateMean) {
        keys.extend(["ir.peak", "ir.tx_spread", "ir.rx_spread", "ir.peak_spread"]);
    }
    if measured.iter().any(|m| m.keys().filter(|q| matches!(q, Quantity::RateAt(_))).count() >= 2) {
        if !keys.contains(&"ir.peak") {
            keys.push("ir.peak");
        }
        keys.extend(["ir.reach", "ir.softness"]);
    }
    if has(&|q| *q == Quantity::LoopMs) {
        keys.push("robot.serial_baud");
    }
    if has(&|q| matches!(q, Quantity::DistanceMedian | Quantity::MedianAt(_))) {
        keys.extend(["ir.distance_bias", "ir.calibration_spread", "ir.signal_noise", "ir.falloff"]);
    }
    keys.into_iter().map(String::from).collect()
}

/// The edits of `keys` at `values`.
fn edits(keys: &[String], values: &[f64]) -> Vec<Edit> {
    keys.iter().zip(values).map(|(k, &v)| (k.clone(), toml::Value::Float(v))).collect()
}

/// Calibrates: reads every data set's logs, fits the parameters, compares.
///
/// # Errors
///
/// [`CalibrateError`]: bad formats, logs, set-ups or keys (bad input), a
/// failed simulation.
pub fn calibrate(options: &Options, progress: &(dyn Fn(Progress) + Sync)) -> Result<Calibration, CalibrateError> {
    let clock = Instant::now();
    if options.data.is_empty() {
        return Err(CalibrateError::Input("no logs: allowed one or more LOG files with their --setup".into()));
    }
    let mut programs = Programs::new();
    let mut prepared = Vec::new();
    let mut seed = options.seed;
    for (d, spec) in options.data.iter().enumerate() {
        let setup = Setup::load(&spec.setup, &mut programs, &options.edits)?;
        let seed = *seed.get_or_insert(setup.scenario.seed());
        let format = spec.format.clone().unwrap_or_else(|| setup.format.clone());
        let logs = spec.logs.iter().map(|p| read_log(p, &format)).collect::<Result<Vec<_>, _>>()?;
        let measured = Observed::from_logs(&logs, &format, &spec.leave_out, options.min_seconds);
        let values = measured.quantities();
        let names: Vec<String> = spec.logs.iter().map(|p| p.display().to_string()).collect();
        if values.keys().all(|q| !q.in_loss()) {
            return Err(CalibrateError::Input(format!(
                "{}: no rate, loop duration or distance estimate to fit in format \"{}\" (receivers of {} s or more)",
                names.join(", "),
                format.name,
                options.min_seconds
            )));
        }
        let mut rng = stream::rng(seed, d as u64, stream::CALIBRATE);
        let se = bootstrap::standard_errors(&measured, options.resamples, &mut rng);
        let targets = loss::targets(&values, &se);
        let longest = measured.receivers.iter().map(|r| r.seconds).fold(0.0, f64::max);
        let seconds = if longest > 0.0 { longest } else { SPAN_WITHOUT_CLOCK };
        let notes = measured.notes.clone();
        let bytes = values.get(&Quantity::BytesPerLoop).copied();
        prepared.push(Prepared {
            setup,
            spec_logs: names,
            format: format.name,
            measured,
            se,
            targets,
            bytes,
            seconds,
            notes,
        });
    }
    let seed = seed.expect("a data set sets the seed");
    let keys = match &options.fit {
        Some(k) => k.clone(),
        None => identified(&prepared.iter().map(|p| p.measured.quantities()).collect::<Vec<_>>()),
    };
    let mut start = Vec::with_capacity(keys.len());
    for key in &keys {
        let mut value = None;
        for p in &prepared {
            let table = p.setup.scenario.to_table();
            match kilobee_run::scenario::value_at(&table, key)
                .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
            {
                Some(v) => {
                    value.get_or_insert(v);
                }
                None => {
                    return Err(CalibrateError::Input(format!(
                        "--fit {key}: not a number in set-up {}: allowed numeric scenario keys such as ir.peak, ir.rx_spread, robot.serial_baud",
                        p.setup.file
                    )));
                }
            }
        }
        start.push(value.expect("a data set"));
    }
    let transforms: Vec<Transform> = keys.iter().map(|k| Transform::of_key(k)).collect();
    let u0: Vec<f64> = transforms.iter().zip(&start).map(|(t, &x)| t.to_coordinate(x)).collect();
    // A coordinate the optimiser left where it started is the start value
    // itself (not its round trip through the transform).
    let to_values = |u: &[f64]| -> Vec<f64> {
        (0..u.len()).map(|k| if u[k] == u0[k] { start[k] } else { transforms[k].value(u[k]) }).collect()
    };
    let min_seconds = options.min_seconds;
    let simulate_all = |e: &[Edit]| -> Result<Vec<Simulated>, CalibrateError> {
        prepared.iter().map(|p| p.setup.simulate(e, p.seconds, seed, min_seconds)).collect()
    };
    let total_loss = |sims: &[Simulated]| -> f64 {
        prepared.iter().zip(sims).map(|(p, s)| loss::loss(&p.targets, &s.quantities(p.bytes))).sum()
    };
    progress(Progress::Started { evaluations: options.optimiser.max_evaluations + 1 });
    let done = Cell::new(0usize);
    // The first evaluation (the start) and the best so far, with their
    // simulations: the comparisons reuse them.
    let first: RefCell<Option<(f64, Vec<Simulated>)>> = RefCell::new(None);
    let best: RefCell<Option<Best>> = RefCell::new(None);
    // Each target's standardised residual (simulated - measured) / SE at `u`,
    // and the loss.
    let evaluate = |u: &[f64]| -> Result<(f64, Vec<f64>), CalibrateError> {
        let e = edits(&keys, &to_values(u));
        let (l, r, sims) = match simulate_all(&e) {
            Ok(sims) => {
                let r: Vec<f64> = prepared
                    .iter()
                    .zip(&sims)
                    .flat_map(|(p, s)| loss::residuals(&p.targets, &s.quantities(p.bytes)))
                    .collect();
                (total_loss(&sims), r, Some(sims))
            }
            // A value the scenario refuses: a point to avoid.
            Err(CalibrateError::Scenario(kilobee_run::ScenarioError::Param { .. })) => {
                (f64::INFINITY, Vec::new(), None)
            }
            Err(err) => return Err(err),
        };
        done.set(done.get() + 1);
        if std::env::var_os("KILOBEE_CALIBRATE_TRACE").is_some() {
            eprintln!("trace {} {l:.4} {:?}", done.get(), to_values(u));
        }
        if let Some(sims) = sims {
            let mut first = first.borrow_mut();
            if first.is_none() {
                *first = Some((l, sims.clone()));
            }
            let mut best = best.borrow_mut();
            if best.as_ref().is_none_or(|b| l < b.0) {
                *best = Some((l, u.to_vec(), sims));
            }
        }
        let b = best.borrow().as_ref().map_or(f64::INFINITY, |b| b.0);
        progress(Progress::Evaluated { done: done.get(), loss: l, best: b });
        Ok((l, r))
    };
    let optimiser = options.optimiser;
    let n = u0.len();
    let (l0, r0) = evaluate(&u0)?;
    // Warm start: up to WARM Levenberg–Marquardt steps, each from the
    // residuals' slopes J (forward differences of PROBE in each coordinate),
    // solving (J^T J + 0.1 diag(J^T J)) d = -J^T r with every |d_k| <= 1,
    // taken when it lowers the loss. The last slopes size the simplex: the
    // change of each coordinate that moves the residuals by one standard
    // error, 1 / |J_k|, times 4, within [0.005, optimiser.step].
    let mut steps = vec![optimiser.step; n];
    let (mut u, mut l, mut r) = (u0.clone(), l0, r0);
    for _ in 0..WARM {
        if !l.is_finite() || done.get() + n + 1 > optimiser.max_evaluations {
            break;
        }
        let mut jac = vec![vec![0.0; n]; r.len()];
        for k in 0..n {
            let mut v = u.clone();
            v[k] += PROBE;
            let (lk, rk) = evaluate(&v)?;
            if lk.is_finite() && rk.len() == r.len() {
                for (q, row) in jac.iter_mut().enumerate() {
                    row[k] = (rk[q] - r[q]) / PROBE;
                }
            }
        }
        for (k, step) in steps.iter_mut().enumerate() {
            let norm = jac.iter().map(|row| row[k].powi(2)).sum::<f64>().sqrt();
            *step = if norm > 0.0 { (4.0 / norm).clamp(0.005, optimiser.step) } else { optimiser.step };
        }
        let Some(d) = levenberg_marquardt_step(&jac, &r) else { break };
        let next: Vec<f64> = u.iter().zip(&d).map(|(a, b)| a + b).collect();
        let (ln, rn) = evaluate(&next)?;
        if ln < l {
            (u, l, r) = (next, ln, rn);
        } else {
            break;
        }
    }
    let from = best.borrow().as_ref().map_or_else(|| u0.clone(), |b| b.1.clone());
    let warmed = done.get();
    let rest = NelderMead { max_evaluations: optimiser.max_evaluations.saturating_sub(warmed), ..optimiser };
    let mut objective = |u: &[f64]| evaluate(u).map(|(l, _)| l);
    let minimum = if rest.max_evaluations > 0 {
        // Its first evaluation repeats the best point's (common random numbers: the same value).
        let m = rest.minimise_with_steps(&from, &steps, &mut objective)?;
        Minimum { evaluations: done.get(), ..m }
    } else {
        Minimum { x: from, value: l, evaluations: warmed, converged: false }
    };
    let (first, best) = (first.into_inner(), best.into_inner());
    let Some((loss_start_value, at_start)) = first else {
        return Err(CalibrateError::Input(format!(
            "the set-ups refuse the starting values of {}: allowed values in their ranges",
            keys.join(", ")
        )));
    };
    let (loss_fitted, best_u, fitted) = best.expect("the start was evaluated");
    let fitted_values: Vec<f64> = to_values(&best_u);
    // The ideal channel beside them.
    let ideal: Vec<Simulated> = prepared
        .iter()
        .map(|p| p.setup.simulate(&p.setup.ideal_edits(), p.seconds, seed, min_seconds))
        .collect::<Result<_, _>>()?;
    progress(Progress::Evaluated { done: minimum.evaluations + 1, loss: f64::NAN, best: loss_fitted });
    let tables = fitted_tables(&prepared[0].setup, &keys, &fitted_values)?;
    let data = prepared
        .into_iter()
        .zip(ideal.iter().zip(&at_start).zip(&fitted))
        .map(|(p, ((i, s), f))| DataResult {
            setup: p.setup.file.clone(),
            logs: p.spec_logs,
            format: p.format,
            seconds: p.seconds,
            measured: Modelled::measured(&p.measured),
            se: p.se,
            ideal: Modelled::simulated(i, p.bytes),
            start: Modelled::simulated(s, p.bytes),
            fitted: Modelled::simulated(f, p.bytes),
            notes: p.notes,
        })
        .collect();
    let parameters = keys
        .iter()
        .zip(start.iter().zip(&fitted_values))
        .map(|(k, (&s, &v))| Fitted { key: k.clone(), start: s, value: v })
        .collect();
    Ok(Calibration {
        parameters,
        data,
        loss_start: loss_start_value,
        loss: loss_fitted,
        evaluations: minimum.evaluations,
        converged: minimum.converged,
        seed,
        seconds: clock.elapsed().as_secs_f64(),
        tables,
    })
}

/// The `[ir]` and `[robot]` tables of `setup` with `fitted` applied, complete;
/// fitted keys outside them (a group's) as comments.
fn fitted_tables(setup: &Setup, keys: &[String], values: &[f64]) -> Result<String, CalibrateError> {
    let values: Vec<f64> = values.iter().map(|&v| significant(v, 4)).collect();
    let fitted = edits(keys, &values);
    let scenario = setup.scenario.edit(fitted.iter().map(|(k, v)| (k.as_str(), v.clone())))?;
    let table = scenario.to_table();
    let mut out = toml::Table::new();
    for name in ["ir", "robot"] {
        if let Some(t) = table.get(name) {
            out.insert(name.into(), t.clone());
        }
    }
    let mut text = String::from(
        "# Fitted by `kilobee calibrate`: the complete [ir] and [robot] tables, ready to paste\n\
         # into a scenario (fitted values to 4 significant digits).\n",
    );
    for (k, v) in keys.iter().zip(&values) {
        if !(k.starts_with("ir.") || k.starts_with("robot.")) {
            text.push_str(&format!("# also fitted: {k} = {v}\n"));
        }
    }
    text.push('\n');
    text.push_str(&toml::to_string(&out).map_err(|e| CalibrateError::Io(e.to_string()))?);
    Ok(text)
}

/// `x` rounded to `digits` significant digits.
pub fn significant(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(digits - 1 - x.abs().log10().floor() as i32);
    let r = (x * scale).round() / scale;
    // Through text, so that 0.7234 is written 0.7234, not 0.7234000000000001.
    format!("{r:.12e}").parse().unwrap_or(r)
}

/// The damped Gauss–Newton step `d` of residuals `r` with slopes `jac`
/// (rows: residuals, columns: coordinates): `(J^T J + 0.1 diag(J^T J)) d =
/// -J^T r`, scaled so that no coordinate moves by more than 1. `None` when
/// the system is singular.
fn levenberg_marquardt_step(jac: &[Vec<f64>], r: &[f64]) -> Option<Vec<f64>> {
    let n = jac.first().map_or(0, Vec::len);
    let mut a = vec![vec![0.0; n + 1]; n];
    for (row, &ri) in jac.iter().zip(r) {
        for i in 0..n {
            for j in 0..n {
                a[i][j] += row[i] * row[j];
            }
            a[i][n] -= row[i] * ri;
        }
    }
    for (i, row) in a.iter_mut().enumerate() {
        row[i] *= 1.1;
        if row[i] <= 0.0 {
            return None;
        }
    }
    // Gaussian elimination with partial pivoting.
    for c in 0..n {
        let p = (c..n).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))?;
        if a[p][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, p);
        let pivot = a[c].clone();
        for row in a.iter_mut().skip(c + 1) {
            let f = row[c] / pivot[c];
            for (x, &y) in row.iter_mut().zip(&pivot).skip(c) {
                *x -= f * y;
            }
        }
    }
    let mut d = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|j| a[i][j] * d[j]).sum();
        d[i] = (a[i][n] - s) / a[i][i];
    }
    let largest = d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if !largest.is_finite() {
        return None;
    }
    if largest > 1.0 {
        d.iter_mut().for_each(|x| *x /= largest);
    }
    Some(d)
}
