//! `kilobee._kilobee`: the Rust side of the Python package. Each function
//! takes plain values (scenario text, numbers), runs kilobee's library
//! crates with the GIL released, and returns dicts of NumPy arrays (moved,
//! not copied, into Python) or JSON text that the pure-Python wrapper in
//! `kilobee/` turns into pandas or polars frames.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use numpy::{PyArray1, PyArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use kilobee_meanfield::{
    Dopri5, crossover as mf_crossover, integrate as mf_integrate, stability, stationary as mf_stationary,
};
use kilobee_model::{Dance, Model, Site};
use kilobee_run::record::{Replicate, Wants};
use kilobee_run::run::run_with;
use kilobee_run::{Level, Overrides, RunError, Scenario};

create_exception!(
    kilobee,
    ScenarioError,
    PyValueError,
    "A scenario that kilobee refuses: the same one-line message as the command line."
);

create_exception!(
    kilobee,
    ProgramError,
    PyRuntimeError,
    "A robot's C program crashed, called exit() or hung: the run did not finish. The same one-line message as the \
     command line (which exits with status 3)."
);

fn scenario_error(e: kilobee_run::ScenarioError) -> PyErr {
    ScenarioError::new_err(e.to_string())
}

fn run_error(e: RunError) -> PyErr {
    match e {
        RunError::Interrupted => PyKeyboardInterrupt::new_err("interrupted"),
        RunError::Placement(_) | RunError::Param(_) => ScenarioError::new_err(e.to_string()),
        RunError::ProgramCrashed { .. } => ProgramError::new_err(e.to_string()),
        e => PyRuntimeError::new_err(e.to_string()),
    }
}

/// Registers how this interpreter starts a program host (`python -c ...`
/// calling `_serve_program_host`): C programs then run in child processes,
/// so that their crashes raise ProgramError instead of ending the interpreter.
/// As the binary registers itself (`KILOBEE_PROGRAM_HOST=off` runs them
/// in-process, to debug a program).
#[pyfunction]
fn _set_program_host(executable: &str, args: Vec<String>) {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    kilobee::register_program_host(executable.into(), &args);
}

/// The `kilobee` command (`kilobee::cli_main`) with these arguments, the
/// program name first; returns its exit status. Messages go to the
/// process's stderr, as the binary's.
#[pyfunction]
fn _cli_main(py: Python<'_>, args: Vec<String>) -> u8 {
    py.detach(|| kilobee::cli_main(args))
}

/// The body of a program host (a child process the runs start): serves jobs
/// on its standard input and output; returns the exit status.
#[pyfunction]
fn _serve_program_host(py: Python<'_>) -> i32 {
    py.detach(kilobee_run::host::serve)
}

fn level(name: Option<&str>) -> PyResult<Option<Level>> {
    name.map(|n| {
        Level::parse(n).ok_or_else(|| {
            ScenarioError::new_err(format!("level `{n}`: allowed mean-field, well-mixed, quenched, kilobots"))
        })
    })
    .transpose()
}

fn parse(
    text: &str,
    file: &str,
    level_name: Option<&str>,
    seed: Option<u64>,
    replicates: Option<u64>,
) -> PyResult<Scenario> {
    let overrides = Overrides { level: level(level_name)?, seed, replicates };
    match toml::from_str::<toml::Table>(text) {
        Ok(mut table) if table.contains_key("sweep") => {
            table.remove("sweep");
            // Axes are checked as `kilobee sweep` checks them; the rest is point 0.
            kilobee_run::sweep::Sweep::from_toml(text, file, &overrides)
                .map_err(|e| ScenarioError::new_err(e.to_string()))?;
            Scenario::from_table(table, file, &overrides).map_err(scenario_error)
        }
        // The command line's own reading, messages and all.
        _ => Scenario::from_toml(text, file, &overrides).map_err(scenario_error),
    }
}

fn has_sweep(text: &str) -> bool {
    toml::from_str::<toml::Table>(text).is_ok_and(|t| t.contains_key("sweep"))
}

/// The scenario resolved (every default filled in), as TOML; raises
/// ScenarioError with the command line's message when it is refused.
#[pyfunction]
#[pyo3(signature = (text, file, level=None, seed=None, replicates=None))]
fn resolve(
    text: &str,
    file: &str,
    level: Option<&str>,
    seed: Option<u64>,
    replicates: Option<u64>,
) -> PyResult<String> {
    Ok(parse(text, file, level, seed, replicates)?.to_toml())
}

