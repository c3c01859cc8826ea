//! The scenario file: one TOML file drives every level.
//!
//! ```toml
//! level = "well-mixed"        # mean-field | well-mixed | quenched
//! seed = 7                    # default 1
//! replicates = 100            # default 1
//! [model]
//! lambda = 0.6                # required
//! dance = "geometric"         # or "fixed"; default "geometric"
//! sites = [ { quality = 7, discovery = 0.3 }, { quality = 10, discovery = 0.3 } ]
//! [swarm]
//! n = 35                      # default 35
//! initial = [5, 15, 15]       # agents in states 0, 1, .., k; default all uncommitted
//! engine = "counts"           # or "agents"; default "counts"
//! [time]
//! steps = 300                 # default 300
//! transient = 50              # default 50
//! [arena]                     # spatial levels
//! radius = 20.0               # cm, default 20; or `density` (per cm^2) and R follows from N
//! bot_diameter = 3.3          # cm, default 3.3
//! [network]
//! r_int = 6.5                 # cm, default 6.5 (quenched: neighbours closer than this)
//! # [arena] positions = "positions.csv": fixed x,y per agent (cm), relative to this file
//! ```
//!
//! The kilobots level adds `[robot]`, `[ir]`, `[walk]`, `[decision]`,
//! `[collision]` and `[record]` (see `kilobee_kilobots::params` for every field
//! and default); `time.steps` and `time.transient` then count decision windows.
//!
//! Unknown keys are errors. [`Scenario::to_toml`] writes the resolved scenario
//! (every default filled in, plus `kilobee_version`), which reads back to the
//! same scenario.

use kilobee_model::{Dance, Model, ParamError, Site, Swarm};
use std::path::Path;

use kilobee_kilobots::params::{CollisionParams, DecisionParams, IrParams, Params, RobotParams, WalkParams};
use kilobee_space::{Arena, Point};
use kilobee_swarm::well_mixed::{EngineKind, MAX_AGENTS};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Level of realism a run simulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Level {
    /// Galla's deterministic equations (one trajectory, no replicates).
    MeanField,
    /// N stochastic agents that all see the global fractions.
    WellMixed,
    /// N agents at fixed random positions that see their neighbours within r_int.
    Quenched,
    /// Emulated Kilobots that move, collide and exchange IR messages.
    Kilobots,
}

impl Level {
    pub fn name(self) -> &'static str {
        match self {
            Level::MeanField => "mean-field",
            Level::WellMixed => "well-mixed",
            Level::Quenched => "quenched",
            Level::Kilobots => "kilobots",
        }
    }

    /// The level of a name as [`Level::name`] writes it.
    pub fn parse(name: &str) -> Option<Level> {
        [Level::MeanField, Level::WellMixed, Level::Quenched, Level::Kilobots].into_iter().find(|l| l.name() == name)
    }
}

/// Largest replicate count a run accepts.
pub const MAX_REPLICATES: u64 = 10_000_000;
/// Largest step count a run accepts.
pub const MAX_STEPS: u64 = 1_000_000_000;
/// Largest swarm: fractions `n_j / N` stay exact in f64.
pub const MAX_N: u64 = 1 << 50;

/// Why a scenario could not be read.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ScenarioError {
    /// Malformed TOML, an unknown key or a value of the wrong type.
    #[error("{file}:{line}:{column}: {message}")]
    Syntax { file: String, line: usize, column: usize, message: String },
    /// A value outside its allowed range.
    #[error("{file}: {error}")]
    Param { file: String, error: ParamError },
    /// A C program (`decision.program`) that cannot be built or loaded.
    #[error("{file}: decision.program: {error}")]
    Program { file: String, error: kilobee_kilolib::KilolibError },
    /// A key or value problem found without a position in the file (for
    /// example in a sweep point).
    #[error("{file}: {message}")]
    Invalid { file: String, message: String },
}

