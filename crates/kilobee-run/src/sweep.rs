//! Sweeps: one scenario file with a `[sweep]` table of axes over any
//! parameter, keyed by its dotted path, run as point x replicate tasks.
//!
//! ```toml
//! [sweep]
//! "model.lambda" = [0.0, 0.3, 0.6, 0.9]
//! "swarm.n" = { from = 5, to = 35, step = 5 }
//! "model.sites.0.discovery" = [0.2, 0.3]
//! "level" = ["well-mixed", "quenched"]
//! ```
//!
//! Points are the Cartesian product of the axes, the first axis outermost.
//! Point p runs with seed `stream::point_seed(seed, p)` and its replicates
//! 0..R, so a task's result depends only on (seed, point, replicate): not on
//! the order tasks run in, the thread count or the sharding. Each finished task
//! is written atomically to `DIR/tasks/`, so a killed sweep resumes where it
//! stopped, and shards run in separate directories merge into exactly the
//! unsharded output. The tables are written as CSV and Parquet.
//!
//! A directory holds one sweep only: `DIR/sweep.json` records the resolved
//! sweep (its axes, its first point's resolved scenario, the kilobee version)
//! and its fingerprint, and every task file carries the fingerprint too. A
//! rerun or merge into a directory of another scenario is refused with the
//! first field that differs, before anything is written.

use std::collections::BTreeMap;
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use kilobee_model::stats::{Moments, StationaryStats};
use kilobee_random::stream;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::fingerprint::{canonical, first_difference, sha256_hex};
use crate::output::AtomicFile;
use crate::run::{RunError, replicate_stats};
use crate::scenario::{Overrides, Scenario, ScenarioError, line_column};
use crate::table::{Column, Table};

/// Most points a sweep may have.
pub const MAX_POINTS: usize = 1_000_000;

/// Why a sweep could not run.
#[derive(Debug, Error)]
pub enum SweepError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("{file}: sweep axis \"{path}\": {message}")]
    Axis { file: String, path: String, message: String },
    #[error("sweep point {point} ({values}): {error}")]
    Point { point: usize, values: String, error: Box<ScenarioError> },
    #[error(transparent)]
    Run(#[from] RunError),
    #[error("{0}")]
    Io(#[from] io::Error),
    #[error("{0}")]
    Merge(String),
    /// A directory holds results of another scenario (or of an unknown one).
    #[error(
        "{dir}: holds results of another scenario ({difference}); nothing was changed: use another output directory or remove this one"
    )]
    Stale { dir: String, difference: String },
}

impl SweepError {
    /// Whether the user can fix it in the input (exit code 2).
    pub fn is_input(&self) -> bool {
        !matches!(self, SweepError::Io(_) | SweepError::Run(RunError::Io(_)))
    }
}

/// One axis: a dotted path and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub path: String,
    pub values: Vec<toml::Value>,
}

/// A point of the sweep: its values (one per axis) and resolved scenario.
#[derive(Debug, Clone)]
pub struct Point {
    pub values: Vec<toml::Value>,
    pub scenario: Scenario,
}

/// A parsed sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub axes: Vec<Axis>,
    pub points: Vec<Point>,
    /// The sweep's own seed (points derive theirs from it).
    pub seed: u64,
    pub replicates: u64,
    /// Sites of every point (all points must have the same number).
    pub k: usize,
    manifest: Manifest,
}

/// Version of the task file and manifest layout; part of the fingerprint.
const FORMAT: u32 = 1;

/// `DIR/sweep.json`: what the directory's results were made from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Manifest {
    format: u32,
    kilobee_version: String,
    fingerprint: String,
    points: usize,
    /// Each axis as its path and its values in TOML notation.
    axes: Vec<(String, Vec<String>)>,
    /// The resolved scenario of point 0 (every other point differs from it
    /// only in the axes).
    point_0: String,
}