fn json_to_toml(v: serde_json::Value, path: &str) -> PyResult<toml::Value> {
    Ok(match v {
        serde_json::Value::Bool(b) => toml::Value::Boolean(b),
        serde_json::Value::Number(n) => match n.as_i64() {
            Some(i) => toml::Value::Integer(i),
            None => toml::Value::Float(n.as_f64().unwrap_or(f64::NAN)),
        },
        serde_json::Value::String(s) => toml::Value::String(s),
        serde_json::Value::Array(a) => {
            toml::Value::Array(a.into_iter().map(|x| json_to_toml(x, path)).collect::<PyResult<_>>()?)
        }
        serde_json::Value::Object(o) => toml::Value::Table(
            o.into_iter().map(|(k, x)| Ok((k, json_to_toml(x, path)?))).collect::<PyResult<toml::Table>>()?,
        ),
        serde_json::Value::Null => return Err(ScenarioError::new_err(format!("{path}: None has no TOML value"))),
    })
}

/// TOML text from a scenario as JSON (a dict on the Python side).
#[pyfunction]
fn dict_to_toml(json: &str) -> PyResult<String> {
    let v: serde_json::Value = serde_json::from_str(json).map_err(|e| ScenarioError::new_err(e.to_string()))?;
    match json_to_toml(v, "scenario")? {
        toml::Value::Table(t) => toml::to_string(&t).map_err(|e| ScenarioError::new_err(e.to_string())),
        _ => Err(ScenarioError::new_err("scenario: allowed a dict of sections")),
    }
}

/// `text` with each `(dotted.path, JSON value)` set, as in sweep axes.
#[pyfunction]
fn edit(text: &str, file: &str, edits: Vec<(String, String)>) -> PyResult<String> {
    let mut table: toml::Table =
        toml::from_str(text).map_err(|e| ScenarioError::new_err(format!("{file}: {}", e.message())))?;
    let mut values = Vec::with_capacity(edits.len());
    for (path, json) in edits {
        let v: serde_json::Value =
            serde_json::from_str(&json).map_err(|e| ScenarioError::new_err(format!("{path}: {e}")))?;
        let v = json_to_toml(v, &path)?;
        values.push((path, v));
    }
    // The path rules of sweep axes and the command line's --set.
    kilobee_run::scenario::set_paths(&mut table, &values).map_err(ScenarioError::new_err)?;
    toml::to_string(&table).map_err(|e| ScenarioError::new_err(e.to_string()))
}

/// Runs `f` on a worker thread with the GIL released, checking for Ctrl-C
/// every 50 ms; on an interrupt `stop` is raised and `f` is expected to end
/// at its next check.
fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    f: impl FnOnce(Arc<AtomicBool>) -> T + Send + 'static,
) -> PyResult<T> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let (tx, rx) = std::sync::mpsc::channel();
    // A Receiver is not Sync; the lock lets the detached closures borrow it.
    let rx = std::sync::Mutex::new(rx);
    let recv = |timeout: Option<Duration>| {
        let rx = rx.lock().unwrap_or_else(|e| e.into_inner());
        match timeout {
            Some(t) => rx.recv_timeout(t),
            None => rx.recv().map_err(|_| std::sync::mpsc::RecvTimeoutError::Disconnected),
        }
    };
    std::thread::spawn(move || {
        let _ = tx.send(f(flag));
    });
    loop {
        match py.detach(|| recv(Some(Duration::from_millis(50)))) {
            Ok(v) => return Ok(v),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    stop.store(true, Ordering::Relaxed);
                    // Replicates running in program hosts end now.
                    kilobee_run::host::interrupt();
                    // Wait for the run to notice, so no thread outlives the call.
                    let _ = py.detach(|| recv(None));
                    return Err(e);
                }
            }
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err("the run's thread ended without a result"));
            }
        }
    }
}