/// Values given on the command line, which take precedence over the file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    pub level: Option<Level>,
    pub seed: Option<u64>,
    pub replicates: Option<u64>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileScenario {
    level: Option<Level>,
    seed: Option<u64>,
    replicates: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    kilobee_version: Option<String>,
    model: FileModel,
    #[serde(default)]
    swarm: FileSwarm,
    #[serde(default)]
    time: FileTime,
    #[serde(default)]
    arena: FileArena,
    #[serde(default)]
    network: FileNetwork,
    #[serde(default)]
    robot: RobotParams,
    #[serde(default)]
    ir: IrParams,
    #[serde(default)]
    walk: WalkParams,
    #[serde(default)]
    decision: DecisionParams,
    #[serde(default)]
    collision: CollisionParams,
    #[serde(default)]
    record: Record,
}

/// What a kilobots run records besides the fractions and detections.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Record {
    /// Write every robot's position, heading and LED every this many loops
    /// (`trajectory.csv`); 0 = no trajectory. Default 0. At the quenched
    /// level: every agent's position and state every this many steps.
    pub trajectory_every: u64,
    /// Time-integrated contact networks of each window for these Delta_t
    /// (loops, 0 = snapshot at the window end) in `contacts.csv`. Default none.
    pub contacts_delta_t: Vec<u64>,
    /// Contacts are recorded up to this distance, cm. Default 12.
    pub contacts_r_max: f64,
}

impl Default for Record {
    fn default() -> Self {
        Record { trajectory_every: 0, contacts_delta_t: Vec::new(), contacts_r_max: 12.0 }
    }
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileArena {
    #[serde(skip_serializing_if = "Option::is_none")]
    radius: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    density: Option<f64>,
    bot_diameter: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    positions: Option<String>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileNetwork {
    r_int: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileModel {
    lambda: f64,
    dance: Option<Dance>,
    sites: Vec<FileSite>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSite {
    quality: f64,
    discovery: f64,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSwarm {
    n: Option<u64>,
    initial: Option<Vec<u64>>,
    engine: Option<EngineKind>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileTime {
    steps: Option<u64>,
    transient: Option<u64>,
}

/// A validated scenario with every default resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub level: Level,
    pub seed: u64,
    /// Replicates to run (mean field always runs one trajectory).
    pub replicates: u64,
    pub model: Model,
    pub swarm: Swarm,
    pub engine: EngineKind,
    /// Steps after the initial state: the run records steps 0..=steps.
    pub steps: u64,
    /// Steps before `transient` are left out of the stationary statistics.
    pub transient: u64,
    /// The arena of the spatial levels.
    pub arena: Arena,
    /// Interaction radius of the quenched level (cm).
    pub r_int: f64,
    /// Positions given in a file (every replicate uses them), or random ones.
    pub positions: Option<Positions>,
    /// Emulator parameters (kilobots level).
    pub kilobots: Params,
    /// Optional recordings of the kilobots level.
    pub record: Record,
    /// The compiled C program of `decision.controller = "c"` at the kilobots level.
    pub program: Option<CProgram>,
}

/// A C program built and loaded for the robots.
#[derive(Clone)]
pub struct CProgram {
    /// Its files, as absolute paths.
    pub files: Vec<std::path::PathBuf>,
    pub program: std::sync::Arc<kilobee_kilolib::program::Program>,
}

impl PartialEq for CProgram {
    fn eq(&self, other: &Self) -> bool {
        self.files == other.files
    }
}

impl std::fmt::Debug for CProgram {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CProgram").field("files", &self.files).finish_non_exhaustive()
    }
}

/// Agent positions read from a CSV file with columns `x,y` (cm from the arena
/// centre), one row per agent in agent order.
#[derive(Debug, Clone, PartialEq)]
pub struct Positions {
    /// The file, as an absolute path when it could be resolved.
    pub path: String,
    pub points: Vec<Point>,
}

fn read_positions(path: &Path) -> Result<Vec<Point>, ParamError> {
    #[derive(Deserialize)]
    struct Row {
        x: f64,
        y: f64,
    }
    let field = "arena.positions";
    let shown = path.display().to_string();
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| ParamError::new(field, &shown, format!("a readable CSV file with columns x,y ({e})")))?;
    let mut points = Vec::new();
    for (i, row) in reader.deserialize::<Row>().enumerate() {
        let row = row
            .map_err(|e| ParamError::new(format!("{field} row {}", i + 1), &shown, format!("two numbers x,y ({e})")))?;
        points.push([row.x, row.y]);
    }
    Ok(points)
}

pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(before.len(), |i| before.len() - i - 1) + 1;
    (line, column)
}

impl Scenario {
    /// Parses and validates a scenario; `file` names it in error messages.
    ///
    /// # Errors
    ///
    /// [`ScenarioError::Syntax`] with line and column for malformed TOML,
    /// unknown keys and wrong types; [`ScenarioError::Param`] naming the field,
    /// value and allowed range for values out of range.
    pub fn from_toml(text: &str, file: &str, overrides: &Overrides) -> Result<Self, ScenarioError> {
        let raw: FileScenario = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map_or((1, 1), |s| line_column(text, s.start));
            ScenarioError::Syntax { file: file.to_string(), line, column, message: e.message().trim().to_string() }
        })?;
        let dir = Path::new(file).parent().unwrap_or(Path::new("."));
        Self::resolve(raw, overrides, dir)
            .map_err(|error| ScenarioError::Param { file: file.to_string(), error })?
            .with_program(file, dir)
    }