impl Manifest {
    /// Made before the points get their derived seeds: point 0 then carries
    /// the file's seed, which TOML can hold (a derived one may exceed i64).
    fn new(axes: &[Axis], points: &[Point]) -> Self {
        let axes: Vec<(String, Vec<String>)> =
            axes.iter().map(|a| (a.path.clone(), a.values.iter().map(|v| v.to_string()).collect())).collect();
        let point_0 = points[0].scenario.to_toml();
        let mut text = format!("kilobee sweep format {FORMAT}\nkilobee {}\npoints {}\n", crate::VERSION, points.len());
        for (path, values) in &axes {
            text.push_str(&format!("axis {path} = [{}]\n", values.join(", ")));
        }
        text.push_str(&canonical(&points[0].scenario));
        // Positions files are read per point: their contents count too.
        let mut seen = std::collections::BTreeSet::new();
        for p in points {
            if let Some(pos) = &p.scenario.positions
                && seen.insert(pos.path.clone())
            {
                text.push_str(&canonical(&p.scenario));
            }
        }
        Manifest {
            format: FORMAT,
            kilobee_version: crate::VERSION.to_string(),
            fingerprint: sha256_hex(&text),
            points: points.len(),
            axes,
            point_0,
        }
    }

    /// What differs between the manifest found (`self`) and `now`.
    fn difference(&self, now: &Manifest) -> String {
        if self.format != now.format || self.kilobee_version != now.kilobee_version {
            return format!(
                "written by kilobee {} (sweep format {}), this is kilobee {} (format {})",
                self.kilobee_version, self.format, now.kilobee_version, now.format
            );
        }
        for i in 0..self.axes.len().max(now.axes.len()) {
            let show = |a: Option<&(String, Vec<String>)>| {
                a.map_or("no axis".to_string(), |(p, v)| format!("\"{p}\" = [{}]", v.join(", ")))
            };
            let (old, new) = (self.axes.get(i), now.axes.get(i));
            if old != new {
                return format!("sweep axis {}: {} there, {} now", i + 1, show(old), show(new));
            }
        }
        match first_difference(&self.point_0, &now.point_0) {
            Some((field, old, new)) => format!("{field} = {old} there, {new} now"),
            None => "the contents of a positions file differ".to_string(),
        }
    }
}

/// The manifest of `dir`: `Ok(None)` when the directory has no sweep output yet.
fn read_manifest(dir: &Path) -> Result<Option<Manifest>, SweepError> {
    let stale = |difference: String| SweepError::Stale { dir: dir.display().to_string(), difference };
    let path = dir.join("sweep.json");
    if !path.exists() {
        let has_tasks = fs::read_dir(dir.join("tasks")).is_ok_and(|mut d| d.next().is_some());
        if has_tasks || dir.join("points.csv").exists() {
            return Err(stale("sweep output without sweep.json, from an older kilobee or another program".into()));
        }
        return Ok(None);
    }
    let text = fs::read_to_string(&path)?;
    serde_json::from_str(&text).map(Some).map_err(|e| stale(format!("sweep.json unreadable: {e}")))
}

/// Writes the scenario file's text as `DIR/sweep.toml`, headed by the
/// kilobee version, for the record (after [`claim`]).
///
/// # Errors
///
/// When the directory or the file cannot be written.
pub fn save_copy(dir: &Path, text: &str) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut f = crate::output::AtomicFile::create(dir.join("sweep.toml"))?;
    use std::io::Write;
    writeln!(f.writer(), "# kilobee {}\n{text}", crate::VERSION)?;
    f.commit()
}

/// Checks that `dir` is new or holds this sweep, and records the sweep there
/// (`DIR/sweep.json`); [`run`] and [`merge`] call it first.
///
/// # Errors
///
/// [`SweepError::Stale`], writing nothing, when `dir` holds another sweep's
/// output; [`SweepError::Io`] when the directory cannot be written.
pub fn claim(sweep: &Sweep, dir: &Path) -> Result<(), SweepError> {
    match read_manifest(dir)? {
        Some(found) if found.fingerprint == sweep.manifest.fingerprint => {
            // Half-written task files of a killed run.
            for e in fs::read_dir(dir.join("tasks"))?.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if name.starts_with('.') && name.ends_with(".tmp") {
                    fs::remove_file(e.path())?;
                }
            }
            Ok(())
        }
        Some(found) => {
            Err(SweepError::Stale { dir: dir.display().to_string(), difference: found.difference(&sweep.manifest) })
        }
        None => {
            fs::create_dir_all(dir.join("tasks"))?;
            let mut f = AtomicFile::create(dir.join("sweep.json"))?;
            serde_json::to_writer_pretty(f.writer(), &sweep.manifest).map_err(io::Error::other)?;
            f.writer().write_all(b"\n")?;
            f.commit()?;
            Ok(())
        }
    }
}