fn pool(threads: Option<usize>) -> PyResult<rayon::ThreadPool> {
    if threads == Some(0) {
        return Err(PyValueError::new_err("threads = 0: allowed an integer >= 1"));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// Columns of a run, as flat vectors.
#[derive(Default)]
struct Columns {
    ts_replicate: Vec<u64>,
    ts_step: Vec<u64>,
    ts_f: Vec<f64>,
    /// Robots per camera colour (runs without a model).
    ts_counts: Vec<u64>,
    det: [Vec<u64>; 4],
    det_sites: Vec<u64>,
    tr_replicate: Vec<u64>,
    tr_loop: Vec<u64>,
    tr_robot: Vec<u32>,
    tr_xyh: [Vec<f64>; 3],
    tr_led: Vec<&'static str>,
    /// Contact links: replicate, window, delta_t, i, j; then the distances.
    ct: [Vec<u64>; 5],
    ct_distance: Vec<f64>,
    /// Serial lines, then botinfo texts: replicate, loop, robot, text.
    text: [TextColumns; 2],
}

#[derive(Default)]
struct TextColumns {
    replicate: Vec<u64>,
    loop_index: Vec<u64>,
    robot: Vec<u32>,
    text: Vec<String>,
}

impl TextColumns {
    fn push(&mut self, replicate: u64, loop_index: u64, robot: u32, text: String) {
        self.replicate.push(replicate);
        self.loop_index.push(loop_index);
        self.robot.push(robot);
        self.text.push(text);
    }
}

/// The columns of `reps`; detections with their counts per site when
/// `per_site` (runs of the model: a camera run has no sites).
fn columns(reps: Vec<Replicate>, per_site: bool) -> Columns {
    let mut c = Columns::default();
    for rep in reps {
        for (t, f) in rep.series.iter().enumerate() {
            c.ts_replicate.push(rep.replicate);
            c.ts_step.push(t as u64);
            c.ts_f.extend_from_slice(f);
        }
        for (w, counts) in rep.counts.iter().enumerate() {
            c.ts_replicate.push(rep.replicate);
            c.ts_step.push(w as u64);
            c.ts_counts.extend_from_slice(counts);
        }
        for (robot, d) in &rep.detections {
            for (v, x) in c.det.iter_mut().zip([rep.replicate, d.window, *robot as u64, d.detected as u64]) {
                v.push(x);
            }
            if per_site {
                c.det_sites.extend(d.per_site.iter().map(|&s| s as u64));
            }
        }
        for p in &rep.trajectory {
            c.tr_replicate.push(rep.replicate);
            c.tr_loop.push(p.loop_index);
            c.tr_robot.push(p.robot);
            c.tr_xyh[0].push(p.x);
            c.tr_xyh[1].push(p.y);
            c.tr_xyh[2].push(p.heading);
            c.tr_led.push(p.led.name());
        }
        for l in &rep.contacts {
            for (v, x) in c.ct.iter_mut().zip([rep.replicate, l.window, l.delta_t, l.i as u64, l.j as u64]) {
                v.push(x);
            }
            c.ct_distance.push(l.distance);
        }
        for l in rep.serial {
            c.text[0].push(rep.replicate, l.loop_index, l.robot, l.line);
        }
        for b in rep.botinfo {
            c.text[1].push(rep.replicate, b.loop_index, b.robot, b.text);
        }
    }
    c
}

/// Runs a scenario: a dict with `summary` (JSON text, as summary.json),
/// `k` (the sites; `None` without a model, when `colours` names the camera
/// colours of `ts_counts`), and NumPy columns of the time series,
/// detections and trajectory.
#[pyfunction]
#[pyo3(signature = (text, file, replicates=None, seed=None, threads=None, trajectory=true))]
fn run<'py>(
    py: Python<'py>,
    text: &str,
    file: &str,
    replicates: Option<u64>,
    seed: Option<u64>,
    threads: Option<usize>,
    trajectory: bool,
) -> PyResult<Bound<'py, PyDict>> {
    if has_sweep(text) {
        return Err(ScenarioError::new_err(format!(
            "{file} has a [sweep] table: run it with kilobee.sweep(scenario, out=DIR)"
        )));
    }
    let scenario = kilobee_run::program::load(parse(text, file, None, seed, replicates)?).map_err(scenario_error)?;
    let pool = pool(threads)?;
    let made = scenario.recordings();
    let wants = Wants {
        detections: made.detections,
        trajectory: trajectory && made.trajectory,
        contacts: made.contacts,
        serial: made.serial,
        botinfo: trajectory && made.botinfo,
    };
    let sites = scenario.model().map(|m| m.k());
    let sc = scenario.clone();
    let result = interruptible(py, move |stop| {
        pool.install(|| {
            let mut reps = Vec::new();
            let summary = run_with(
                &sc,
                wants,
                |r| {
                    if stop.load(Ordering::Relaxed) { Err(RunError::Interrupted) } else { Ok(Replicate::new(r, &sc)) }
                },
                |_, mut rep, stats| {
                    rep.stats = stats.clone();
                    reps.push(rep);
                    Ok(())
                },
                &|| {},
            )?;
            let json = serde_json::to_string_pretty(&summary).unwrap_or_default();
            Ok::<_, RunError>((json, columns(reps, sites.is_some())))
        })
    })?;
    let (summary, c) = result.map_err(run_error)?;
    let d = PyDict::new(py);
    d.set_item("summary", summary)?;
    d.set_item("k", sites)?;
    d.set_item("level", scenario.level().name())?;
    // Loops per decision window: the Python side gives every loop its window.
    if scenario.level() == Level::Kilobots {
        d.set_item("window_loops", scenario.kilobots().decision.window)?;
    }
    let rows = c.ts_step.len();
    d.set_item("ts_replicate", PyArray1::from_vec(py, c.ts_replicate))?;
    d.set_item("ts_step", PyArray1::from_vec(py, c.ts_step))?;
    match sites {
        Some(k) => d.set_item("ts_f", PyArray1::from_vec(py, c.ts_f).reshape([rows, k + 1])?)?,
        None => {
            d.set_item("colours", scenario.state_names())?;
            d.set_item("ts_counts", PyArray1::from_vec(py, c.ts_counts).reshape([rows, scenario.states()])?)?;
        }
    }
    if made.detections {
        let n = c.det[0].len();
        let [rep, window, robot, detected] = c.det;
        d.set_item("det_replicate", PyArray1::from_vec(py, rep))?;
        d.set_item("det_window", PyArray1::from_vec(py, window))?;
        d.set_item("det_robot", PyArray1::from_vec(py, robot))?;
        d.set_item("det_detected", PyArray1::from_vec(py, detected))?;
        if let Some(k) = sites {
            d.set_item("det_sites", PyArray1::from_vec(py, c.det_sites).reshape([n, k])?)?;
        }
    }
    if wants.trajectory {
        let [x, y, h] = c.tr_xyh;
        d.set_item("tr_replicate", PyArray1::from_vec(py, c.tr_replicate))?;
        d.set_item("tr_loop", PyArray1::from_vec(py, c.tr_loop))?;
        d.set_item("tr_robot", PyArray1::from_vec(py, c.tr_robot))?;
        d.set_item("tr_x", PyArray1::from_vec(py, x))?;
        d.set_item("tr_y", PyArray1::from_vec(py, y))?;
        d.set_item("tr_heading", PyArray1::from_vec(py, h))?;
        d.set_item("tr_led", c.tr_led)?;
    }
    if wants.contacts {
        let [rep, window, delta_t, i, j] = c.ct;
        for (name, col) in
            [("ct_replicate", rep), ("ct_window", window), ("ct_delta_t", delta_t), ("ct_i", i), ("ct_j", j)]
        {
            d.set_item(name, PyArray1::from_vec(py, col))?;
        }
        d.set_item("ct_distance", PyArray1::from_vec(py, c.ct_distance))?;
    }
    let [serial, botinfo] = c.text;
    for (prefix, made, columns) in [("serial", wants.serial, serial), ("botinfo", wants.botinfo, botinfo)] {
        if made {
            d.set_item(format!("{prefix}_replicate"), PyArray1::from_vec(py, columns.replicate))?;
            d.set_item(format!("{prefix}_loop"), PyArray1::from_vec(py, columns.loop_index))?;
            d.set_item(format!("{prefix}_robot"), PyArray1::from_vec(py, columns.robot))?;
            d.set_item(format!("{prefix}_text"), columns.text)?;
        }
    }
    Ok(d)
}

