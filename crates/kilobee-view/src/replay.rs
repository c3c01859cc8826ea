//! A run's output directory read into what the viewer shows, quantised.

use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use kilobee_format::Led;
use kilobee_format::trajectory::{TrajectoryError, for_each_frame};
use kilobee_model::shown;
use kilobee_run::{Level, Scenario};
use serde::Serialize;
use thiserror::Error;

/// Why a directory cannot be viewed.
#[derive(Debug, Error)]
pub enum ViewError {
    /// Something the user can fix (a missing recording, a wrong directory).
    #[error("{0}")]
    Input(String),
    /// trajectory.csv could not be read (header, row or I/O).
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
    /// A file could not be opened.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A field of timeseries.csv, contacts.csv or detections.csv is not a number.
    #[error("{path}:{line}: {message}")]
    Row {
        /// The file.
        path: PathBuf,
        /// Line number in the file, 1-based (the header is line 1).
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// Positions are stored in units of 0.01 cm (int16: +-327 cm).
pub const XY_UNIT: f64 = 0.01;
/// LED names by code ([`Led::code`]: 0 off, 1 red, 2 green, 3 blue, 4 white).
pub const LEDS: [&str; 5] = Led::NAMES;

/// One replicate: every recorded frame of every robot, its fractions per
/// time point, and the networks and detections when recorded.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReplicateData {
    /// Replicate number (0-based), as in the run's files.
    pub replicate: u64,
    /// The loop (kilobots) or step (quenched) of each frame.
    pub loops: Vec<u32>,
    /// `[frame][robot]` flattened: x, y interleaved in [`XY_UNIT`]s.
    pub xy: Vec<i16>,
    /// Heading in 1/256 turns.
    pub heading: Vec<u8>,
    /// LED code ([`LEDS`]).
    pub led: Vec<u8>,
    /// `[t][j]` flattened: f_0..f_k per time point (window or step); a
    /// camera run's robots per colour ([`Facts::states`]).
    pub fractions: Vec<f32>,
    /// Contact links per `(window, delta_t index)`, in file order.
    pub contacts: Vec<ContactGroup>,
    /// `(window, robot, detected, per site..)` rows, flattened.
    pub detections: Vec<u16>,
}

/// The links of one time-integrated network.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContactGroup {
    /// The decision window whose last `delta_t` loops the network integrates.
    pub window: u32,
    /// Index of its integration time in [`Facts::delta_t`] (not the time itself).
    pub delta_t: u32,
    /// `(i, j, distance in XY_UNITs)` flattened.
    pub links: Vec<u16>,
}

/// What the page needs of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Facts {
    /// The level's name: `kilobots` or `quenched`.
    pub level: String,
    /// The run's seed.
    pub seed: u64,
    /// Number of robots `N` in the trajectory, counted or not.
    pub n: u64,
    /// Robots the camera counts (beacons and relays are not).
    pub counted: u64,
    /// The robot groups of a scenario with `[[group]]` tables, in id order;
    /// empty without them (one swarm, every robot counted).
    pub groups: Vec<GroupFacts>,
    /// Number of sites `k`: the counts per site of each detection; 0 without
    /// a model.
    pub k: usize,
    /// The names of the columns per time point of timeseries.csv: `f_0..f_k`,
    /// or the camera colours (off, red, .., cyan) of a run without a model.
    pub states: Vec<String>,
    /// A run without a model: timeseries.csv holds robots per camera colour
    /// (whole counts of the counted robots), not fractions.
    pub camera: bool,
    /// Arena radius, cm.
    pub arena_radius: f64,
    /// Robot diameter, cm.
    pub bot_diameter: f64,
    /// Loops per decision window (kilobots), 1 (quenched: steps).
    pub window: u64,
    /// `[record] trajectory_every`: loops (kilobots) or steps (quenched)
    /// between recorded frames; 0 when not recorded.
    pub every: u64,
    /// Seconds per loop (kilobots), 0 otherwise.
    pub loop_s: f64,
    /// Windows (kilobots) or steps (quenched) after the initial state:
    /// timeseries.csv holds time points 0..=steps of each replicate.
    pub steps: u64,
    /// Interaction radius the network starts at, cm: the quenched r_int, or
    /// the kilobots acceptance distance.
    pub r_int: f64,
    /// Delta_t values of contacts.csv (kilobots).
    pub delta_t: Vec<u64>,
    /// Largest contact distance recorded, cm.
    pub contacts_r_max: f64,
}