/// Checks, writing nothing, that a shard directory holds this sweep.
fn check_shard(sweep: &Sweep, dir: &Path) -> Result<(), SweepError> {
    let stale = |difference: String| SweepError::Stale { dir: dir.display().to_string(), difference };
    match read_manifest(dir)? {
        Some(found) if found.fingerprint == sweep.manifest.fingerprint => Ok(()),
        Some(found) => Err(stale(found.difference(&sweep.manifest))),
        None => Err(stale("no sweep.json: not the output of `kilobee sweep`".into())),
    }
}

fn show(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn axis_values(file: &str, path: &str, spec: &toml::Value) -> Result<Vec<toml::Value>, SweepError> {
    let err = |message: String| SweepError::Axis { file: file.to_string(), path: path.to_string(), message };
    match spec {
        toml::Value::Array(values) if !values.is_empty() => Ok(values.clone()),
        toml::Value::Array(_) => Err(err("allowed a non-empty list of values".into())),
        toml::Value::Table(t) => {
            for key in t.keys() {
                if !["from", "to", "step"].contains(&key.as_str()) {
                    return Err(err(format!("unknown key `{key}` in a range: allowed from, to, step")));
                }
            }
            let get = |k: &str| t.get(k).ok_or_else(|| err(format!("a range needs `{k}`")));
            let (from, to, step) = (get("from")?, get("to")?, get("step")?);
            if let (Some(a), Some(b), Some(s)) = (from.as_integer(), to.as_integer(), step.as_integer()) {
                if s <= 0 || b < a {
                    return Err(err(format!("from = {a}, to = {b}, step = {s}: allowed step > 0 and from <= to")));
                }
                let n = ((b - a) / s + 1) as usize;
                if n > MAX_POINTS {
                    return Err(err(format!("{n} values: allowed at most {MAX_POINTS}")));
                }
                return Ok((0..n as i64).map(|i| toml::Value::Integer(a + i * s)).collect());
            }
            let num = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
            let (Some(a), Some(b), Some(s)) = (num(from), num(to), num(step)) else {
                return Err(err("from, to and step must be numbers".into()));
            };
            if !(s > 0.0 && b >= a && a.is_finite() && b.is_finite()) {
                return Err(err(format!("from = {a}, to = {b}, step = {s}: allowed step > 0 and from <= to")));
            }
            let n = ((b - a) / s + 1e-9).floor() as usize + 1;
            if n > MAX_POINTS {
                return Err(err(format!("{n} values: allowed at most {MAX_POINTS}")));
            }
            Ok((0..n).map(|i| toml::Value::Float(a + i as f64 * s)).collect())
        }
        _ => Err(err("allowed a list of values or { from, to, step }".into())),
    }
}

/// Sets the value at a dotted path (`model.sites.0.discovery`) in `table`,
/// creating missing tables.
pub fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = path.split('.').collect();
    let (first, rest) = parts.split_first().ok_or("an empty path")?;
    if rest.is_empty() {
        table.insert(first.to_string(), value);
        return Ok(());
    }
    let mut cur = table.entry(first.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
    for (i, part) in rest.iter().enumerate() {
        let last = i + 1 == rest.len();
        let next: &mut toml::Value = match cur {
            toml::Value::Table(t) => {
                if last {
                    t.insert(part.to_string(), value);
                    return Ok(());
                }
                t.entry(part.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()))
            }
            toml::Value::Array(a) => {
                let idx: usize = part.parse().map_err(|_| format!("`{part}` indexes a list: allowed a number"))?;
                let len = a.len();
                let slot = a.get_mut(idx).ok_or_else(|| format!("index {idx} of a list of {len}"))?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            _ => return Err(format!("`{part}` is inside a value, not a table or list")),
        };
        cur = next;
    }
    Ok(())
}

impl Sweep {
    /// Parses a scenario with a `[sweep]` table (none gives a single point).
    ///
    /// # Errors
    ///
    /// Malformed TOML (with line), bad axes, or an invalid point (naming it and
    /// its values).
    pub fn from_toml(text: &str, file: &str, overrides: &Overrides) -> Result<Self, SweepError> {
        let mut base: toml::Table = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map_or((1, 1), |s| line_column(text, s.start));
            ScenarioError::Syntax { file: file.to_string(), line, column, message: e.message().trim().to_string() }
        })?;
        let mut axes = Vec::new();
        match base.remove("sweep") {
            None => {}
            Some(toml::Value::Table(t)) => {
                for (path, spec) in t {
                    let values = axis_values(file, &path, &spec)?;
                    axes.push(Axis { path, values });
                }
            }
            Some(_) => {
                return Err(SweepError::Axis {
                    file: file.into(),
                    path: "sweep".into(),
                    message: "allowed a table".into(),
                });
            }
        }
        // Axes keep the file's key order (toml's `preserve_order`).
        let total = axes.iter().try_fold(1usize, |acc, a| acc.checked_mul(a.values.len()));
        if total.is_none_or(|t| t > MAX_POINTS) {
            return Err(SweepError::Axis {
                file: file.into(),
                path: "sweep".into(),
                message: format!("allowed at most {MAX_POINTS} points"),
            });
        }
        let total = total.unwrap_or(0);
        let mut points = Vec::with_capacity(total);
        for p in 0..total {
            let mut rem = p;
            let mut values = vec![toml::Value::Boolean(false); axes.len()];
            for (a, axis) in axes.iter().enumerate().rev() {
                values[a] = axis.values[rem % axis.values.len()].clone();
                rem /= axis.values.len();
            }
            let mut table = base.clone();
            let shown = || {
                axes.iter()
                    .zip(&values)
                    .map(|(a, v)| format!("{} = {}", a.path, show(v)))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            for (axis, v) in axes.iter().zip(&values) {
                set_path(&mut table, &axis.path, v.clone()).map_err(|m| SweepError::Axis {
                    file: file.into(),
                    path: axis.path.clone(),
                    message: m,
                })?;
            }
            let scenario = Scenario::from_table(table, file, overrides).map_err(|error| SweepError::Point {
                point: p,
                values: shown(),
                error: Box::new(error),
            })?;
            points.push(Point { values, scenario });
        }
        let first = &points[0].scenario;
        let (seed, replicates, k) = (first.seed, first.replicates, first.model.k());
        if let Some(p) = points.iter().position(|p| p.scenario.model.k() != k) {
            return Err(SweepError::Merge(format!(
                "sweep point {p} has {} sites, point 0 has {k}: allowed the same number",
                points[p].scenario.model.k()
            )));
        }
        let manifest = Manifest::new(&axes, &points);
        for (i, p) in points.iter_mut().enumerate() {
            p.scenario.seed = stream::point_seed(seed, i as u64);
        }
        Ok(Sweep { axes, points, seed, replicates, k, manifest })
    }

    /// The fingerprint every output of this sweep carries.
    pub fn fingerprint(&self) -> &str {
        &self.manifest.fingerprint
    }

    /// Tasks in order: point-major, then replicate.
    pub fn tasks(&self) -> Vec<(usize, u64)> {
        (0..self.points.len())
            .flat_map(|p| (0..self.points[p].scenario.effective_replicates()).map(move |r| (p, r)))
            .collect()
    }
}