/// The command line's one line for an error of the command's code (the
/// chain joined), raised as the exception the run functions raise.
fn command_error<'a>(chain: impl Iterator<Item = &'a (dyn std::error::Error + 'static)>) -> PyErr {
    let chain: Vec<_> = chain.collect();
    let mut msg: Vec<String> = Vec::new();
    for c in chain.iter().map(|c| c.to_string()) {
        if !msg.last().is_some_and(|m| m.ends_with(&c)) {
            msg.push(c);
        }
    }
    let msg = msg.join(": ");
    for e in &chain {
        if let Some(e) = e.downcast_ref::<RunError>() {
            return match e {
                RunError::Interrupted => PyKeyboardInterrupt::new_err("interrupted"),
                RunError::Placement(_) | RunError::Param(_) => ScenarioError::new_err(msg),
                RunError::ProgramCrashed { .. } => ProgramError::new_err(msg),
                _ => PyRuntimeError::new_err(msg),
            };
        }
        if e.is::<kilobee::BadInput>() || e.is::<kilobee_run::ScenarioError>() {
            return ScenarioError::new_err(msg);
        }
    }
    PyRuntimeError::new_err(msg)
}

/// Runs a scenario into the run directory `out` with the command's own code
/// (`kilobee run SCENARIO --out DIR`: the same files, the same bytes).
#[pyfunction]
#[pyo3(signature = (text, file, out, replicates=None, seed=None, threads=None))]
fn run_dir(
    py: Python<'_>,
    text: &str,
    file: &str,
    out: &str,
    replicates: Option<u64>,
    seed: Option<u64>,
    threads: Option<usize>,
) -> PyResult<()> {
    if has_sweep(text) {
        return Err(ScenarioError::new_err(format!(
            "{file} has a [sweep] table: run it with kilobee.sweep(scenario, out=DIR)"
        )));
    }
    let scenario = kilobee_run::program::load(parse(text, file, None, seed, replicates)?).map_err(scenario_error)?;
    let pool = pool(threads)?;
    let dir = std::path::PathBuf::from(out);
    let written = interruptible(py, move |_| pool.install(|| kilobee::write_run_dir(&scenario, &dir, &|| {})))?;
    written.map(drop).map_err(|e| command_error(e.chain()))
}