/// One robot group as the page shows it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct GroupFacts {
    /// Its name.
    pub name: String,
    /// Its first robot id.
    pub first: u32,
    /// Its robots (ids `first..first + count`).
    pub count: u32,
    /// Whether the camera counts them.
    pub counted: bool,
}

/// A whole run.
#[derive(Debug, Clone, PartialEq)]
pub struct Replay {
    /// The run's scenario, as the page needs it.
    pub facts: Facts,
    /// Every replicate in trajectory.csv, in file order.
    pub replicates: Vec<ReplicateData>,
    /// Quenched: the proximity network at r_int, `(i, j)` flattened (fixed positions).
    pub edges: Vec<Vec<u32>>,
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> ViewError + '_ {
    move |source| ViewError::Io { path: path.to_path_buf(), source }
}

impl Facts {
    /// What the page shows of a kilobots or quenched scenario.
    ///
    /// # Errors
    ///
    /// [`ViewError::Input`] at the other levels, which have no positions.
    pub fn of(scenario: &Scenario, file: &str) -> Result<Facts, ViewError> {
        let level = scenario.level();
        let kilobots = level == Level::Kilobots;
        if !level.is_spatial() {
            return Err(ViewError::Input(format!(
                "{file}: level `{}` has no positions to show: allowed a kilobots or quenched run",
                level.name()
            )));
        }
        let (p, record) = (scenario.kilobots(), scenario.record());
        let groups = match scenario.has_groups() {
            true => scenario
                .groups()
                .iter()
                .map(|g| GroupFacts {
                    name: g.name.clone(),
                    first: g.ids.start,
                    count: g.ids.end - g.ids.start,
                    counted: g.counted,
                })
                .collect(),
            false => Vec::new(),
        };
        Ok(Facts {
            level: level.name().to_string(),
            seed: scenario.seed(),
            n: scenario.robots(),
            counted: scenario.swarm().n(),
            groups,
            k: scenario.model().map_or(0, |m| m.k()),
            states: scenario.state_names(),
            camera: scenario.model().is_none(),
            arena_radius: scenario.arena().radius(),
            bot_diameter: scenario.arena().bot_diameter(),
            window: if kilobots { p.decision.window } else { 1 },
            every: record.trajectory_every,
            loop_s: if kilobots { p.robot.loop_s } else { 0.0 },
            steps: scenario.steps(),
            r_int: if kilobots { p.decision.max_distance } else { scenario.r_int() },
            delta_t: record.contacts_delta_t.clone(),
            contacts_r_max: record.contacts_r_max,
        })
    }
}

/// What a run's output directory says of itself, read from its scenario.toml
/// by the one scenario reader (`kilobee_run::Scenario::from_run_dir`, which
/// builds no robot program).
///
/// # Errors
///
/// [`ViewError::Input`] when there is no scenario.toml, it is not a valid
/// scenario, or the run is not at a spatial level.
pub fn facts(dir: &Path) -> Result<Facts, ViewError> {
    let scenario = Scenario::from_run_dir(dir).map_err(|e| ViewError::Input(e.to_string()))?;
    Facts::of(&scenario, &dir.join("scenario.toml").display().to_string())
}

fn quantise(x: f64) -> i16 {
    (x / XY_UNIT).round().clamp(i16::MIN as f64, i16::MAX as f64) as i16
}