/// The result of one task, as stored in `DIR/tasks/`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskResult {
    /// The sweep's fingerprint ([`Sweep::fingerprint`]).
    pub fingerprint: String,
    pub point: usize,
    pub replicate: u64,
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
    pub consensus_mean: f64,
    pub consensus_std: f64,
    /// Frequencies in the order of `kilobee_model::Outcome::all(k)`.
    pub outcomes: Vec<f64>,
    pub samples: u64,
}

impl TaskResult {
    fn new(fingerprint: &str, point: usize, replicate: u64, s: &StationaryStats) -> Self {
        TaskResult {
            fingerprint: fingerprint.to_string(),
            point,
            replicate,
            mean: s.mean(),
            std: s.std(),
            consensus_mean: s.consensus.mean,
            consensus_std: s.consensus.std(),
            outcomes: s.outcome_frequencies().into_iter().map(|(_, f)| f).collect(),
            samples: s.samples(),
        }
    }
}

fn task_path(dir: &Path, point: usize, replicate: u64) -> PathBuf {
    dir.join("tasks").join(format!("p{point}-r{replicate}.json"))
}

/// A shard `K/M`: tasks whose index `t` has `t % M == K - 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Parses `K/M` with 1 <= K <= M.
    pub fn parse(s: &str) -> Option<Shard> {
        let (k, m) = s.split_once('/')?;
        let (k, m) = (k.trim().parse().ok()?, m.trim().parse().ok()?);
        (1 <= k && k <= m).then_some(Shard { index: k, count: m })
    }
}

