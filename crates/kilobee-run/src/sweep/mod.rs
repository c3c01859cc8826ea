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

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use kilobee_random::stream;
use rayon::prelude::*;
use thiserror::Error;

use crate::output::AtomicFile;
use crate::program::Programs;
use crate::run::{RunError, replicate_stats};
use crate::scenario::{Overrides, Scenario, ScenarioError, parse_table, set_path, set_paths};

mod axes;
mod store;
mod tables;

use store::{Manifest, check_shard, check_target, check_task, has_task, task_path};
use tables::write_tables;

pub use store::{TaskResult, claim, save_copy};

/// Most points a sweep may have.
pub const MAX_POINTS: usize = 1_000_000;

/// Why a sweep could not run.
#[derive(Debug, Error)]
pub enum SweepError {
    #[error(transparent)]
    /// The scenario file itself (syntax, or a value of point 0).
    Scenario(#[from] ScenarioError),
    #[error("{file}: sweep axis \"{path}\": {message}")]
    /// An axis of the `[sweep]` table.
    Axis {
        /// The scenario file.
        file: String,
        /// The axis's dotted path.
        path: String,
        /// What is wrong with its values.
        message: String,
    },
    #[error("sweep point {point} ({values}): {error}")]
    /// A point whose scenario is refused.
    Point {
        /// Its index in point order.
        point: usize,
        /// Its axis values, as `path = value, ...`.
        values: String,
        /// Why its scenario is refused.
        error: Box<ScenarioError>,
    },
    #[error(transparent)]
    /// A task failed to run.
    Run(#[from] RunError),
    #[error("{0}")]
    /// A file of the sweep's directory could not be read or written.
    Io(#[from] io::Error),
    /// A file or directory that could not be read or written, named.
    #[error("{path}: {source}")]
    File {
        /// The file or directory.
        path: String,
        /// What the system said.
        source: io::Error,
    },
    #[error("{0}")]
    /// Points that cannot be tabulated together, a task missing from every
    /// shard or two shards with different results of one task.
    Merge(String),
    /// A task file that does not parse, names another task or fails its
    /// checksum (a rerun into its directory computes it again).
    #[error(
        "{path}: {reason}; nothing was changed: remove it and rerun the sweep into its directory to compute it again"
    )]
    Damaged {
        /// The task file.
        path: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A merge's output directory holds files that are not a sweep's.
    #[error(
        "{dir}: not a sweep's output directory (it holds {holds}); nothing was changed: use another output directory"
    )]
    Occupied {
        /// The directory.
        dir: String,
        /// Some of the names it holds.
        holds: String,
    },
    /// A directory holds results of another scenario (or of an unknown one).
    #[error(
        "{dir}: holds results of another scenario ({difference}); nothing was changed: use another output directory or remove this one"
    )]
    Stale {
        /// The directory.
        dir: String,
        /// The first field that differs, in words.
        difference: String,
    },
}

impl SweepError {
    /// Whether the user can fix it in the input (exit code 2): not a failed
    /// write, a program's crash ([`RunError::ProgramCrashed`]), a program
    /// host that failed or an interrupt.
    pub fn is_input(&self) -> bool {
        !matches!(
            self,
            SweepError::Io(_)
                | SweepError::File { .. }
                | SweepError::Run(
                    RunError::Io(_) | RunError::ProgramCrashed { .. } | RunError::Host { .. } | RunError::Interrupted
                )
        )
    }
}

/// One axis: a dotted path and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Dotted path of the swept key, e.g. `model.sites.0.discovery`.
    pub path: String,
    /// The values it takes, in order.
    /// The point's value of each axis, in axis order.
    pub values: Vec<toml::Value>,
}

/// A point of the sweep: its values (one per axis) and resolved scenario.
#[derive(Debug, Clone)]
pub struct Point {
    /// The point's value of each axis, in axis order.
    pub values: Vec<toml::Value>,
    /// The point's scenario, validated, with its derived seed.
    pub scenario: Scenario,
}

/// A parsed sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The axes, in the file's key order.
    pub axes: Vec<Axis>,
    /// The Cartesian product of the axes, the first axis outermost.
    pub points: Vec<Point>,
    /// The sweep's own seed (points derive theirs from it).
    pub seed: u64,
    /// Replicates of every point.
    pub replicates: u64,
    /// Sites of every point (all points must have the same number).
    pub k: usize,
    manifest: Manifest,
}