fn model(quality: Vec<f64>, discovery: Vec<f64>, lambda: f64) -> PyResult<Model> {
    if quality.len() != discovery.len() {
        return Err(PyValueError::new_err(format!(
            "discovery has {} values: allowed one per site ({}, as in quality)",
            discovery.len(),
            quality.len()
        )));
    }
    let sites = quality.iter().zip(&discovery).map(|(&q, &p)| Site::new(q, p)).collect();
    Model::new(sites, lambda, Dance::Geometric).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The physical, linearly stable stationary point of Galla's equations:
/// JSON with `f`, `consensus`, `stable`, `eigenvalues` (as the command line).
#[pyfunction]
fn stationary(quality: Vec<f64>, discovery: Vec<f64>, lambda_: f64) -> PyResult<(Vec<f64>, f64, bool, Vec<f64>)> {
    let m = model(quality, discovery, lambda_)?;
    let s = mf_stationary(&m);
    let eig = stability::eigenvalues(&m, &s.f);
    Ok((s.f, s.consensus, s.stable, eig))
}

/// The crossover lambda* (None when there is none) and the regime's name.
#[pyfunction]
fn crossover(quality: Vec<f64>, discovery: Vec<f64>) -> PyResult<(Option<f64>, String)> {
    let c = mf_crossover(&model(quality, discovery, 0.0)?);
    Ok((c.lambda_star(), c.regime().name().to_string()))
}

/// f_0..f_k at each time: a (times, k + 1) array.
#[pyfunction]
#[pyo3(signature = (quality, discovery, lambda_, initial, times, rtol=1e-10))]
fn integrate<'py>(
    py: Python<'py>,
    quality: Vec<f64>,
    discovery: Vec<f64>,
    lambda_: f64,
    initial: Vec<f64>,
    times: Vec<f64>,
    rtol: f64,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let m = model(quality, discovery, lambda_)?;
    if !(rtol > 0.0 && rtol < 1.0) {
        return Err(PyValueError::new_err(format!("rtol = {rtol}: allowed (0, 1)")));
    }
    let solver = Dopri5 { rtol, atol: rtol * 1e-2, ..Dopri5::default() };
    let k = m.k();
    let traj =
        py.detach(|| mf_integrate(&m, &initial, &times, &solver)).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let flat: Vec<f64> = traj.into_iter().flatten().collect();
    let rows = flat.len() / (k + 1);
    PyArray1::from_vec(py, flat).reshape([rows, k + 1])
}