/// What a call to [`run`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    pub done_before: usize,
    pub ran: usize,
    /// Whether every task of the sweep is now in the directory (then the
    /// tables were written).
    pub complete: bool,
}

/// Runs the shard's tasks not yet in `dir/tasks`, in parallel, persisting each
/// atomically; when every task of the sweep is present, writes the tables.
///
/// # Errors
///
/// [`SweepError::Stale`] (before anything is written) when `dir` holds
/// another sweep's output; otherwise when a task fails or files cannot be
/// written.
pub fn run(sweep: &Sweep, dir: &Path, shard: Shard, progress: &(dyn Fn() + Sync)) -> Result<Progress, SweepError> {
    claim(sweep, dir)?;
    let mine: Vec<(usize, u64)> = sweep
        .tasks()
        .into_iter()
        .enumerate()
        .filter(|(t, _)| t % shard.count == shard.index - 1)
        .map(|(_, pr)| pr)
        .collect();
    let todo: Vec<(usize, u64)> = mine.iter().copied().filter(|&(p, r)| !task_path(dir, p, r).exists()).collect();
    let done_before = mine.len() - todo.len();
    todo.par_iter().try_for_each(|&(p, r)| -> Result<(), SweepError> {
        let stats = replicate_stats(&sweep.points[p].scenario, r)?;
        let result = TaskResult::new(sweep.fingerprint(), p, r, &stats);
        let mut f = AtomicFile::create(task_path(dir, p, r))?;
        serde_json::to_writer(f.writer(), &result).map_err(io::Error::other)?;
        f.commit()?;
        progress();
        Ok(())
    })?;
    let complete = sweep.tasks().iter().all(|&(p, r)| task_path(dir, p, r).exists());
    if complete {
        write_tables(sweep, dir)?;
    }
    Ok(Progress { done_before, ran: todo.len(), complete })
}

/// Copies the task files of shard directories into `dir` and writes the tables.
///
/// # Errors
///
/// [`SweepError::Stale`] (before anything is written) when a shard or `dir`
/// holds another sweep's output; otherwise when a task is missing from every
/// directory, or files cannot be read or written.
pub fn merge(sweep: &Sweep, dir: &Path, shards: &[PathBuf]) -> Result<(), SweepError> {
    for s in shards {
        check_shard(sweep, s)?;
    }
    claim(sweep, dir)?;
    for (p, r) in sweep.tasks() {
        let target = task_path(dir, p, r);
        if target.exists() {
            continue;
        }
        let shard = shards.iter().find(|s| task_path(s, p, r).exists()).ok_or_else(|| {
            SweepError::Merge(format!(
                "task point {p} replicate {r} is in none of the shard directories: run the missing shard first"
            ))
        })?;
        read_task(sweep, shard, p, r)?;
        let source = task_path(shard, p, r);
        let mut f = AtomicFile::create(&target)?;
        f.writer().write_all(&fs::read(&source)?)?;
        f.commit()?;
    }
    write_tables(sweep, dir)
}