impl Sweep {
    /// Parses a scenario with a `[sweep]` table (none gives a single point).
    ///
    /// # Errors
    ///
    /// Malformed TOML (with line), bad axes, or an invalid point (naming it and
    /// its values).
    pub fn from_toml(text: &str, file: &str, overrides: &Overrides) -> Result<Self, SweepError> {
        Self::from_toml_edited(text, file, overrides, &[])
    }

    /// As [`Sweep::from_toml`], with `edits` set in the file's table first
    /// (the command line's `--set`), as [`Scenario::from_toml_edited`] does.
    ///
    /// # Errors
    ///
    /// As [`Sweep::from_toml`]; an edit of a path that does not fit, or of
    /// a swept key.
    pub fn from_toml_edited(
        text: &str,
        file: &str,
        overrides: &Overrides,
        edits: &[(String, toml::Value)],
    ) -> Result<Self, SweepError> {
        let mut base = parse_table(text, file)?;
        let axes = axes::parse(file, base.remove("sweep"))?;
        let invalid = |message: String| ScenarioError::Invalid { file: file.into(), message };
        if let Some((path, _)) = edits.iter().find(|(path, _)| axes.iter().any(|a| &a.path == path)) {
            return Err(invalid(format!("--set {path}: a sweep axis of this file (set its values in [sweep])")).into());
        }
        set_paths(&mut base, edits).map_err(invalid)?;
        let mut points = Vec::with_capacity(axes::count(&axes));
        for (p, values) in axes::product(&axes).enumerate() {
            let mut table = base.clone();
            for (axis, v) in axes.iter().zip(&values) {
                set_path(&mut table, &axis.path, v.clone()).map_err(|m| SweepError::Axis {
                    file: file.into(),
                    path: axis.path.clone(),
                    message: m,
                })?;
            }
            let scenario = Scenario::from_table(table, file, overrides).map_err(|error| SweepError::Point {
                point: p,
                values: axes::shown(&axes, &values),
                error: Box::new(error),
            })?;
            points.push(Point { values, scenario });
        }
        let first = &points[0].scenario;
        if let Some(p) = points.iter().position(|p| p.scenario.model().is_none()) {
            return Err(SweepError::Point {
                point: p,
                values: axes::shown(&axes, &points[p].values),
                error: Box::new(invalid(
                    "a sweep keeps stationary fractions, which need a [model]: a run without one counts LED \
                     colours (run each point with `kilobee run --set KEY=VALUE`)"
                        .into(),
                )),
            });
        }
        let (seed, replicates, k) = (first.seed(), first.replicates(), first.states() - 1);
        if let Some(p) = points.iter().position(|p| p.scenario.states() - 1 != k) {
            return Err(SweepError::Merge(format!(
                "sweep point {p} has {} sites, point 0 has {k}: allowed the same number",
                points[p].scenario.states() - 1
            )));
        }
        if axes.iter().any(|a| points.iter().any(|p| !p.scenario.is_read(&a.path))) {
            let unswept = Scenario::from_table(base.clone(), file, overrides).ok();
            check_read(file, unswept.as_ref(), &axes, &points)?;
        }
        let manifest = Manifest::new(&axes, &points);
        for (i, p) in points.iter_mut().enumerate() {
            p.scenario = p.scenario.with_seed(stream::point_seed(seed, i as u64));
        }
        Ok(Sweep { axes, points, seed, replicates, k, manifest })
    }