    /// Makes `decision.program`'s paths absolute and, at the kilobots level
    /// with `controller = "c"`, builds and loads the program.
    fn with_program(mut self, file: &str, dir: &Path) -> Result<Self, ScenarioError> {
        use kilobee_kilobots::params::{ControllerKind, ProgramFiles};
        let files: Vec<std::path::PathBuf> = self
            .kilobots
            .decision
            .program
            .files()
            .iter()
            .map(|f| {
                let p = dir.join(f);
                std::fs::canonicalize(&p).unwrap_or(p)
            })
            .collect();
        if !files.is_empty() {
            let shown: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
            self.kilobots.decision.program = ProgramFiles::Many(shown);
        }
        if self.level == Level::Kilobots && self.kilobots.decision.controller == ControllerKind::C {
            let defines = self.kilobots.decision.defines.iter().map(|(k, v)| (k.clone(), v.render())).collect();
            let source = kilobee_kilolib::compile::Source { files: files.clone(), defines };
            let program = kilobee_kilolib::compile::build(&source)
                .and_then(|lib| kilobee_kilolib::program::Program::load(&lib))
                .map_err(|error| ScenarioError::Program { file: file.to_string(), error })?;
            self.program = Some(CProgram { files, program });
        }
        Ok(self)
    }

    /// Parses and validates a scenario given as a TOML table (a sweep point);
    /// `file` names it in messages and locates relative paths.
    ///
    /// # Errors
    ///
    /// [`ScenarioError::Invalid`] for unknown keys and wrong types,
    /// [`ScenarioError::Param`] for values out of range.
    pub fn from_table(table: toml::Table, file: &str, overrides: &Overrides) -> Result<Self, ScenarioError> {
        let raw: FileScenario = toml::Value::Table(table).try_into().map_err(|e: toml::de::Error| {
            ScenarioError::Invalid { file: file.to_string(), message: e.message().trim().to_string() }
        })?;
        let dir = Path::new(file).parent().unwrap_or(Path::new("."));
        Self::resolve(raw, overrides, dir)
            .map_err(|error| ScenarioError::Param { file: file.to_string(), error })?
            .with_program(file, dir)
    }

