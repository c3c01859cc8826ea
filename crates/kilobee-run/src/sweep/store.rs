//! The sweep's directory: `sweep.json` (what its results were made from,
//! with a fingerprint), the scenario's copy, and one task file per finished
//! point x replicate in `tasks/`, each written atomically and sealed with a
//! checksum of its contents, so that an edited or damaged task is found.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use kilobee_model::stats::StationaryStats;
use serde::{Deserialize, Serialize};

use super::{Axis, Point, Sweep, SweepError};
use crate::fingerprint::{canonical, first_difference, sha256_hex};
use crate::output::AtomicFile;

/// Version of the task file and manifest layout; part of the fingerprint.
const FORMAT: u32 = 2;

/// `DIR/sweep.json`: what the directory's results were made from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct Manifest {
    format: u32,
    kilobee_version: String,
    pub(super) fingerprint: String,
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
    pub(super) fn new(axes: &[Axis], points: &[Point]) -> Self {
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
            if let Some(pos) = &p.scenario.positions()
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
    let text = fs::read_to_string(&path).map_err(super::at(&path))?;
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
/// (`DIR/sweep.json`); [`run`](super::run) and [`merge`](super::merge) call it first.
///
/// # Errors
///
/// [`SweepError::Stale`], writing nothing, when `dir` holds another sweep's
/// output; [`SweepError::Io`] when the directory cannot be written.
pub fn claim(sweep: &Sweep, dir: &Path) -> Result<(), SweepError> {
    match read_manifest(dir)? {
        Some(found) if found.fingerprint == sweep.manifest.fingerprint => {
            // Half-written task files of a killed run.
            let tasks = dir.join("tasks");
            for e in fs::read_dir(&tasks).map_err(super::at(&tasks))?.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if name.starts_with('.') && name.ends_with(".tmp") {
                    fs::remove_file(e.path()).map_err(super::at(&e.path()))?;
                }
            }
            Ok(())
        }
        Some(found) => {
            Err(SweepError::Stale { dir: dir.display().to_string(), difference: found.difference(&sweep.manifest) })
        }
        None if dir.join("scenario.toml").is_file() && dir.join("timeseries.csv").is_file() => {
            Err(SweepError::Occupied {
                dir: dir.display().to_string(),
                holds: "a run: scenario.toml, timeseries.csv".into(),
            })
        }
        None => {
            let tasks = dir.join("tasks");
            fs::create_dir_all(&tasks).map_err(super::at(&tasks))?;
            let path = dir.join("sweep.json");
            let write = || -> io::Result<()> {
                let mut f = AtomicFile::create(&path)?;
                serde_json::to_writer_pretty(f.writer(), &sweep.manifest).map_err(io::Error::other)?;
                f.writer().write_all(b"\n")?;
                f.commit()
            };
            write().map_err(super::at(&path))
        }
    }
}

/// Checks, writing nothing, that a shard directory holds this sweep.
pub(super) fn check_shard(sweep: &Sweep, dir: &Path) -> Result<(), SweepError> {
    let stale = |difference: String| SweepError::Stale { dir: dir.display().to_string(), difference };
    match read_manifest(dir)? {
        Some(found) if found.fingerprint == sweep.manifest.fingerprint => Ok(()),
        Some(found) => Err(stale(found.difference(&sweep.manifest))),
        None => Err(stale("no sweep.json: not the output of `kilobee sweep`".into())),
    }
}

/// The result of one task, as stored in `DIR/tasks/`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskResult {
    /// The sweep's fingerprint ([`Sweep::fingerprint`]).
    pub fingerprint: String,
    /// The point's index.
    pub point: usize,
    /// The replicate.
    pub replicate: u64,
    /// Stationary mean of f_0..f_k.
    pub mean: Vec<f64>,
    /// Stationary standard deviation of f_0..f_k over time.
    pub std: Vec<f64>,
    /// Stationary mean of the consensus Q.
    pub consensus_mean: f64,
    /// Its standard deviation over time.
    pub consensus_std: f64,
    /// Frequencies in the order of `kilobee_model::Outcome::all(k)`.
    pub outcomes: Vec<f64>,
    /// Time points from the transient on.
    pub samples: u64,
    /// SHA-256 of the task's JSON with this field empty ([`TaskResult::sealed`]).
    pub checksum: String,
}