/// Reads `dir`: scenario.toml, timeseries.csv, trajectory.csv and, when
/// present, contacts.csv and detections.csv.
///
/// # Errors
///
/// [`ViewError::Input`] when the directory is not a kilobots or quenched run
/// or has no trajectory (naming the scenario key to set); file errors.
///
/// # Complexity
///
/// One pass over each file; memory of the quantised data (6 bytes per robot
/// and frame).
pub fn read(dir: &Path) -> Result<Replay, ViewError> {
    let facts = facts(dir)?;
    let traj = dir.join("trajectory.csv");
    if facts.every == 0 || !traj.exists() {
        let unit = if facts.level == "kilobots" { "loops, e.g. the window" } else { "steps, e.g. 1" };
        return Err(ViewError::Input(format!(
            "{} has no trajectory: set `[record] trajectory_every` ({unit}) in the scenario and run it again",
            dir.display()
        )));
    }
    let n = facts.n as usize;
    let mut reps: Vec<ReplicateData> = Vec::new();
    // Frames of every replicate in one pass: rows are grouped by replicate then loop.
    let file = traj.display().to_string();
    let reader = BufReader::new(File::open(&traj).map_err(io_err(&traj))?);
    for_each_frame::<_, ViewError>(reader, &file, None, |f| {
        if reps.last().is_none_or(|r| r.replicate != f.replicate) {
            reps.push(ReplicateData { replicate: f.replicate, ..Default::default() });
        }
        let r = reps.last_mut().expect("just pushed");
        if f.robots.len() != n {
            return Err(ViewError::Input(format!(
                "{file}: loop {} has {} robots: allowed the scenario's {n}",
                f.loop_index,
                f.robots.len()
            )));
        }
        // Robots of this run, inside its arena (a little slack for the
        // contact solver's overlap tolerance).
        let reach = facts.arena_radius + facts.bot_diameter;
        if let Some(b) = f.robots.iter().find(|b| b.id as usize >= n || b.x.hypot(b.y) > reach) {
            let what = if b.id as usize >= n {
                format!("robot {}: allowed ids 0 to {} (the scenario's {n} robots)", b.id, n - 1)
            } else {
                format!("robot {} at ({}, {}): outside the arena of radius {} cm", b.id, b.x, b.y, facts.arena_radius)
            };
            return Err(ViewError::Input(format!(
                "{file}: loop {} of replicate {}: {what}",
                f.loop_index, f.replicate
            )));
        }
        if facts.every > 0 && f.loop_index % facts.every != 0 {
            return Err(ViewError::Input(format!(
                "{file}: loop {} of replicate {}: not on the recorded grid (every {} loops)",
                f.loop_index, f.replicate, facts.every
            )));
        }
        r.loops.push(f.loop_index.min(u32::MAX as u64) as u32);
        let mut sorted = f.robots;
        sorted.sort_by_key(|b| b.id);
        for b in sorted {
            r.xy.extend([quantise(b.x), quantise(b.y)]);
            r.heading
                .push((b.heading.rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU * 256.0).floor().min(255.0)
                    as u8);
            r.led.push(b.led.code());
        }
        Ok(())
    })?;
    read_timeseries(&dir.join("timeseries.csv"), &facts, &mut reps)?;
    let contacts = dir.join("contacts.csv");
    if contacts.exists() {
        read_contacts(&contacts, &facts, &mut reps)?;
    }
    let detections = dir.join("detections.csv");
    if detections.exists() {
        read_detections(&detections, &facts, &mut reps)?;
    }
    let edges = if facts.level == "quenched" {
        reps.iter()
            .map(|r| {
                let points: Vec<[f64; 2]> =
                    r.xy[..2 * n].chunks(2).map(|p| [p[0] as f64 * XY_UNIT, p[1] as f64 * XY_UNIT]).collect();
                let csr = kilobee_space::Csr::within(&points, facts.r_int);
                (0..n)
                    .flat_map(|i| {
                        csr.neighbours(i).iter().filter(move |&&j| (j as usize) > i).flat_map(move |&j| [i as u32, j])
                    })
                    .collect()
            })
            .collect()
    } else {
        Vec::new()
    };
    Ok(Replay { facts, replicates: reps, edges })
}

fn csv_rows(path: &Path) -> Result<(csv::StringRecord, Vec<csv::StringRecord>), ViewError> {
    let text = std::fs::read(path).map_err(io_err(path))?;
    // Every writer ends its last row with a newline: without one the file
    // was cut while written or copied, and its last row may be cut too.
    if text.last().is_some_and(|&b| b != b'\n') {
        let line = text.iter().filter(|&&b| b == b'\n').count() + 1;
        return Err(ViewError::Row {
            path: path.into(),
            line,
            message: "the file ends in the middle of a row: truncated?".into(),
        });
    }
    let mut r = csv::Reader::from_reader(text.as_slice());
    let header = r.headers().map_err(|e| ViewError::Input(format!("{}: {e}", path.display())))?.clone();
    let rows =
        r.records().collect::<Result<Vec<_>, _>>().map_err(|e| ViewError::Input(format!("{}: {e}", path.display())))?;
    Ok((header, rows))
}