/// Clusters of random proximity networks against r_int (quenched
/// configurations): JSON with the threshold and the table, as the command line.
#[pyfunction]
#[pyo3(signature = (n, radius, bot_diameter, configs, r_min, r_max, r_step, bootstrap, seed, threads=None))]
#[allow(clippy::too_many_arguments)]
fn percolation(
    py: Python<'_>,
    n: u64,
    radius: f64,
    bot_diameter: f64,
    configs: u64,
    r_min: f64,
    r_max: f64,
    r_step: f64,
    bootstrap: usize,
    seed: u64,
    threads: Option<usize>,
) -> PyResult<String> {
    let arena = kilobee_space::Arena::new(radius, bot_diameter).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let value_error = |e: kilobee_model::ParamError| PyValueError::new_err(e.to_string());
    let radii = kilobee_run::percolation::radii(r_min, r_max, r_step).map_err(value_error)?;
    kilobee_run::percolation::check_configs(configs).map_err(value_error)?;
    let pool = pool(threads)?;
    let source = kilobee_run::percolation::QuenchedSource { arena, n, seed };
    let p = interruptible(py, move |_| {
        pool.install(|| kilobee_run::percolation::run(&source, configs, &radii, bootstrap, seed))
    })?
    .map_err(|e| ScenarioError::new_err(e.to_string()))?;
    let threshold = kilobee_run::percolation::ThresholdJson::from(&p);
    let points: Vec<serde_json::Value> = p
        .points
        .iter()
        .map(|q| {
            serde_json::json!({
                "r_int": q.r_int, "eta": q.eta,
                "mean_size": q.mean_size.mean, "mean_size_se": q.mean_size.se,
                "largest_fraction": q.largest_fraction.mean, "largest_fraction_se": q.largest_fraction.se,
                "mean_degree": q.mean_degree.mean, "mean_degree_se": q.mean_degree.se,
            })
        })
        .collect();
    Ok(serde_json::json!({"threshold": threshold, "points": points}).to_string())
}

/// Runs (or resumes) a scenario's [sweep] into `out`; returns
/// `(points, replicates, done_before, ran, complete)`.
#[pyfunction]
#[pyo3(signature = (text, file, out, shard=None, threads=None))]
fn sweep(
    py: Python<'_>,
    text: &str,
    file: &str,
    out: &str,
    shard: Option<&str>,
    threads: Option<usize>,
) -> PyResult<(usize, u64, usize, usize, bool)> {
    use kilobee_run::sweep::{Shard, Sweep, SweepError, claim, save_copy};
    let input = |e: SweepError| match e {
        SweepError::Run(e @ (RunError::ProgramCrashed { .. } | RunError::Interrupted)) => run_error(e),
        e if e.is_input() => ScenarioError::new_err(e.to_string()),
        e => PyRuntimeError::new_err(e.to_string()),
    };
    let mut sw = Sweep::from_toml(text, file, &Overrides::default()).map_err(input)?;
    let shard = match shard {
        None => Shard::ALL,
        Some(s) => Shard::parse(s)
            .ok_or_else(|| PyValueError::new_err(format!("shard = {s}: allowed K/M with 1 <= K <= M")))?,
    };
    let dir = Path::new(out).to_path_buf();
    claim(&sw, &dir).map_err(input)?;
    sw.load_programs().map_err(input)?;
    save_copy(&dir, text).map_err(|e| PyRuntimeError::new_err(format!("writing {out}/sweep.toml: {e}")))?;
    let pool = pool(threads)?;
    let (points, replicates) = (sw.points.len(), sw.replicates);
    let p = interruptible(py, move |_| pool.install(|| kilobee_run::sweep::run(&sw, &dir, shard, &|| {})))?
        .map_err(input)?;
    Ok((points, replicates, p.done_before, p.ran, p.complete))
}