impl TaskResult {
    pub(super) fn new(fingerprint: &str, point: usize, replicate: u64, s: &StationaryStats) -> Self {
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
            checksum: String::new(),
        }
    }

    /// The task file's text: its JSON, with `checksum` the SHA-256 of that
    /// JSON written with an empty checksum. The text is hashed rather than
    /// the values, since JSON's decimal floats need not read back to the
    /// same bits.
    pub(super) fn encode(&self) -> String {
        let unsealed =
            serde_json::to_string(&TaskResult { checksum: String::new(), ..self.clone() }).expect("a task serialises");
        let sum = sha256_hex(&unsealed);
        unsealed.replacen(EMPTY_CHECKSUM, &format!("\"checksum\":\"{sum}\""), 1)
    }
}

/// How an empty checksum reads in a task file.
const EMPTY_CHECKSUM: &str = "\"checksum\":\"\"";

/// Whether `text`, a task file read as `task`, is as [`TaskResult::encode`]
/// wrote it.
fn sealed(text: &str, task: &TaskResult) -> bool {
    let unsealed = text.replacen(&format!("\"checksum\":\"{}\"", task.checksum), EMPTY_CHECKSUM, 1);
    !task.checksum.is_empty() && sha256_hex(&unsealed) == task.checksum
}

pub(super) fn task_path(dir: &Path, point: usize, replicate: u64) -> PathBuf {
    dir.join("tasks").join(format!("p{point}-r{replicate}.json"))
}

pub(super) fn read_task(sweep: &Sweep, dir: &Path, p: usize, r: u64) -> Result<TaskResult, SweepError> {
    let path = task_path(dir, p, r);
    let text = fs::read_to_string(&path).map_err(|e| SweepError::Merge(format!("{}: {e}", path.display())))?;
    check_task(sweep, dir, &path, &text, p, r)
}

/// The task of point `p` replicate `r` in `text` (read from `path` in
/// `dir`), checked: it parses, it is of this sweep and of that task, and its
/// checksum matches its contents.
pub(super) fn check_task(
    sweep: &Sweep,
    dir: &Path,
    path: &Path,
    text: &str,
    p: usize,
    r: u64,
) -> Result<TaskResult, SweepError> {
    let task: TaskResult = serde_json::from_str(text)
        .map_err(|e| SweepError::Damaged { path: path.display().to_string(), reason: format!("unreadable ({e})") })?;
    if task.fingerprint != sweep.fingerprint() {
        return Err(SweepError::Stale {
            dir: dir.display().to_string(),
            difference: format!("{} is a task of another sweep", path.display()),
        });
    }
    if (task.point, task.replicate) != (p, r) {
        return Err(SweepError::Damaged {
            path: path.display().to_string(),
            reason: format!("holds point {} replicate {}", task.point, task.replicate),
        });
    }
    if !sealed(text, &task) {
        return Err(SweepError::Damaged {
            path: path.display().to_string(),
            reason: "its checksum does not match its contents (edited or damaged)".into(),
        });
    }
    Ok(task)
}

/// Whether `dir` holds a finished, intact task of point `p` replicate `r`:
/// `Ok(false)` when it is missing, or damaged (to be run again).
pub(super) fn has_task(sweep: &Sweep, dir: &Path, p: usize, r: u64) -> Result<bool, SweepError> {
    let path = task_path(dir, p, r);
    match fs::read_to_string(&path) {
        Ok(text) => match check_task(sweep, dir, &path, &text, p, r) {
            Ok(_) => Ok(true),
            Err(SweepError::Damaged { .. }) => Ok(false),
            Err(e) => Err(e),
        },
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(false),
        Err(e) => Err(SweepError::Merge(format!("{}: {e}", path.display()))),
    }
}

/// Checks, writing nothing, that `dir` is absent or empty (`Ok(false)`) or
/// holds this sweep (`Ok(true)`).
pub(super) fn check_target(sweep: &Sweep, dir: &Path) -> Result<bool, SweepError> {
    let stale = |difference: String| SweepError::Stale { dir: dir.display().to_string(), difference };
    match read_manifest(dir)? {
        Some(found) if found.fingerprint == sweep.manifest.fingerprint => Ok(true),
        Some(found) => Err(stale(found.difference(&sweep.manifest))),
        None => {
            let mut names: Vec<String> = match fs::read_dir(dir) {
                Ok(d) => d.flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect(),
                Err(_) => Vec::new(),
            };
            if names.is_empty() {
                return Ok(false);
            }
            names.sort();
            let more = if names.len() > 3 { format!(" and {} more", names.len() - 3) } else { String::new() };
            names.truncate(3);
            Err(SweepError::Occupied { dir: dir.display().to_string(), holds: format!("{}{more}", names.join(", ")) })
        }
    }
}