fn field<T: std::str::FromStr>(path: &Path, line: usize, s: &str) -> Result<T, ViewError> {
    s.trim().parse().map_err(|_| {
        let excerpt: String = s.chars().take(kilobee_model::VALUE_EXCERPT).collect();
        let cut =
            if excerpt.len() < s.len() { format!("... ({} characters)", s.chars().count()) } else { String::new() };
        ViewError::Row { path: path.into(), line, message: format!("`{excerpt}{cut}` is not a number") }
    })
}

fn row_error(path: &Path, line: usize, message: String) -> ViewError {
    ViewError::Row { path: path.into(), line, message }
}

fn rep_index(reps: &[ReplicateData], replicate: u64) -> Option<usize> {
    reps.iter().position(|r| r.replicate == replicate)
}

/// Fractions (or a camera run's counts) per time point: each replicate of
/// the trajectory has time points 0..=steps in order, fractions in [0, 1]
/// summing to 1 within 0.01, counts whole and summing to the counted robots.
fn read_timeseries(path: &Path, facts: &Facts, reps: &mut [ReplicateData]) -> Result<(), ViewError> {
    let (header, rows) = csv_rows(path)?;
    let columns = 2 + facts.states.len();
    if header.len() != columns {
        return Err(row_error(
            path,
            1,
            format!("{} columns: allowed replicate, step and {} states", header.len(), facts.states.len()),
        ));
    }
    let mut next = vec![0u64; reps.len()];
    for (i, row) in rows.iter().enumerate() {
        let line = i + 2;
        let rep: u64 = field(path, line, &row[0])?;
        let Some(r) = rep_index(reps, rep) else { continue };
        let step: u64 = field(path, line, &row[1])?;
        if step != next[r] {
            let want =
                if next[r] > facts.steps { "none (the run has no more)".to_string() } else { next[r].to_string() };
            return Err(row_error(path, line, format!("replicate {rep} step {step}: allowed the next step, {want}")));
        }
        next[r] += 1;
        let mut sum = 0.0;
        for x in row.iter().skip(2) {
            let v: f64 = field(path, line, x)?;
            let ok = if facts.camera {
                v >= 0.0 && v.fract() == 0.0 && v <= facts.counted as f64
            } else {
                (0.0..=1.0).contains(&v)
            };
            if !ok {
                let allowed = if facts.camera {
                    format!("a whole count from 0 to the {} counted robots", facts.counted)
                } else {
                    "a fraction in [0, 1]".to_string()
                };
                return Err(row_error(
                    path,
                    line,
                    format!("replicate {rep} step {step}: {}: allowed {allowed}", shown(v)),
                ));
            }
            sum += v;
            reps[r].fractions.push(v as f32);
        }
        let (total, tolerance) = if facts.camera { (facts.counted as f64, 0.0) } else { (1.0, 0.01) };
        if (sum - total).abs() > tolerance {
            let what = if facts.camera { "counts" } else { "fractions" };
            return Err(row_error(
                path,
                line,
                format!("replicate {rep} step {step}: {what} sum to {}: allowed {total}", shown(sum)),
            ));
        }
    }
    for (r, rep) in reps.iter().enumerate() {
        if next[r] != facts.steps + 1 {
            return Err(row_error(
                path,
                rows.len() + 1,
                format!(
                    "replicate {} has steps 0 to {}: the run has 0 to {}",
                    rep.replicate,
                    next[r] as i64 - 1,
                    facts.steps
                ),
            ));
        }
    }
    Ok(())
}