/// The analysis of a time series or LED counts (CSV text): JSON of
/// `kilobee analyse`, plus `histograms` (`f`, the bin centres, and `p`,
/// P(f_j) per state: the columns of histograms.csv).
#[pyfunction]
fn analyse(text: &str, file: &str, n: Option<u64>, transient: usize, best: usize, bins: usize) -> PyResult<String> {
    use kilobee_run::analyse::{Options, analyse_checked, check_n, read_series};
    let value_error = |e: kilobee_model::ParamError| PyValueError::new_err(e.to_string());
    let n = check_n(n).map_err(value_error)?;
    let options = Options::new(transient, best, bins).map_err(value_error)?;
    let series = read_series(text, file, n).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let a = analyse_checked(&series, &options).map_err(value_error)?;
    let mut v = serde_json::to_value(&a).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    // The bin centres and P(f_j) of histograms.csv, as numbers.
    let (centres, p) = &a.histograms;
    v["histograms"] = serde_json::json!({"f": centres, "p": p});
    Ok(v.to_string())
}

/// A `kilobee debug` session served from a thread of this process: the
/// session is built, driven and dropped on that thread (a swarm of C
/// programs stays on the thread that set it up).
#[pyclass(module = "kilobee._kilobee")]
struct DebugServer {
    url: String,
    port: u16,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<Result<(), String>>>,
}

/// A session's error as `kilobee debug` words it; bad input is ScenarioError.
fn debug_error(e: kilobee_debug::DebugError) -> PyErr {
    use kilobee_debug::DebugError;
    match e {
        DebugError::Param(_) | DebugError::Level { .. } | DebugError::ProgramNotLoaded => {
            ScenarioError::new_err(e.to_string())
        }
        // As kilobee.run words and classes it (a placement is bad input).
        DebugError::Run(r) => run_error(*r),
        e => PyRuntimeError::new_err(e.to_string()),
    }
}

/// Starts a debugging session of replicate `replicate` of a kilobots
/// scenario on 127.0.0.1:`port` (0: a free port), served by a new thread;
/// returns once the session is built and answering.
#[pyfunction]
#[pyo3(signature = (text, file, replicate=0, checkpoint_every=None, port=0))]
fn debug_start(
    py: Python<'_>,
    text: &str,
    file: &str,
    replicate: u64,
    checkpoint_every: Option<u64>,
    port: u16,
) -> PyResult<DebugServer> {
    use kilobee_debug::{DebugError, Server, Session};
    use kilobee_model::ParamError;
    if has_sweep(text) {
        return Err(ScenarioError::new_err(format!("{file} has a [sweep] table: debug one of its points")));
    }
    let scenario = parse(text, file, None, None, None)?;
    // Session::new's own checks, here so that bad input raises before any thread starts.
    if scenario.level() != Level::Kilobots {
        return Err(debug_error(DebugError::Level { level: scenario.level().name().to_string() }));
    }
    if replicate >= scenario.replicates() {
        let allowed = format!("0..={} (the scenario's replicates)", scenario.replicates() - 1);
        return Err(debug_error(ParamError::new("replicate", replicate, allowed).into()));
    }
    let every = checkpoint_every.unwrap_or(kilobee_debug::CHECKPOINT_EVERY);
    if every == 0 {
        return Err(debug_error(ParamError::new("checkpoint_every", 0, "1 or more loops").into()));
    }
    let scenario = kilobee_run::program::load(scenario).map_err(scenario_error)?;
    let server = Server::bind(port).map_err(|e| ScenarioError::new_err(e.to_string()))?;
    let (url, port) = (server.url(), server.port());
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let (ready, built) = std::sync::mpsc::channel();
    let thread = std::thread::spawn(move || {
        let mut session = match Session::new(&scenario, replicate, every) {
            Ok(s) => s,
            Err(e) => {
                let _ = ready.send(Err(e));
                return Ok(());
            }
        };
        let _ = ready.send(Ok(()));
        // The server (and its port) is dropped when this thread ends.
        server.serve(&mut session, &|| flag.load(Ordering::Relaxed)).map_err(|e| e.to_string())
    });
    let built = py.detach(move || built.recv());
    match built {
        Ok(Ok(())) => Ok(DebugServer { url, port, stop, thread: Some(thread) }),
        Ok(Err(e)) => {
            let _ = py.detach(|| thread.join());
            Err(debug_error(e))
        }
        Err(_) => Err(PyRuntimeError::new_err("the debug session's thread ended before the session was built")),
    }
}