    fn resolve(raw: FileScenario, overrides: &Overrides, dir: &Path) -> Result<Self, ParamError> {
        let dance = raw.model.dance.unwrap_or(Dance::Geometric);
        let sites = raw.model.sites.iter().map(|s| Site::new(s.quality, s.discovery)).collect();
        let model = Model::new(sites, raw.model.lambda, dance)?;
        let replicates = overrides.replicates.or(raw.replicates).unwrap_or(1);
        if !(1..=MAX_REPLICATES).contains(&replicates) {
            return Err(ParamError::new("replicates", replicates, format!("[1, {MAX_REPLICATES}]")));
        }
        let n = raw.swarm.n.unwrap_or(35);
        if !(1..=MAX_N).contains(&n) {
            return Err(ParamError::new("swarm.n", n, format!("[1, {MAX_N}]")));
        }
        let swarm = match raw.swarm.initial {
            Some(initial) => Swarm::new(n, initial, model.k())?,
            None => Swarm::uncommitted(n, model.k())?,
        };
        let engine = raw.swarm.engine.unwrap_or_default();
        if engine == EngineKind::Agents && n > MAX_AGENTS {
            return Err(ParamError::new(
                "swarm.n",
                n,
                format!("[1, {MAX_AGENTS}] with swarm.engine = \"agents\" (\"counts\" has no such limit)"),
            ));
        }
        let steps = raw.time.steps.unwrap_or(300);
        if !(1..=MAX_STEPS).contains(&steps) {
            return Err(ParamError::new("time.steps", steps, format!("[1, {MAX_STEPS}]")));
        }
        let transient = raw.time.transient.unwrap_or(50.min(steps));
        if transient > steps {
            return Err(ParamError::new("time.transient", transient, format!("[0, time.steps = {steps}]")));
        }
        let d = raw.arena.bot_diameter.unwrap_or(3.3);
        let arena = match (raw.arena.radius, raw.arena.density) {
            (Some(_), Some(density)) => {
                return Err(ParamError::new(
                    "arena.density",
                    density,
                    "unset when arena.radius is given (give one of the two)",
                ));
            }
            (_, Some(density)) => Arena::with_density(n, density, d)?,
            (radius, None) => Arena::new(radius.unwrap_or(20.0), d)?,
        };
        let positions = match &raw.arena.positions {
            None => None,
            Some(given) => {
                let path = dir.join(given);
                let points = read_positions(&path)?;
                arena.validate(&points, n, "arena.positions")?;
                let path = std::fs::canonicalize(&path).unwrap_or(path).display().to_string();
                Some(Positions { path, points })
            }
        };
        let r_int = raw.network.r_int.unwrap_or(6.5);
        if !(r_int.is_finite() && r_int >= 0.0) {
            return Err(ParamError::new("network.r_int", r_int, "a finite number >= 0 (cm)"));
        }
        let level = overrides.level.or(raw.level).unwrap_or(Level::WellMixed);
        let kilobots =
            Params { robot: raw.robot, ir: raw.ir, walk: raw.walk, decision: raw.decision, collision: raw.collision };
        kilobots.validate()?;
        let record = raw.record.clone();
        if record.trajectory_every > 100_000_000 {
            return Err(ParamError::new("record.trajectory_every", record.trajectory_every, "[0, 10^8] loops"));
        }
        if let Some(&dt) = record.contacts_delta_t.iter().find(|&&dt| dt > kilobots.decision.window) {
            return Err(ParamError::new(
                "record.contacts_delta_t",
                dt,
                format!("[0, decision.window = {}] loops", kilobots.decision.window),
            ));
        }
        if !(record.contacts_r_max.is_finite() && record.contacts_r_max > 0.0) {
            return Err(ParamError::new("record.contacts_r_max", record.contacts_r_max, "a finite number > 0 (cm)"));
        }
        if level == Level::Kilobots {
            if n > u32::MAX as u64 / 2 {
                return Err(ParamError::new("swarm.n", n, "at most 2^31 robots"));
            }
            if steps.saturating_mul(kilobots.decision.window) > 1 << 40 {
                return Err(ParamError::new(
                    "time.steps",
                    steps,
                    "at most 2^40 loops in all (steps x decision.window)",
                ));
            }
        }
        if matches!(level, Level::Quenched | Level::Kilobots) && positions.is_none() {
            let fraction = n as f64 * (0.5 * d).powi(2) / arena.radius().powi(2);
            if fraction > kilobee_space::arena::RSA_JAMMING {
                return Err(ParamError::new(
                    "swarm.n",
                    n,
                    format!(
                        "at most {} discs of diameter {d} cm in an arena of radius {} cm (random packing covers at most {})",
                        (kilobee_space::arena::RSA_JAMMING * arena.radius().powi(2) / (0.5 * d).powi(2)).floor(),
                        arena.radius(),
                        kilobee_space::arena::RSA_JAMMING
                    ),
                ));
            }
            if n > u32::MAX as u64 / 2 {
                return Err(ParamError::new("swarm.n", n, "at most 2^31 agents at the quenched level"));
            }
        }
        let seed = overrides.seed.or(raw.seed).unwrap_or(1);
        if seed > i64::MAX as u64 {
            // TOML integers are i64: a larger seed could not be written back.
            return Err(ParamError::new("seed", seed, format!("[0, {}]", i64::MAX)));
        }
        Ok(Scenario {
            level,
            arena,
            r_int,
            positions,
            kilobots,
            record,
            program: None,
            seed,
            replicates,
            model,
            swarm,
            engine,
            steps,
            transient,
        })
    }