/// Contact links: ids of the run's robots, two different ones, a recorded
/// Delta_t, a window of the run, a distance within the recorded range.
fn read_contacts(path: &Path, facts: &Facts, reps: &mut [ReplicateData]) -> Result<(), ViewError> {
    let (_, rows) = csv_rows(path)?;
    for (i, row) in rows.iter().enumerate() {
        let line = i + 2;
        let rep: u64 = field(path, line, &row[0])?;
        let Some(r) = rep_index(reps, rep) else { continue };
        let (window, dt): (u32, u64) = (field(path, line, &row[1])?, field(path, line, &row[2])?);
        let Some(dti) = facts.delta_t.iter().position(|&d| d == dt) else {
            return Err(row_error(path, line, format!("delta_t {dt}: allowed the recorded {:?}", facts.delta_t)));
        };
        let (a, b, d): (u32, u32, f64) =
            (field(path, line, &row[3])?, field(path, line, &row[4])?, field(path, line, &row[5])?);
        if u64::from(window) > facts.steps {
            return Err(row_error(path, line, format!("window {window}: allowed 0 to {}", facts.steps)));
        }
        if u64::from(a.max(b)) >= facts.n || a == b {
            return Err(row_error(
                path,
                line,
                format!("link {a}-{b}: allowed two different robots of 0 to {}", facts.n.saturating_sub(1)),
            ));
        }
        if !(0.0..=facts.contacts_r_max + 1e-9).contains(&d) {
            return Err(row_error(
                path,
                line,
                format!("distance {}: allowed 0 to the recorded {} cm", shown(d), facts.contacts_r_max),
            ));
        }
        let dti = dti as u32;
        let groups = &mut reps[r].contacts;
        if groups.last().is_none_or(|g| g.window != window || g.delta_t != dti) {
            groups.push(ContactGroup { window, delta_t: dti, links: Vec::new() });
        }
        let g = groups.last_mut().expect("just pushed");
        g.links.extend([a.min(65535) as u16, b.min(65535) as u16, (d / XY_UNIT).round().min(65535.0) as u16]);
    }
    Ok(())
}