    /// Builds and loads the C program of every point that runs one, once per
    /// distinct source (a sweep over anything but the program's files and
    /// defines builds it once), and attaches it: the step before [`run`].
    /// Returns how many programs were built and loaded, and their build
    /// notes ([`Programs::take_notes`]) for the caller to show once.
    ///
    /// # Errors
    ///
    /// [`SweepError::Point`] naming the first point whose program cannot be
    /// built or loaded.
    pub fn load_programs(&mut self) -> Result<(usize, Vec<String>), SweepError> {
        let mut programs = Programs::new();
        for (p, point) in self.points.iter_mut().enumerate() {
            if point.scenario.program_source().is_none() || point.scenario.program().is_some() {
                continue;
            }
            point.scenario = programs.attach(point.scenario.clone()).map_err(|error| SweepError::Point {
                point: p,
                values: axes::shown(&self.axes, &point.values),
                error: Box::new(error),
            })?;
        }
        Ok((programs.builds(), programs.take_notes()))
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

/// Every axis is read by some robot at every point: an axis no program
/// reads would only relabel identical runs (see [`Scenario::reads`]).
/// `base` is the scenario without the axes, whose values tell a define's
/// factor best.
///
/// # Errors
///
/// [`SweepError::Axis`] naming the axis, what the robots run and what to
/// sweep instead; the point, when the axis is read at others.
fn check_read(file: &str, base: Option<&Scenario>, axes: &[Axis], points: &[Point]) -> Result<(), SweepError> {
    for axis in axes {
        let unread: Vec<usize> = (0..points.len()).filter(|&p| !points[p].scenario.is_read(&axis.path)).collect();
        let Some(&p) = unread.first() else { continue };
        let why = base
            .and_then(|b| b.reads(&axis.path).err())
            .unwrap_or_else(|| points[p].scenario.reads(&axis.path).expect_err("unread at this point"));
        let message = match unread.len() < points.len() {
            true => format!("at sweep point {p} ({}): {why}", axes::shown(axes, &points[p].values)),
            false => why,
        };
        return Err(SweepError::Axis { file: file.into(), path: axis.path.clone(), message });
    }
    Ok(())
}

/// A shard `K/M`: tasks whose index `t` has `t % M == K - 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K, from 1.
    pub index: usize,
    /// M, the number of shards.
    pub count: usize,
}

impl Shard {
    /// Every task: no sharding.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Parses `K/M` with 1 <= K <= M.
    pub fn parse(s: &str) -> Option<Shard> {
        let (k, m) = s.split_once('/')?;
        let (k, m) = (k.trim().parse().ok()?, m.trim().parse().ok()?);
        (1 <= k && k <= m).then_some(Shard { index: k, count: m })
    }

    /// Whether task `t` (its index in [`Sweep::tasks`]) is this shard's.
    pub fn has(self, t: usize) -> bool {
        t % self.count == self.index - 1
    }

    /// This shard's tasks of `sweep`, in task order.
    pub fn tasks(self, sweep: &Sweep) -> Vec<(usize, u64)> {
        sweep.tasks().into_iter().enumerate().filter(|&(t, _)| self.has(t)).map(|(_, pr)| pr).collect()
    }
}

/// What a call to [`run`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Progress {
    /// Tasks of the shard already in the directory.
    pub done_before: usize,
    /// Task files found damaged (unreadable, naming another task, failing
    /// their checksum) and run again.
    pub damaged: Vec<PathBuf>,
    /// Tasks run by this call.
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
    let mine = shard.tasks(sweep);
    let mut todo = Vec::new();
    let mut damaged = Vec::new();
    for &(p, r) in &mine {
        if !has_task(sweep, dir, p, r)? {
            let path = task_path(dir, p, r);
            if path.exists() {
                damaged.push(path);
            }
            todo.push((p, r));
        }
    }
    let done_before = mine.len() - todo.len();
    todo.par_iter().try_for_each(|&(p, r)| -> Result<(), SweepError> {
        let stats = replicate_stats(&sweep.points[p].scenario, r)?;
        let result = TaskResult::new(sweep.fingerprint(), p, r, &stats);
        let path = task_path(dir, p, r);
        let write = || -> io::Result<()> {
            let mut f = AtomicFile::create(&path)?;
            f.writer().write_all(result.encode().as_bytes())?;
            f.commit()
        };
        write().map_err(at(&path))?;
        progress();
        Ok(())
    })?;
    let complete = sweep.tasks().iter().all(|&(p, r)| task_path(dir, p, r).exists());
    if complete {
        write_tables(sweep, dir)?;
    }
    Ok(Progress { done_before, damaged, ran: todo.len(), complete })
}