    /// Replicates actually run: mean field is deterministic and runs once.
    pub fn effective_replicates(&self) -> u64 {
        match self.level {
            Level::MeanField => 1,
            Level::WellMixed | Level::Quenched | Level::Kilobots => self.replicates,
        }
    }

    /// The resolved scenario as TOML, with the kilobee version.
    pub fn to_toml(&self) -> String {
        let raw = FileScenario {
            level: Some(self.level),
            seed: Some(self.seed),
            replicates: Some(self.replicates),
            kilobee_version: Some(crate::VERSION.to_string()),
            model: FileModel {
                lambda: self.model.lambda(),
                dance: Some(self.model.dance()),
                sites: self
                    .model
                    .sites()
                    .iter()
                    .map(|s| FileSite { quality: s.quality, discovery: s.discovery })
                    .collect(),
            },
            swarm: FileSwarm {
                n: Some(self.swarm.n()),
                initial: Some(self.swarm.initial().to_vec()),
                engine: Some(self.engine),
            },
            time: FileTime { steps: Some(self.steps), transient: Some(self.transient) },
            arena: FileArena {
                radius: Some(self.arena.radius()),
                density: None,
                bot_diameter: Some(self.arena.bot_diameter()),
                positions: self.positions.as_ref().map(|p| p.path.clone()),
            },
            network: FileNetwork { r_int: Some(self.r_int) },
            robot: self.kilobots.robot,
            ir: self.kilobots.ir,
            walk: self.kilobots.walk,
            decision: self.kilobots.decision.clone(),
            collision: self.kilobots.collision,
            record: self.record.clone(),
        };
        toml::to_string(&raw).expect("a scenario always serialises")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const STUDY: &str = r#"
level = "well-mixed"
seed = 7
replicates = 100
[model]
lambda = 0.6
dance = "geometric"
sites = [ { quality = 7, discovery = 0.3 }, { quality = 10, discovery = 0.3 } ]
[swarm]
n = 35
initial = [5, 15, 15]
[time]
steps = 300
transient = 50
"#;

    fn parse(text: &str) -> Result<Scenario, ScenarioError> {
        Scenario::from_toml(text, "s.toml", &Overrides::default())
    }

    #[test]
    fn study_scenario_and_round_trip() {
        let s = parse(STUDY).unwrap();
        assert_eq!(s.replicates, 100);
        assert_eq!(s.swarm.initial(), &[5, 15, 15]);
        assert_eq!(s.engine, EngineKind::Counts);
        let again = parse(&s.to_toml()).unwrap();
        assert_eq!(again, s);
        assert!(s.to_toml().contains("kilobee_version"));
    }

    #[test]
    fn defaults() {
        let s = parse("[model]\nlambda = 0.5\nsites = [{ quality = 7, discovery = 0.3 }]\n").unwrap();
        assert_eq!((s.level, s.seed, s.replicates, s.steps, s.transient), (Level::WellMixed, 1, 1, 300, 50));
        assert_eq!(s.swarm.initial(), &[35, 0]);
        assert_eq!(s.model.dance(), Dance::Geometric);
    }

    #[test]
    fn overrides_win() {
        let o = Overrides { level: Some(Level::MeanField), seed: Some(9), replicates: Some(3) };
        let s = Scenario::from_toml(STUDY, "s.toml", &o).unwrap();
        assert_eq!((s.level, s.seed, s.replicates), (Level::MeanField, 9, 3));
        assert_eq!(s.effective_replicates(), 1);
        let o = Overrides { replicates: Some(0), ..Overrides::default() };
        let e = Scenario::from_toml(STUDY, "s.toml", &o).unwrap_err();
        assert_eq!(e.to_string(), "s.toml: replicates = 0: allowed [1, 10000000]");
        // Seeds stay within what scenario.toml can hold.
        let o = Overrides { seed: Some(u64::MAX), ..Overrides::default() };
        let e = Scenario::from_toml(STUDY, "s.toml", &o).unwrap_err();
        assert_eq!(e.to_string(), "s.toml: seed = 18446744073709551615: allowed [0, 9223372036854775807]");
    }

    #[test]
    fn syntax_errors_point_at_the_line() {
        let e = parse("level = \"well-mixed\"\n[model]\nlambda = \n").unwrap_err();
        let ScenarioError::Syntax { line, .. } = e else { panic!("{e}") };
        assert_eq!(line, 3);
        let e = parse(&STUDY.replace("n = 35", "n = 35\ncolour = 3")).unwrap_err();
        assert!(e.to_string().contains("s.toml:11:") && e.to_string().contains("colour"), "{e}");
        let e = parse(&STUDY.replace("\"well-mixed\"", "\"quantum\"")).unwrap_err();
        assert!(e.to_string().contains("s.toml:2:") && e.to_string().contains("mean-field"), "{e}");
        let e = parse(&STUDY.replace("lambda = 0.6", "lambda = \"high\"")).unwrap_err();
        assert!(e.to_string().contains("s.toml:6:"), "{e}");
        assert!(!e.to_string().contains('\n'), "one line: {e}");
    }

    #[test]
    fn positions_from_a_file() {
        let dir = std::env::temp_dir().join(format!("kilobee-positions-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("pos.csv"), "x,y\n0,0\n3.3,0\n0,5\n").unwrap();
        std::fs::write(dir.join("bad.csv"), "x,y\n0,0\n1,0\n0,5\n").unwrap();
        let text = "level = \"quenched\"\n[model]\nlambda = 0.5\nsites = [{ quality = 7, discovery = 0.3 }]\n[swarm]\nn = 3\n[arena]\npositions = \"pos.csv\"\n";
        let file = dir.join("s.toml");
        let s = Scenario::from_toml(text, file.to_str().unwrap(), &Overrides::default()).unwrap();
        assert_eq!(s.positions.as_ref().unwrap().points, vec![[0.0, 0.0], [3.3, 0.0], [0.0, 5.0]]);
        // The resolved scenario names the file by an absolute path and reads back.
        let again = Scenario::from_toml(&s.to_toml(), "/elsewhere/s.toml", &Overrides::default()).unwrap();
        assert_eq!(again.positions, s.positions);
        let e = Scenario::from_toml(&text.replace("pos.csv", "bad.csv"), file.to_str().unwrap(), &Overrides::default());
        assert!(e.unwrap_err().to_string().contains("arena.positions rows 1 and 2"));
        let e = Scenario::from_toml(&text.replace("n = 3", "n = 4"), file.to_str().unwrap(), &Overrides::default());
        assert!(e.unwrap_err().to_string().contains("exactly swarm.n = 4"));
        let e =
            Scenario::from_toml(&text.replace("pos.csv", "missing.csv"), file.to_str().unwrap(), &Overrides::default());
        assert!(e.unwrap_err().to_string().contains("arena.positions"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn range_errors_name_the_field() {
        let cases = [
            ("lambda = 0.6", "lambda = 1.6", "model.lambda = 1.6"),
            ("quality = 7,", "quality = 0,", "model.sites.0.quality = 0"),
            ("initial = [5, 15, 15]", "initial = [5, 15, 16]", "swarm.initial = [5, 15, 16]"),
            ("transient = 50", "transient = 500", "time.transient = 500"),
            ("steps = 300", "steps = 0", "time.steps = 0"),
            ("n = 35", "n = 0", "swarm.n = 0"),
        ];
        for (from, to, expect) in cases {
            let e = parse(&STUDY.replace(from, to)).unwrap_err();
            assert!(matches!(e, ScenarioError::Param { .. }), "{e}");
            assert!(e.to_string().contains(expect), "{e}");
        }
        let fixed = STUDY.replace("\"geometric\"", "\"fixed\"").replace("quality = 7,", "quality = 7.5,");
        assert!(parse(&fixed).unwrap_err().to_string().contains("whole number"));
        let huge = STUDY.replace("n = 35", "n = 2000000000").replace("initial = [5, 15, 15]", "engine = \"agents\"");
        assert!(parse(&huge).unwrap_err().to_string().contains("swarm.engine"));
    }
}