impl DebugServer {
    fn end(&mut self) -> Result<(), String> {
        self.stop.store(true, Ordering::Relaxed);
        let Some(t) = self.thread.take() else { return Ok(()) };
        let served = t.join().unwrap_or_else(|_| Err("the debug session's thread panicked".into()));
        // tiny_http closes its listener on its own accept thread a moment after
        // the server is dropped: wait (at most 2 s) until the port refuses.
        let addr = std::net::SocketAddr::from(([127, 0, 0, 1], self.port));
        for _ in 0..40 {
            if std::net::TcpStream::connect_timeout(&addr, Duration::from_millis(100)).is_err() {
                break;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        served
    }
}

#[pymethods]
impl DebugServer {
    /// The page's address, token included.
    #[getter]
    fn url(&self) -> &str {
        &self.url
    }

    /// The port bound on 127.0.0.1.
    #[getter]
    fn port(&self) -> u16 {
        self.port
    }

    /// Whether the server still answers (the page's quit ends it too).
    #[getter]
    fn running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }

    /// Ends the server within 200 ms and waits for its thread and for the
    /// port to close: the port is free on return. Stopping a stopped session does nothing.
    fn stop(&mut self, py: Python<'_>) -> PyResult<()> {
        py.detach(|| self.end()).map_err(PyRuntimeError::new_err)
    }
}

impl Drop for DebugServer {
    fn drop(&mut self) {
        // A session dropped unstopped frees its thread and port too.
        let _ = self.end();
    }
}

/// The view page (`kilobee view DIR`) of the run directory `dir`, with the
/// robots, replicates and frames it holds.
#[pyfunction]
fn view_page(py: Python<'_>, dir: &str) -> PyResult<(String, u64, usize, usize)> {
    use kilobee_view::replay::ViewError;
    let dir = std::path::PathBuf::from(dir);
    let replay = py.detach(|| kilobee_view::replay::read(&dir)).map_err(|e| match e {
        ViewError::Input(_) | ViewError::Trajectory(_) | ViewError::Row { .. } => ScenarioError::new_err(e.to_string()),
        e => PyRuntimeError::new_err(e.to_string()),
    })?;
    let page = py.detach(|| kilobee_view::page::page(&replay));
    let frames = replay.replicates.iter().map(|r| r.loops.len()).sum();
    Ok((page, replay.facts.n, replay.replicates.len(), frames))
}

/// Raises ScenarioError, as `kilobee view` would for the run of this
/// scenario, when that run has nothing to view: a level without positions,
/// or no trajectory recorded.
#[pyfunction]
fn view_check(text: &str, file: &str) -> PyResult<()> {
    let scenario = parse(text, file, None, None, None)?;
    let facts = kilobee_view::replay::Facts::of(&scenario, file).map_err(|e| ScenarioError::new_err(e.to_string()))?;
    if facts.every == 0 {
        let unit = if facts.level == "kilobots" { "loops, e.g. the window" } else { "steps, e.g. 1" };
        return Err(ScenarioError::new_err(format!(
            "{file} has no trajectory: set `[record] trajectory_every` ({unit}) in the scenario and run it again"
        )));
    }
    Ok(())
}

#[pymodule]
fn _kilobee(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add("ProgramError", m.py().get_type::<ProgramError>())?;
    m.add_function(wrap_pyfunction!(_set_program_host, m)?)?;
    m.add_function(wrap_pyfunction!(_serve_program_host, m)?)?;
    m.add_function(wrap_pyfunction!(_cli_main, m)?)?;
    m.add_function(wrap_pyfunction!(run_dir, m)?)?;
    m.add("VERSION", kilobee_run::VERSION)?;
    m.add_function(wrap_pyfunction!(resolve, m)?)?;
    m.add_function(wrap_pyfunction!(dict_to_toml, m)?)?;
    m.add_function(wrap_pyfunction!(edit, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(stationary, m)?)?;
    m.add_function(wrap_pyfunction!(crossover, m)?)?;
    m.add_function(wrap_pyfunction!(integrate, m)?)?;
    m.add_function(wrap_pyfunction!(percolation, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(analyse, m)?)?;
    m.add_class::<DebugServer>()?;
    m.add_function(wrap_pyfunction!(debug_start, m)?)?;
    m.add_function(wrap_pyfunction!(view_page, m)?)?;
    m.add_function(wrap_pyfunction!(view_check, m)?)?;
    Ok(())
}