/// Merges the task files of shard directories into `dir`, with the tables
/// and `copy` (the scenario file's text) as `dir/sweep.toml`: all or nothing.
/// The output is built in `.NAME.merging` beside `dir` and renamed into
/// place when complete; `dir` may be new, empty, or hold this sweep (a shard
/// or an earlier merge), whose tasks count as one more shard.
///
/// # Errors
///
/// Before anything is written: [`SweepError::Stale`] when a shard or `dir`
/// holds another sweep's output, [`SweepError::Occupied`] when `dir` holds
/// other files, [`SweepError::Damaged`] for a task file that fails its
/// checks, [`SweepError::Merge`] when a task is in no directory or two
/// directories hold different results of it (both named). After: when files
/// cannot be written (then `dir` is as it was).
///
/// # Complexity
///
/// Reads every task file of every directory once, and the ones kept twice.
pub fn merge(sweep: &Sweep, dir: &Path, shards: &[PathBuf], copy: &str) -> Result<(), SweepError> {
    for s in shards {
        check_shard(sweep, s)?;
    }
    let mut sources: Vec<&Path> = Vec::new();
    if check_target(sweep, dir)? {
        sources.push(dir);
    }
    sources.extend(shards.iter().map(PathBuf::as_path));
    let mut kept: Vec<PathBuf> = Vec::new();
    for (p, r) in sweep.tasks() {
        let mut first: Option<(PathBuf, String)> = None;
        for &d in &sources {
            let path = task_path(d, p, r);
            let text = match fs::read_to_string(&path) {
                Ok(t) => t,
                Err(e) if e.kind() == io::ErrorKind::NotFound => continue,
                Err(e) => return Err(SweepError::Merge(format!("{}: {e}", path.display()))),
            };
            check_task(sweep, d, &path, &text, p, r)?;
            match &first {
                None => first = Some((path, text)),
                Some((earlier, seen)) if *seen != text => {
                    return Err(SweepError::Merge(format!(
                        "{} and {} hold different results of point {p} replicate {r}; nothing was changed: remove the wrong one (a rerun into its directory computes it again)",
                        earlier.display(),
                        path.display()
                    )));
                }
                Some(_) => {}
            }
        }
        let (path, _) = first.ok_or_else(|| {
            SweepError::Merge(format!(
                "task point {p} replicate {r} is in none of the shard directories; nothing was changed: run the missing shard first"
            ))
        })?;
        kept.push(path);
    }
    let stage = beside(dir, "merging")?;
    let built = (|| -> Result<(), SweepError> {
        if stage.exists() {
            fs::remove_dir_all(&stage).map_err(at(&stage))?;
        }
        claim(sweep, &stage)?;
        for ((p, r), source) in sweep.tasks().into_iter().zip(&kept) {
            let target = task_path(&stage, p, r);
            fs::copy(source, &target).map_err(at(&target))?;
        }
        write_tables(sweep, &stage)?;
        save_copy(&stage, copy).map_err(at(&stage.join("sweep.toml")))?;
        Ok(())
    })();
    if let Err(e) = built {
        let _ = fs::remove_dir_all(&stage);
        return Err(e);
    }
    swap_in(&stage, dir)
}

/// `.NAME.WHAT` beside `dir` (`NAME` its last component).
fn beside(dir: &Path, what: &str) -> Result<PathBuf, SweepError> {
    let full = std::path::absolute(dir).map_err(at(dir))?;
    let name = full.file_name().ok_or_else(|| SweepError::Merge(format!("{}: not a directory name", dir.display())))?;
    let parent = full.parent().unwrap_or(Path::new("/"));
    fs::create_dir_all(parent).map_err(at(parent))?;
    Ok(parent.join(format!(".{}.{what}", name.to_string_lossy())))
}

/// Puts the finished directory `stage` where `dir` is (or is to be): `dir`
/// is moved aside, `stage` renamed, then the old one removed; a failed rename
/// puts `dir` back.
fn swap_in(stage: &Path, dir: &Path) -> Result<(), SweepError> {
    if !dir.exists() {
        return fs::rename(stage, dir).map_err(at(dir));
    }
    let old = beside(dir, "replaced")?;
    if old.exists() {
        fs::remove_dir_all(&old).map_err(at(&old))?;
    }
    fs::rename(dir, &old).map_err(at(dir))?;
    if let Err(e) = fs::rename(stage, dir) {
        let _ = fs::rename(&old, dir);
        let _ = fs::remove_dir_all(stage);
        return Err(at(dir)(e));
    }
    fs::remove_dir_all(&old).map_err(at(&old))
}