/// Detections: a window of the run and one of its robots.
fn read_detections(path: &Path, facts: &Facts, reps: &mut [ReplicateData]) -> Result<(), ViewError> {
    let (_, rows) = csv_rows(path)?;
    for (i, row) in rows.iter().enumerate() {
        let line = i + 2;
        let rep: u64 = field(path, line, &row[0])?;
        let Some(r) = rep_index(reps, rep) else { continue };
        let (window, robot): (u64, u64) = (field(path, line, &row[1])?, field(path, line, &row[2])?);
        if window > facts.steps || robot >= facts.n {
            return Err(row_error(
                path,
                line,
                format!(
                    "window {window}, robot {robot}: allowed windows 0 to {} and robots 0 to {}",
                    facts.steps,
                    facts.n.saturating_sub(1)
                ),
            ));
        }
        for x in row.iter().skip(1) {
            reps[r].detections.push(field::<u64>(path, line, x)?.min(65535) as u16);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The viewer reads a run directory through the one scenario reader: its
    /// facts are those of the scenario `kilobee run` ran, defaults included.
    #[test]
    fn facts_are_the_scenario_run() {
        for level in ["quenched", "kilobots"] {
            let edits = [("replicates", 1.into()), ("time.steps", 5.into()), ("time.transient", 1.into())];
            let more = [("level", level.into()), ("record.trajectory_every", 1.into())];
            let scenario = Scenario::example().edit(edits.into_iter().chain(more)).unwrap();
            let dir = tempfile::tempdir().unwrap();
            let mut out = kilobee_run::output::OutputDir::create(dir.path()).unwrap();
            kilobee_run::files::write_run(&scenario, &mut out, &|| {}).unwrap();
            out.commit().unwrap();
            let read = facts(dir.path()).unwrap();
            assert_eq!(read, Facts::of(&scenario, "example.toml").unwrap());
            // Defaults come from the scenario, not from the viewer.
            let expect_r = if level == "quenched" { 6.5 } else { 7.0 };
            assert_eq!((read.r_int, read.n, read.every, read.arena_radius), (expect_r, 35, 1, 20.0));
        }
        let dir = tempfile::tempdir().unwrap();
        let e = facts(dir.path()).unwrap_err().to_string();
        assert!(e.contains("scenario.toml") && e.contains("kilobee run"), "{e}");
    }

    /// A run of groups shows every robot, and says which the camera counts.
    #[test]
    fn groups_and_their_camera_status_reach_the_page() {
        let text = r#"
level = "kilobots"
seed = 2
replicates = 1
[model]
lambda = 0.6
dance = "fixed"
sites = [ { quality = 3, discovery = 0.3 }, { quality = 4, discovery = 0.3 } ]
[time]
steps = 2
transient = 1
[arena]
radius = 12.0
[record]
trajectory_every = 400
[[group]]
name = "walkers"
count = 3
controller = "walk"
counted = false
[[group]]
count = 10
controller = "bee"
initial = [2, 4, 4]
"#;
        let scenario = Scenario::from_toml(text, "groups.toml", &kilobee_run::Overrides::default()).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let mut out = kilobee_run::output::OutputDir::create(dir.path()).unwrap();
        kilobee_run::files::write_run(&scenario, &mut out, &|| {}).unwrap();
        out.commit().unwrap();
        let replay = read(dir.path()).unwrap();
        let f = &replay.facts;
        assert_eq!((f.n, f.counted, f.k), (13, 10, 2));
        assert_eq!(f.states, ["f_0", "f_1", "f_2"]);
        assert!(!f.camera);
        let shown: Vec<(&str, u32, u32, bool)> =
            f.groups.iter().map(|g| (g.name.as_str(), g.first, g.count, g.counted)).collect();
        assert_eq!(shown, [("walkers", 0, 3, false), ("group 1", 3, 10, true)]);
        // Five frames of all 13 robots.
        assert_eq!(replay.replicates[0].led.len(), 5 * 13);
        // Without groups: no group listed, every robot counted.
        let example = Scenario::example().edit([("level", "kilobots".into())]).unwrap();
        let plain = Facts::of(&example, "example.toml").unwrap();
        assert!(plain.groups.is_empty() && plain.counted == plain.n);
    }

    /// A trajectory edited or damaged by hand is refused naming the file,
    /// the loop and the rule, not drawn.
    #[test]
    fn trajectories_that_cannot_be_the_run_are_refused() {
        let scenario = Scenario::example()
            .edit([
                ("level", "kilobots".into()),
                ("time.steps", 2.into()),
                ("time.transient", 1.into()),
                ("replicates", 1.into()),
                ("record.trajectory_every", 400.into()),
            ])
            .unwrap();
        let dir = tempfile::tempdir().unwrap();
        let mut out = kilobee_run::output::OutputDir::create(dir.path()).unwrap();
        kilobee_run::files::write_run(&scenario, &mut out, &|| {}).unwrap();
        out.commit().unwrap();
        let path = dir.path().join("trajectory.csv");
        let good = std::fs::read_to_string(&path).unwrap();
        read(dir.path()).unwrap();
        let second = good.lines().nth(2).unwrap().to_string();
        let fields: Vec<&str> = second.split(',').collect();
        for (edit, want) in [
            (format!("{},{},999,{}", fields[0], fields[1], fields[3..].join(",")), "robot 999: allowed ids 0 to 34"),
            (format!("{},{},{},1e6,0,0,red", fields[0], fields[1], fields[2]), "outside the arena of radius 20 cm"),
            (format!("{},{},{},NaN,0,0,red", fields[0], fields[1], fields[2]), "x NaN: allowed a finite number"),
        ] {
            std::fs::write(&path, good.replacen(&second, &edit, 1)).unwrap();
            let e = read(dir.path()).unwrap_err().to_string();
            assert!(e.contains("trajectory.csv") && e.contains(want), "{e}");
        }
        let off_grid = good.replace(",400,", ",401,");
        std::fs::write(&path, off_grid).unwrap();
        assert!(
            read(dir.path()).unwrap_err().to_string().contains("loop 401 of replicate 0: not on the recorded grid")
        );
        std::fs::write(&path, good.lines().next().unwrap()).unwrap();
        assert!(read(dir.path()).unwrap_err().to_string().contains("no rows after the header"));
    }

    /// The time series, contacts and detections beside a trajectory are
    /// checked row by row: a file cut while written, a missing or repeated
    /// step, fractions that do not sum to 1, links or detections of robots
    /// the run does not have are refused naming the file, the line and the rule.
    #[test]
    fn series_contacts_and_detections_that_cannot_be_the_run_are_refused() {
        let scenario = Scenario::example()
            .edit([
                ("level", "kilobots".into()),
                ("time.steps", 3.into()),
                ("time.transient", 1.into()),
                ("replicates", 1.into()),
                ("record.trajectory_every", 400.into()),
                ("record.contacts_delta_t", vec![400i64].into()),
            ])
            .unwrap();
        let dir = tempfile::tempdir().unwrap();
        let mut out = kilobee_run::output::OutputDir::create(dir.path()).unwrap();
        kilobee_run::files::write_run(&scenario, &mut out, &|| {}).unwrap();
        out.commit().unwrap();
        read(dir.path()).unwrap();
        let damage = |file: &str, edit: &dyn Fn(&str) -> String, want: &str| {
            let path = dir.path().join(file);
            let good = std::fs::read_to_string(&path).unwrap();
            std::fs::write(&path, edit(&good)).unwrap();
            let e = read(dir.path()).unwrap_err().to_string();
            std::fs::write(&path, &good).unwrap();
            assert!(e.contains(file) && e.contains(want), "{file}: {e}");
        };
        let ts = "timeseries.csv";
        // Cut in the middle of the last row, as a killed copy leaves it.
        damage(ts, &|t| t[..t.len() - 5].to_string(), ":5: the file ends in the middle of a row: truncated?");
        // Cut after a whole row: a step is missing.
        damage(ts, &|t| t.lines().take(4).map(|l| format!("{l}\n")).collect(), "has steps 0 to 2: the run has 0 to 3");
        damage(ts, &|t| t.replacen("0,1,", "0,2,", 1), ":3: replicate 0 step 2: allowed the next step, 1");
        damage(
            ts,
            &|t| {
                let mut lines: Vec<String> = t.lines().map(String::from).collect();
                lines[2] = "0,1,0.9,0.9,0.9".into();
                lines.join("\n") + "\n"
            },
            ":3: replicate 0 step 1: fractions sum to 2.7",
        );
        damage(ts, &|t| t.replacen("0,1,", "0,1,-", 1), "allowed a fraction in [0, 1]");
        let contacts = "contacts.csv";
        let swap_first = |t: &str, f: &dyn Fn(&[&str]) -> String| {
            let second = t.lines().nth(1).unwrap().to_string();
            let fields: Vec<&str> = second.split(',').collect();
            t.replacen(&second, &f(&fields), 1)
        };
        damage(
            contacts,
            &|t| swap_first(t, &|f| format!("{},{},{},999,{},{}", f[0], f[1], f[2], f[4], f[5])),
            ":2: link 999-",
        );
        damage(
            contacts,
            &|t| swap_first(t, &|f| format!("{},{},{},{},{},{}", f[0], f[1], f[2], f[3], f[3], f[5])),
            "two different robots",
        );
        damage(
            contacts,
            &|t| swap_first(t, &|f| format!("{},{},800,{}", f[0], f[1], f[3..].join(","))),
            "delta_t 800: allowed the recorded [400]",
        );
        damage(
            contacts,
            &|t| swap_first(t, &|f| format!("{},{},{},1e300", f[0], f[1], f[2..5].join(","))),
            "distance 1e300",
        );
        damage(
            contacts,
            &|t| swap_first(t, &|f| format!("{},9,{}", f[0], f[2..].join(","))),
            "window 9: allowed 0 to 3",
        );
        damage(
            "detections.csv",
            &|t| swap_first(t, &|f| format!("{},{},999,{}", f[0], f[1], f[3..].join(","))),
            ":2: window 0, robot 999: allowed windows 0 to 3 and robots 0 to 34",
        );
    }

    /// Groups with `counted = false` reach the page by name and ids; a run
    /// without a model shows counts per colour and has no sites.
    #[test]
    fn facts_name_uncounted_groups_and_camera_colours() {
        let text = r#"level = "kilobots"
[decision]
controller = "walk"
[[group]]
name = "beacon"
positions = [[0.0, 0.0]]
counted = false
[[group]]
name = "walkers"
count = 3
[[group]]
name = "relays"
count = 2
counted = false
"#;
        let s = Scenario::from_toml(text, "g.toml", &kilobee_run::Overrides::default()).unwrap();
        let f = Facts::of(&s, "g.toml").unwrap();
        assert_eq!((f.n, f.counted, f.k), (6, 3, 0));
        assert!(f.camera);
        assert_eq!(f.states, ["off", "red", "green", "blue", "white", "yellow", "magenta", "cyan"]);
        let shown: Vec<(&str, u32, u32, bool)> =
            f.groups.iter().map(|g| (g.name.as_str(), g.first, g.count, g.counted)).collect();
        assert_eq!(shown, [("beacon", 0, 1, false), ("walkers", 1, 3, true), ("relays", 4, 2, false)]);
    }
}