fn read_task(sweep: &Sweep, dir: &Path, p: usize, r: u64) -> Result<TaskResult, SweepError> {
    let path = task_path(dir, p, r);
    let text = fs::read_to_string(&path)?;
    let task: TaskResult =
        serde_json::from_str(&text).map_err(|e| SweepError::Merge(format!("{}: {e}", path.display())))?;
    if task.fingerprint != sweep.fingerprint() || (task.point, task.replicate) != (p, r) {
        return Err(SweepError::Stale {
            dir: dir.display().to_string(),
            difference: format!("{} is a task of another sweep", path.display()),
        });
    }
    Ok(task)
}

fn outcome_names(k: usize) -> Vec<String> {
    kilobee_model::Outcome::all(k).iter().map(|o| o.to_string()).collect()
}

/// The swept values of `rows` (point indices) for one axis, typed: integers,
/// numbers, or text.
fn axis_column(sweep: &Sweep, axis: usize, rows: &[usize]) -> Column {
    let vals: Vec<&toml::Value> = rows.iter().map(|&p| &sweep.points[p].values[axis]).collect();
    if vals.iter().all(|v| v.is_integer()) {
        Column::Int(vals.iter().map(|v| v.as_integer().unwrap_or(0)).collect())
    } else if vals.iter().all(|v| v.is_integer() || v.is_float()) {
        Column::Float(vals.iter().map(|v| v.as_float().unwrap_or_else(|| v.as_integer().unwrap_or(0) as f64)).collect())
    } else {
        Column::Text(vals.iter().map(|v| show(v)).collect())
    }
}

fn write_table(dir: &Path, name: &str, table: &Table) -> Result<(), SweepError> {
    let mut csv = AtomicFile::create(dir.join(format!("{name}.csv")))?;
    csv.writer().write_all(table.to_csv().as_bytes())?;
    let mut pq = AtomicFile::create(dir.join(format!("{name}.parquet")))?;
    table.write_parquet(pq.writer()).map_err(|e| io::Error::other(e.to_string()))?;
    csv.commit()?;
    pq.commit()?;
    Ok(())
}