/// An I/O error at `path`, named.
pub(crate) fn at(path: &Path) -> impl Fn(io::Error) -> SweepError + '_ {
    move |source| SweepError::File { path: path.display().to_string(), source }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sweep(extra: &str) -> Result<Sweep, SweepError> {
        let edits =
            [("seed", 3.into()), ("replicates", 3.into()), ("time.steps", 60.into()), ("time.transient", 10.into())];
        // All uncommitted, so that swarm.n can be swept.
        let text = crate::scenario::EXAMPLE.replace("initial = [5, 15, 15]\n", "");
        let base = Scenario::from_toml(&text, "s.toml", &Overrides::default()).unwrap().edit(edits).unwrap();
        let base = base.to_toml().replace("initial = [35, 0, 0]\n", "");
        Sweep::from_toml(&format!("{base}{extra}"), "s.toml", &Overrides::default())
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
        assert_eq!((p.rule().lambda(), p.swarm().n(), p.rule().sites()[0].discovery), (0.5, 10, 0.1));
        assert_eq!(s.tasks().len(), 18);
        assert_ne!(s.points[0].scenario.seed(), s.points[1].scenario.seed());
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
    fn axes_no_robot_reads_are_refused() {
        let c = "level = \"kilobots\"\n[model]\nlambda = 0.6\nsites = [{ quality = 7, discovery = 0.3 }]\n[decision]\ncontroller = \"c\"\nprogram = \"bee.c\"\ndefines = { LAMBDA = 60 }\n";
        let sweep = |axes: &str| Sweep::from_toml(&format!("{c}[sweep]\n{axes}"), "/x/s.toml", &Overrides::default());
        let e = sweep("\"model.lambda\" = [0.0, 0.9]\n").unwrap_err().to_string();
        assert!(e.starts_with("/x/s.toml: sweep axis \"model.lambda\": no robot reads it"), "{e}");
        assert!(
            e.ends_with("sweep decision.defines.LAMBDA, or tie the define to it: LAMBDA = \"model.lambda * 100\""),
            "{e}"
        );
        // Read at the well-mixed points only: the first point where no robot reads it is named.
        let e = sweep("\"level\" = [\"well-mixed\", \"kilobots\"]\n\"model.lambda\" = [0.0, 0.9]\n").unwrap_err();
        let e = e.to_string();
        assert!(
            e.contains("\"model.lambda\": at sweep point 2 (level = kilobots, model.lambda = 0.0): no robot"),
            "{e}"
        );
        assert!(e.ends_with("LAMBDA = \"model.lambda * 100\""), "{e}");
        let tied = c.replace("LAMBDA = 60", "LAMBDA = \"model.lambda * 100\"");
        let s = Sweep::from_toml(
            &format!("{tied}[sweep]\n\"model.lambda\" = [0.0, 0.9]\n"),
            "/x/s.toml",
            &Overrides::default(),
        );
        let defines: Vec<_> = s.unwrap().points.iter().map(|p| p.scenario.program_source().unwrap().defines).collect();
        assert_eq!(
            defines,
            [vec![("LAMBDA".to_string(), "0".to_string())], vec![("LAMBDA".to_string(), "90".to_string())]]
        );
        assert!(sweep("\"ir.range\" = [5.0, 8.0]\n\"decision.defines.LAMBDA\" = [0, 90]\n").is_ok());
    }

    /// A small sweep (2 points x 3 replicates) run whole and as two shards
    /// under a fresh temporary directory.
    fn shards() -> (tempfile::TempDir, Sweep, [PathBuf; 3]) {
        let tmp = tempfile::tempdir().unwrap();
        let s = sweep("[sweep]\n\"model.lambda\" = [0.0, 0.5]\n").unwrap();
        let dirs = [tmp.path().join("whole"), tmp.path().join("s1"), tmp.path().join("s2")];
        for (d, shard) in dirs.iter().zip(["1/1", "1/2", "2/2"]) {
            run(&s, d, Shard::parse(shard).unwrap(), &|| {}).unwrap();
        }
        (tmp, s, dirs)
    }

    fn listing(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
        v.sort();
        v
    }

    #[test]
    fn a_merge_builds_beside_and_leaves_nothing_when_it_fails() {
        let (tmp, s, [whole, s1, s2]) = shards();
        let out = tmp.path().join("out");
        let e = merge(&s, &out, std::slice::from_ref(&s1), "# copy\n").unwrap_err();
        assert!(e.to_string().contains("in none of the shard directories; nothing was changed"), "{e}");
        assert_eq!(listing(tmp.path()), ["s1", "s2", "whole"], "a failed merge left files");
        merge(&s, &out, &[s1.clone(), s2.clone()], "# copy\n").unwrap();
        assert_eq!(listing(tmp.path()), ["out", "s1", "s2", "whole"]);
        for t in ["results.csv", "points.csv"] {
            assert_eq!(fs::read(whole.join(t)).unwrap(), fs::read(out.join(t)).unwrap(), "{t}");
        }
        assert!(fs::read_to_string(out.join("sweep.toml")).unwrap().contains("# copy\n"));
        // Into a shard's own directory: the same tables.
        merge(&s, &s1, std::slice::from_ref(&s2), "# copy\n").unwrap();
        assert_eq!(fs::read(whole.join("points.csv")).unwrap(), fs::read(s1.join("points.csv")).unwrap());
        assert_eq!(listing(tmp.path()), ["out", "s1", "s2", "whole"]);
        // A directory of other files is refused and left alone.
        let other = tmp.path().join("other");
        fs::create_dir_all(&other).unwrap();
        fs::write(other.join("notes.txt"), "mine").unwrap();
        let e = merge(&s, &other, &[s1, s2], "").unwrap_err();
        assert!(matches!(e, SweepError::Occupied { .. }) && e.to_string().contains("notes.txt"), "{e}");
        assert_eq!(listing(&other), ["notes.txt"]);
        // A directory that cannot be made is named (a file stands in its way).
        let under = other.join("notes.txt").join("out");
        let e = merge(&s, &under, std::slice::from_ref(&whole), "").unwrap_err();
        assert!(matches!(e, SweepError::File { .. }) && e.to_string().contains("notes.txt"), "{e}");
        let e = run(&s, &under, Shard::parse("1/1").unwrap(), &|| {}).unwrap_err();
        assert!(e.to_string().starts_with(&under.join("tasks").display().to_string()), "{e}");
    }

    #[test]
    fn different_results_of_one_task_are_refused_naming_both() {
        let (tmp, s, [whole, s1, s2]) = shards();
        // A well-formed, sealed task with another value.
        let path = task_path(&s2, 1, 2);
        let mut task: TaskResult = serde_json::from_str(&fs::read_to_string(&path).unwrap()).unwrap();
        task.mean[0] += 0.125;
        fs::write(&path, task.encode()).unwrap();
        let out = tmp.path().join("out");
        let e = merge(&s, &out, &[whole.clone(), s1, s2], "").unwrap_err().to_string();
        assert!(
            e.contains(&task_path(&whole, 1, 2).display().to_string()) && e.contains(&path.display().to_string()),
            "{e}"
        );
        assert!(e.contains("different results of point 1 replicate 2"), "{e}");
        assert!(!out.exists());
    }

    #[test]
    fn an_edited_task_fails_its_checksum_and_a_rerun_computes_it_again() {
        let (tmp, s, [whole, _, _]) = shards();
        let path = task_path(&whole, 0, 1);
        let good = fs::read_to_string(&path).unwrap();
        let task: TaskResult = serde_json::from_str(&good).unwrap();
        let edited = good.replacen(&format!("{}", task.consensus_mean), "0.999", 1);
        assert_ne!(edited, good);
        fs::write(&path, &edited).unwrap();
        let e = merge(&s, &tmp.path().join("out"), std::slice::from_ref(&whole), "").unwrap_err();
        assert!(matches!(e, SweepError::Damaged { .. }), "{e}");
        assert!(e.to_string().contains("checksum does not match") && e.to_string().contains("p0-r1.json"), "{e}");
        assert!(e.is_input());
        let p = run(&s, &whole, Shard::parse("1/1").unwrap(), &|| {}).unwrap();
        assert_eq!((p.damaged, p.ran, p.complete), (vec![path.clone()], 1, true));
        assert_eq!(fs::read_to_string(&path).unwrap(), good);
        // A task file of another task is damaged too.
        fs::copy(task_path(&whole, 0, 0), task_path(&whole, 1, 1)).unwrap();
        let p = run(&s, &whole, Shard::parse("1/1").unwrap(), &|| {}).unwrap();
        assert_eq!(p.damaged, vec![task_path(&whole, 1, 1)]);
    }

    #[test]
    fn shards_parse() {
        assert_eq!(Shard::parse("2/5"), Some(Shard { index: 2, count: 5 }));
        assert_eq!(Shard::parse("0/5"), None);
        assert_eq!(Shard::parse("6/5"), None);
    }
}