/// Writes `results` (one row per point and replicate) and `points` (one row
/// per point: mean, std and sem over replicates), each as CSV and Parquet.
fn write_tables(sweep: &Sweep, dir: &Path) -> Result<(), SweepError> {
    let k = sweep.k;
    let outcomes = outcome_names(k);
    let mut results: Vec<TaskResult> = Vec::new();
    for (p, r) in sweep.tasks() {
        results.push(read_task(sweep, dir, p, r)?);
    }
    // results
    let rows: Vec<usize> = results.iter().map(|t| t.point).collect();
    let mut t = Table::default();
    t.push("point", Column::Int(rows.iter().map(|&p| p as i64).collect()));
    t.push("replicate", Column::Int(results.iter().map(|r| r.replicate as i64).collect()));
    for (a, axis) in sweep.axes.iter().enumerate() {
        t.push(axis.path.clone(), axis_column(sweep, a, &rows));
    }
    let float = |f: &dyn Fn(&TaskResult) -> f64| Column::Float(results.iter().map(f).collect());
    for j in 0..=k {
        t.push(format!("f_{j}_mean"), float(&|r| r.mean[j]));
    }
    for j in 0..=k {
        t.push(format!("f_{j}_std"), float(&|r| r.std[j]));
    }
    t.push("consensus_mean", float(&|r| r.consensus_mean));
    t.push("consensus_std", float(&|r| r.consensus_std));
    for (o, name) in outcomes.iter().enumerate() {
        t.push(name.clone(), float(&|r| r.outcomes[o]));
    }
    write_table(dir, "results", &t)?;

    // points
    let mut by_point: BTreeMap<usize, Vec<&TaskResult>> = BTreeMap::new();
    for r in &results {
        by_point.entry(r.point).or_default().push(r);
    }
    let points: Vec<usize> = by_point.keys().copied().collect();
    let mut t = Table::default();
    t.push("point", Column::Int(points.iter().map(|&p| p as i64).collect()));
    for (a, axis) in sweep.axes.iter().enumerate() {
        t.push(axis.path.clone(), axis_column(sweep, a, &points));
    }
    t.push("replicates", Column::Int(by_point.values().map(|v| v.len() as i64).collect()));
    let spread = |f: &dyn Fn(&TaskResult) -> f64| -> [Vec<f64>; 3] {
        let mut cols = [Vec::new(), Vec::new(), Vec::new()];
        for rs in by_point.values() {
            let m = Moments::of(rs.iter().map(|r| f(r)));
            let sem = m.sem().unwrap_or(f64::NAN);
            cols[0].push(m.mean);
            cols[1].push(m.std());
            cols[2].push(sem);
        }
        cols
    };
    let push_spread = |t: &mut Table, name: String, f: &dyn Fn(&TaskResult) -> f64| {
        let [mean, std, sem] = spread(f);
        t.push(format!("{name}_mean"), Column::Float(mean));
        t.push(format!("{name}_std"), Column::Float(std));
        t.push(format!("{name}_sem"), Column::Float(sem));
    };
    for j in 0..=k {
        push_spread(&mut t, format!("f_{j}"), &|r| r.mean[j]);
    }
    push_spread(&mut t, "consensus".into(), &|r| r.consensus_mean);
    for (o, name) in outcomes.iter().enumerate() {
        let mean =
            by_point.values().map(|rs| rs.iter().map(|r| r.outcomes[o]).sum::<f64>() / rs.len() as f64).collect();
        t.push(name.clone(), Column::Float(mean));
    }
    write_table(dir, "points", &t)
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
level = "well-mixed"
seed = 3
replicates = 3
[model]
lambda = 0.6
sites = [ { quality = 7, discovery = 0.3 }, { quality = 10, discovery = 0.3 } ]
[time]
steps = 60
transient = 10
"#;

    fn sweep(extra: &str) -> Result<Sweep, SweepError> {
        Sweep::from_toml(&format!("{BASE}{extra}"), "s.toml", &Overrides::default())
    }

    #[test]
    fn axes_make_a_product_first_axis_outermost() {
        let s = sweep("[sweep]\n\"model.lambda\" = [0.0, 0.5]\n\"swarm.n\" = { from = 5, to = 15, step = 5 }\n\"model.sites.0.discovery\" = [0.1]\n").unwrap();
        assert_eq!(
            s.axes.iter().map(|a| a.path.as_str()).collect::<Vec<_>>(),
            ["model.lambda", "swarm.n", "model.sites.0.discovery"]
        );
        assert_eq!(s.points.len(), 6);
        let p = &s.points[4].scenario;
        assert_eq!((p.model.lambda(), p.swarm.n(), p.model.sites()[0].discovery), (0.5, 10, 0.1));
        assert_eq!(s.tasks().len(), 18);
        assert_ne!(s.points[0].scenario.seed, s.points[1].scenario.seed);
    }

    #[test]
    fn bad_axes_and_points_are_named() {
        let e = sweep("[sweep]\n\"model.lambda\" = [0.5, 1.5]\n").unwrap_err();
        assert!(
            e.to_string().contains("sweep point 1 (model.lambda = 1.5)")
                && e.to_string().contains("model.lambda = 1.5"),
            "{e}"
        );
        let e = sweep("[sweep]\n\"model.sites.5.quality\" = [3]\n").unwrap_err();
        assert!(e.to_string().contains("index 5 of a list of 2"), "{e}");
        let e = sweep("[sweep]\n\"swarm.n\" = { from = 5, to = 1, step = 1 }\n").unwrap_err();
        assert!(e.to_string().contains("from <= to"), "{e}");
        let e = sweep("[sweep]\n\"model.colour\" = [1]\n").unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
    }

    #[test]
    fn shards_parse() {
        assert_eq!(Shard::parse("2/5"), Some(Shard { index: 2, count: 5 }));
        assert_eq!(Shard::parse("0/5"), None);
        assert_eq!(Shard::parse("6/5"), None);
    }
}
