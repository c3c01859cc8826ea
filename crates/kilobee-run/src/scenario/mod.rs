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
//! It also takes robot groups (`[[group]]`, see [`Group`]), C defines tied to
//! scenario values ([`tie`]), and no `[model]` when no robot runs the bee
//! rule: the run then counts robots per LED colour.
//!
//! Unknown keys are errors. [`Scenario::to_toml`] writes the resolved scenario
//! (every default filled in, plus `kilobee_version`), which reads back to the
//! same scenario.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

pub use kilobee_kilobots::params::LedStates;
use kilobee_kilobots::params::{ControllerKind, Params};
use kilobee_kilolib::compile::Source;
use kilobee_kilolib::program::Program;
use kilobee_model::{Model, ParamError, Swarm};
use kilobee_space::Arena;
use kilobee_swarm::well_mixed::EngineKind;
use serde::{Deserialize, Serialize};
use thiserror::Error;

mod edit;
mod file;
mod group;
mod paths;
mod positions;
mod reads;
mod shape;
pub mod tie;
mod validate;

pub use edit::{parse_assignment, set_path, set_paths};
pub use group::Group;
pub use positions::Positions;

use file::{FileArena, FileModel, FileNetwork, FileScenario, FileSite, FileSwarm, FileTime, Seed};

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
    /// The level's name in scenario files and on the command line.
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

    /// Whether agents have positions (quenched and kilobots).
    pub fn is_spatial(self) -> bool {
        matches!(self, Level::Quenched | Level::Kilobots)
    }
}

/// The study's two-site swarm, well mixed: q = 7 and 10, discovery 0.3 each,
/// lambda = 0.6, N = 35 starting 5 / 15 / 15. The one scenario examples and
/// tests start from ([`Scenario::example`]), changed with [`Scenario::edit`].
pub const EXAMPLE: &str = r#"level = "well-mixed"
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
    Syntax {
        /// The file, as named by the caller.
        file: String,
        /// Line of the problem, from 1.
        line: usize,
        /// Column of the problem, from 1.
        column: usize,
        /// What the TOML reader found.
        message: String,
    },
    /// A value outside its allowed range.
    #[error("{file}: {error}")]
    Param {
        /// The file, as named by the caller.
        file: String,
        /// The field, its value and the allowed range.
        error: ParamError,
    },
    /// A C program (`decision.program`) that cannot be built or loaded.
    #[error("{file}: decision.program: {error}")]
    Program {
        /// The scenario file.
        file: String,
        /// What the compiler or loader reported.
        error: kilobee_kilolib::KilolibError,
    },
    /// A key or value problem found without a position in the file (for
    /// example in a sweep point or an edit).
    #[error("{file}: {message}")]
    Invalid {
        /// The file, as named by the caller.
        file: String,
        /// What is wrong, naming the key.
        message: String,
    },
    /// A file that could not be read (a run directory's scenario.toml).
    #[error("{file}: {message}")]
    Read {
        /// The file.
        file: String,
        /// Why it could not be read.
        message: String,
    },
}

/// Values given on the command line, which take precedence over the file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    /// `--level`: the level to run instead of the file's.
    pub level: Option<Level>,
    /// `--seed`: the seed instead of the file's.
    pub seed: Option<u64>,
    /// `--replicates`: the replicate count instead of the file's.
    pub replicates: Option<u64>,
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

/// Which recordings a scenario's level makes, besides the fractions: the one
/// place that decides it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Recordings {
    /// Per-robot detections of each window (kilobots).
    pub detections: bool,
    /// Positions and LEDs (kilobots and quenched, `record.trajectory_every > 0`).
    pub trajectory: bool,
    /// Time-integrated contact networks (kilobots, `record.contacts_delta_t`).
    pub contacts: bool,
    /// The lines robots printed (kilobots with a C program: only C programs
    /// print, so the files of the Rust controllers stay as they are).
    pub serial: bool,
    /// Kilombo's `botinfo` text of every robot at each trajectory frame
    /// (kilobots with a C program and a trajectory).
    pub botinfo: bool,
}

/// A validated scenario with every default resolved.
///
/// Fields are read through accessors; changes go through [`Scenario::edit`]
/// (or [`Scenario::with_seed`]), which validate again. Reading a scenario
/// does no compilation: a C program is built and attached by
/// [`crate::program::load`] before a run.
#[derive(Debug, Clone)]
pub struct Scenario {
    level: Level,
    seed: u64,
    replicates: u64,
    model: Option<Model>,
    swarm: Swarm,
    engine: EngineKind,
    steps: u64,
    transient: u64,
    arena: Arena,
    r_int: f64,
    positions: Option<Positions>,
    kilobots: Params,
    record: Record,
    /// Whether the file lists `[[group]]` tables (else one implicit group).
    grouped: bool,
    /// The robot groups, in id order; one implicit group without `[[group]]`.
    groups: Vec<Group>,
    /// The file it was read from, for messages.
    origin: String,
    /// Each group's loaded C program, attached by [`crate::program::load`];
    /// not part of the scenario's value.
    programs: Vec<Option<Arc<Program>>>,
    /// SHA-256 of each C program file as read now, by absolute path: what
    /// [`Scenario::to_toml`] records; not part of the scenario's value.
    program_sha256: BTreeMap<String, String>,
    /// The SHA-256 the file recorded (`[program_sha256]`), if any.
    recorded_sha256: BTreeMap<String, String>,
}

impl PartialEq for Scenario {
    /// Equal values; where they were read from and whether a program is
    /// attached do not count.
    fn eq(&self, o: &Self) -> bool {
        (self.level, self.seed, self.replicates, &self.model, &self.swarm, self.engine, self.steps, self.transient)
            == (o.level, o.seed, o.replicates, &o.model, &o.swarm, o.engine, o.steps, o.transient)
            && (&self.arena, self.r_int, &self.positions, &self.kilobots, &self.record)
                == (&o.arena, o.r_int, &o.positions, &o.kilobots, &o.record)
            && (self.grouped, &self.groups) == (o.grouped, &o.groups)
    }
}

/// The (line, column) of byte `offset` in `text`, both from 1.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(before.len(), |i| before.len() - i - 1) + 1;
    (line, column)
}

/// `text` as a TOML table, with a syntax error located in `file`.
pub(crate) fn parse_table(text: &str, file: &str) -> Result<toml::Table, ScenarioError> {
    toml::from_str(text).map_err(|e| syntax(text, file, &e))
}

fn syntax(text: &str, file: &str, e: &toml::de::Error) -> ScenarioError {
    let (line, column) = e.span().map_or((1, 1), |s| line_column(text, s.start));
    ScenarioError::Syntax { file: file.to_string(), line, column, message: shape::plain(e.message().trim()) }
}

/// `text` in the file's layout, an error located in `file`: its tables
/// checked to be tables first ([`shape`]), then read with serde (again,
/// for the line and column of what serde refuses).
fn read_raw(text: &str, file: &str) -> Result<FileScenario, ScenarioError> {
    shape::check(&parse_table(text, file)?, file)?;
    toml::from_str(text).map_err(|e| syntax(text, file, &e))
}

impl Scenario {
    /// Parses and validates a scenario; `file` names it in error messages and
    /// locates relative paths. Nothing is compiled or loaded.
    ///
    /// # Errors
    ///
    /// [`ScenarioError::Syntax`] with line and column for malformed TOML,
    /// unknown keys and wrong types; [`ScenarioError::Param`] naming the field,
    /// value and allowed range for values out of range.
    pub fn from_toml(text: &str, file: &str, overrides: &Overrides) -> Result<Self, ScenarioError> {
        Self::from_raw(read_raw(text, file)?, file, overrides)
    }

    /// Parses and validates a scenario given as a TOML table (a sweep point);
    /// `file` names it in messages and locates relative paths.
    ///
    /// # Errors
    ///
    /// [`ScenarioError::Invalid`] for unknown keys and wrong types,
    /// [`ScenarioError::Param`] for values out of range.
    pub fn from_table(table: toml::Table, file: &str, overrides: &Overrides) -> Result<Self, ScenarioError> {
        shape::check(&table, file)?;
        let raw: FileScenario = toml::Value::Table(table).try_into().map_err(|e: toml::de::Error| {
            ScenarioError::Invalid { file: file.to_string(), message: shape::plain(e.message().trim()) }
        })?;
        Self::from_raw(raw, file, overrides)
    }

    /// Reads `path` as a scenario file.
    ///
    /// # Errors
    ///
    /// [`ScenarioError::Read`] when the file cannot be read, otherwise as
    /// [`Scenario::from_toml`].
    pub fn from_file(path: &Path, overrides: &Overrides) -> Result<Self, ScenarioError> {
        let file = path.display().to_string();
        let text = kilobee_format::input::read_to_string(path)
            .map_err(|e| ScenarioError::Read { file: file.clone(), message: e.to_string() })?;
        Self::from_toml(&text, &file, overrides)
    }

    /// The scenario of a run's output directory (`DIR/scenario.toml`, as
    /// `kilobee run` wrote it): what the viewer, render and count read.
    ///
    /// # Errors
    ///
    /// [`ScenarioError::Read`] when there is no such file (naming
    /// `kilobee run`), otherwise as [`Scenario::from_toml`].
    pub fn from_run_dir(dir: &Path) -> Result<Self, ScenarioError> {
        let path = dir.join("scenario.toml");
        let file = path.display().to_string();
        let text = kilobee_format::input::read_to_string(&path).map_err(|e| ScenarioError::Read {
            file: file.clone(),
            message: format!("{e} (an output directory of `kilobee run` has one)"),
        })?;
        Self::from_toml(&text, &file, &Overrides::default())
    }

    fn from_raw(mut raw: FileScenario, file: &str, overrides: &Overrides) -> Result<Self, ScenarioError> {
        let dir = Path::new(file).parent().unwrap_or(Path::new("."));
        let param = |error| ScenarioError::Param { file: file.to_string(), error };
        let recorded = std::mem::take(&mut raw.program_sha256);
        let mut s = validate::resolve(raw, overrides, dir).map_err(param)?;
        paths::absolute_program_files(&mut s.kilobots.decision.program, dir);
        for g in &mut s.groups {
            paths::absolute_program_files(&mut g.program, dir);
        }
        s.render_sources().map_err(param)?;
        s.programs = vec![None; s.groups.len()];
        s.origin = file.to_string();
        s.program_sha256 = paths::program_sha256(&s);
        s.recorded_sha256 = recorded;
        Ok(s)
    }

    /// Each C group's source, its tied defines evaluated in this scenario.
    fn render_sources(&mut self) -> Result<(), ParamError> {
        let table = self.to_table();
        let kilobots = self.level == Level::Kilobots;
        for (g, group) in self.groups.iter_mut().enumerate() {
            if !(kilobots && group.controller == ControllerKind::C) {
                continue;
            }
            let mut defines = Vec::with_capacity(group.defines.len());
            for (name, define) in &group.defines {
                let field = || match self.grouped {
                    true => format!("group.{g}.defines.{name}"),
                    false => format!("decision.defines.{name}"),
                };
                let value = match tie::parse(define).map_err(|m| ParamError::new(field(), define.render(), m))? {
                    None => define.render(),
                    Some(t) => {
                        tie::evaluate(&t, &table).map_err(|m| ParamError::new(field(), define.render(), m))?.to_string()
                    }
                };
                defines.push((name.clone(), value));
            }
            let files = group.program.files().into_iter().map(Into::into).collect();
            group.source = Some(Source { files, defines });
        }
        Ok(())
    }

    /// This scenario with the value at each dotted path (`model.lambda`,
    /// `model.sites.0.discovery`, `record.trajectory_every`, ...) replaced,
    /// validated again as a whole. Any attached program is dropped when the
    /// program's files or defines change.
    ///
    /// # Errors
    ///
    /// [`ScenarioError::Invalid`] naming a path that does not fit the file's
    /// layout, otherwise as [`Scenario::from_table`].
    pub fn edit<'a>(&self, edits: impl IntoIterator<Item = (&'a str, toml::Value)>) -> Result<Self, ScenarioError> {
        let mut table = self.to_table();
        for (path, value) in edits {
            set_path(&mut table, path, value)
                .map_err(|m| ScenarioError::Invalid { file: self.origin.clone(), message: format!("{path}: {m}") })?;
        }
        let mut s = Self::from_table(table, &self.origin, &Overrides::default())?;
        for (g, program) in s.programs.iter_mut().enumerate() {
            if s.groups[g].source.is_some() && self.groups.get(g).map(|o| &o.source) == Some(&s.groups[g].source) {
                *program = self.programs[g].clone();
            }
        }
        Ok(s)
    }

    /// [`EXAMPLE`], read.
    ///
    /// ```
    /// let s = kilobee_run::Scenario::example().edit([("model.lambda", 0.3.into())])?;
    /// assert_eq!((s.model().map(|m| m.lambda()), s.swarm().n()), (Some(0.3), 35));
    /// # Ok::<(), kilobee_run::ScenarioError>(())
    /// ```
    pub fn example() -> Self {
        Self::from_toml(EXAMPLE, "example.toml", &Overrides::default()).expect("the example scenario is valid")
    }

    /// This scenario with another seed (any u64: derived seeds of sweep
    /// points and study runs use the whole range).
    pub fn with_seed(&self, seed: u64) -> Self {
        Scenario { seed, ..self.clone() }
    }

    /// The level simulated.
    pub fn level(&self) -> Level {
        self.level
    }
    /// The seed every random stream of the run derives from.
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// Replicates asked for (mean field always runs one trajectory: see
    /// [`Scenario::effective_replicates`]).
    pub fn replicates(&self) -> u64 {
        self.replicates
    }
    /// Sites, lambda and the dance variant; `None` for a kilobots-level
    /// scenario without `[model]`, whose robots are counted by LED colour.
    pub fn model(&self) -> Option<&Model> {
        self.model.as_ref()
    }
    /// The model of a scenario that has one: every level but kilobots, and
    /// the kilobots level whenever a robot runs the bee rule (validation
    /// refuses the others without one).
    ///
    /// # Panics
    ///
    /// For a kilobots-level scenario without `[model]`.
    pub(crate) fn rule(&self) -> &Model {
        self.model.as_ref().expect("validated: a scenario that runs the decision rule has a model")
    }
    /// The counted robots and their initial states (every robot without
    /// `[[group]]` tables; without a model, all in state 0).
    pub fn swarm(&self) -> &Swarm {
        &self.swarm
    }
    /// Observed states per window: `k + 1` with a model, else the 8 camera
    /// colours ([`Scenario::state_names`]).
    pub fn states(&self) -> usize {
        self.swarm.initial().len()
    }
    /// The observed states' names: `f_0..f_k` with a model, else the camera
    /// colours (off, red, green, blue, white, yellow, magenta, cyan).
    pub fn state_names(&self) -> Vec<String> {
        match &self.model {
            Some(m) => (0..=m.k()).map(|j| format!("f_{j}")).collect(),
            None => kilobee_kilobots::params::LedStates::default().named().iter().map(|c| c.0.to_string()).collect(),
        }
    }
    /// Every robot, counted or not.
    pub fn robots(&self) -> u64 {
        self.groups.iter().map(Group::count).sum()
    }
    /// The robot groups in id order: the file's `[[group]]` tables, or one
    /// implicit group of the whole swarm.
    pub fn groups(&self) -> &[Group] {
        &self.groups
    }
    /// Whether the file lists `[[group]]` tables (false: the one implicit
    /// group, run exactly as a swarm without groups).
    pub fn has_groups(&self) -> bool {
        self.grouped
    }
    /// Whether each robot, by id, is counted by the camera; `None` when all are.
    pub fn counted(&self) -> Option<Vec<bool>> {
        self.groups
            .iter()
            .any(|g| !g.counted)
            .then(|| self.groups.iter().flat_map(|g| std::iter::repeat_n(g.counted, g.count() as usize)).collect())
    }
    /// Group `g`'s C program source (kilobots level, controller `c`), with
    /// every define rendered.
    pub fn group_source(&self, g: usize) -> Option<&Source> {
        self.groups.get(g).and_then(|g| g.source.as_ref())
    }
    /// Group `g`'s loaded C program, once [`crate::program::load`] attached it.
    pub fn group_program(&self, g: usize) -> Option<&Arc<Program>> {
        self.programs.get(g).and_then(Option::as_ref)
    }
    /// The well-mixed engine.
    pub fn engine(&self) -> EngineKind {
        self.engine
    }
    /// Steps after the initial state: the run records steps 0..=steps
    /// (decision windows at the kilobots level).
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Steps before `transient` are left out of the stationary statistics.
    pub fn transient(&self) -> u64 {
        self.transient
    }
    /// The arena of the spatial levels.
    pub fn arena(&self) -> &Arena {
        &self.arena
    }
    /// Interaction radius of the quenched level (cm).
    pub fn r_int(&self) -> f64 {
        self.r_int
    }
    /// Positions given in a file (every replicate uses them), or `None` for
    /// random ones.
    pub fn positions(&self) -> Option<&Positions> {
        self.positions.as_ref()
    }
    /// Emulator parameters (kilobots level).
    pub fn kilobots(&self) -> &Params {
        &self.kilobots
    }
    /// Optional recordings.
    pub fn record(&self) -> &Record {
        &self.record
    }
    /// The file the scenario was read from.
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// Replicates actually run: mean field is deterministic and runs once.
    pub fn effective_replicates(&self) -> u64 {
        match self.level {
            Level::MeanField => 1,
            Level::WellMixed | Level::Quenched | Level::Kilobots => self.replicates,
        }
    }

    /// The recordings this scenario's level and `[record]` table make.
    pub fn recordings(&self) -> Recordings {
        let kilobots = self.level == Level::Kilobots;
        let trajectory = self.level.is_spatial() && self.record.trajectory_every > 0;
        let c = self.groups.iter().any(|g| g.source.is_some());
        Recordings {
            detections: kilobots,
            trajectory,
            contacts: kilobots && !self.record.contacts_delta_t.is_empty(),
            serial: c,
            botinfo: c && trajectory,
        }
    }

    /// The C program this scenario runs (kilobots level, controller `c`; the
    /// first C group's with `[[group]]` tables): its files, as absolute paths,
    /// and defines, tied ones evaluated.
    pub fn program_source(&self) -> Option<Source> {
        self.groups.iter().find_map(|g| g.source.clone())
    }

    /// The loaded C program of [`Scenario::program_source`], once
    /// [`crate::program::load`] attached it.
    pub fn program(&self) -> Option<&Arc<Program>> {
        let g = self.groups.iter().position(|g| g.source.is_some())?;
        self.group_program(g)
    }

    /// This scenario with group `g`'s program attached (see [`crate::program`]).
    pub(crate) fn with_program(mut self, g: usize, program: Arc<Program>) -> Self {
        self.programs[g] = Some(program);
        self
    }

    /// The resolved scenario as TOML, with the kilobee version.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.to_file(true)).expect("a scenario always serialises")
    }

    /// The resolved scenario as a TOML table (without the version): what
    /// [`Scenario::edit`] changes and [`Scenario::from_table`] reads back.
    pub fn to_table(&self) -> toml::Table {
        toml::Table::try_from(self.to_file(false)).expect("a scenario always serialises")
    }

    fn to_file(&self, version: bool) -> FileScenario {
        FileScenario {
            level: Some(self.level),
            seed: Some(Seed(self.seed)),
            replicates: Some(self.replicates),
            kilobee_version: version.then(|| crate::VERSION.to_string()),
            model: self.model.as_ref().map(|m| FileModel {
                lambda: m.lambda(),
                dance: Some(m.dance()),
                sites: m.sites().iter().map(|s| FileSite { quality: s.quality, discovery: s.discovery }).collect(),
            }),
            swarm: FileSwarm {
                n: Some(self.robots()),
                initial: (self.model.is_some() && !self.grouped).then(|| self.swarm.initial().to_vec()),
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
            group: if self.grouped { self.groups.iter().map(Group::to_file).collect() } else { Vec::new() },
            program_sha256: self.program_sha256.clone(),
        }
    }
}

/// The value at a dotted path of a scenario table such as
/// [`Scenario::to_table`]'s (`ir.peak`, `group.0.loop_s`: list items by
/// index), as ties and sweep axes read it.
pub fn value_at<'a>(table: &'a toml::Table, path: &str) -> Option<&'a toml::Value> {
    tie::lookup(table, path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobee_model::Dance;

    const STUDY: &str = EXAMPLE;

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
        assert_eq!(s.rule().dance(), Dance::Geometric);
    }

    #[test]
    fn led_states_beyond_the_sites_are_refused_before_the_run() {
        let two = "level = \"kilobots\"\n[model]\nlambda = 0.5\nsites = [{ quality = 7, discovery = 0.3 }, { quality = 9, discovery = 0.3 }]\n";
        let e = parse(&format!("{two}[decision]\nled_states = {{ green = 9 }}\n")).unwrap_err().to_string();
        assert_eq!(
            e,
            "s.toml: decision.led_states.green = 9: allowed a state from 0 to 2 (uncommitted, then one per site of [model])"
        );
        let e = parse(&format!("{two}[[group]]\ncount = 35\nled_states = {{ white = 3 }}\n")).unwrap_err().to_string();
        assert!(e.contains("group.0.led_states.white = 3"), "{e}");
        // One site keeps the default blue = 2 (its robots never show blue).
        parse("level = \"kilobots\"\n[model]\nlambda = 0.5\nsites = [{ quality = 7, discovery = 0.3 }]\n").unwrap();
    }

    #[test]
    fn a_swarm_beyond_the_memory_limit_is_refused_with_its_estimate() {
        let text = |level: &str, n: u64| {
            format!(
                "level = \"{level}\"\n[model]\nlambda = 0.5\nsites = [{{ quality = 7, discovery = 0.3 }}]\n[swarm]\nn = {n}\n[arena]\ndensity = 0.028\n"
            )
        };
        let e = parse(&text("quenched", 1_000_000_000)).unwrap_err().to_string();
        assert!(
            e.contains(
                "swarm.n = 1000000000: allowed at most 134217728 at level = \"quenched\": about 119.2 GiB needed"
            ),
            "{e}"
        );
        let e = parse(&text("kilobots", 100_000_000)).unwrap_err().to_string();
        assert!(e.contains("allowed at most 16777216 at level = \"kilobots\""), "{e}");
        parse(&text("quenched", 1_000_000)).unwrap();
        parse(&text("well-mixed", 1_000_000_000)).unwrap();
    }

    #[test]
    fn r_int_beyond_the_arena_is_refused() {
        let text = |r: f64| {
            format!(
                "level = \"quenched\"\n[model]\nlambda = 0.5\nsites = [{{ quality = 7, discovery = 0.3 }}]\n[network]\nr_int = {r}\n"
            )
        };
        let e = parse(&text(1e12)).unwrap_err().to_string();
        assert!(e.contains("network.r_int = 1000000000000: allowed at most the arena's diameter, 2 R = 40 cm"), "{e}");
        parse(&text(40.0)).unwrap();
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
    }

    #[test]
    fn every_seed_reads_back() {
        // Beyond i64::MAX (TOML's integers) a seed is written as a string.
        for seed in [0, 7, i64::MAX as u64, i64::MAX as u64 + 1, u64::MAX] {
            let o = Overrides { seed: Some(seed), ..Overrides::default() };
            let s = Scenario::from_toml(STUDY, "s.toml", &o).unwrap();
            assert_eq!(s.seed, seed);
            let again = parse(&s.to_toml()).unwrap();
            assert_eq!(again, s);
            assert_eq!(s.with_seed(3).with_seed(seed), s);
        }
        assert!(parse(STUDY).unwrap().to_toml().contains("\nseed = 7\n"));
        for bad in ["seed = -1", "seed = \"x\"", "seed = 1.5"] {
            let e = parse(&STUDY.replace("seed = 7", bad)).unwrap_err();
            assert!(e.to_string().contains("s.toml:2:") && e.to_string().contains("[0, 18446744073709551615]"), "{e}");
        }
    }

    #[test]
    fn edits_validate_again() {
        let s = parse(STUDY).unwrap();
        let e = s.edit([("model.lambda", 0.3.into()), ("time.steps", 400.into())]).unwrap();
        assert_eq!((e.rule().lambda(), e.steps, e.transient), (0.3, 400, 50));
        assert_eq!(e.edit([("model.lambda", 0.6.into()), ("time.steps", 300.into())]).unwrap(), s);
        // Edits apply together: an order that passes through an invalid state is fine.
        let short = s.edit([("time.transient", 5.into()), ("time.steps", 10.into())]).unwrap();
        assert_eq!((short.steps, short.transient), (10, 5));
        let err = s.edit([("model.lambda", 1.5.into())]).unwrap_err();
        assert_eq!(err.to_string(), "s.toml: model.lambda = 1.5: allowed [0, 1]");
        let err = s.edit([("model.sites.4.quality", 3.into())]).unwrap_err();
        assert_eq!(err.to_string(), "s.toml: model.sites.4.quality: index 4 of a list of 2");
        let err = s.edit([("swarm.colour", 3.into())]).unwrap_err();
        assert!(err.to_string().contains("colour"), "{err}");
    }

    #[test]
    fn recordings_follow_the_level() {
        let s = parse(STUDY).unwrap();
        assert_eq!(s.recordings(), Recordings::default());
        let s = s.edit([("record.trajectory_every", 10.into()), ("record.contacts_delta_t", vec![0].into())]).unwrap();
        assert_eq!(s.recordings(), Recordings::default(), "well mixed: no positions");
        let q = s.edit([("level", "quenched".into())]).unwrap();
        assert_eq!(q.recordings(), Recordings { trajectory: true, ..Recordings::default() });
        let k = s.edit([("level", "kilobots".into())]).unwrap();
        let all = Recordings { detections: true, trajectory: true, contacts: true, serial: false, botinfo: false };
        assert_eq!(k.recordings(), all);
        // Only C programs print and have botinfo texts.
        let c = k.edit([("decision.controller", "c".into()), ("decision.program", "p.c".into())]).unwrap();
        assert_eq!(c.recordings(), Recordings { serial: true, botinfo: true, ..all });
        let c = c.edit([("record.trajectory_every", 0.into())]).unwrap();
        assert_eq!(c.recordings(), Recordings { serial: true, trajectory: false, ..all });
    }

    #[test]
    fn reading_a_c_scenario_compiles_nothing() {
        // A program file that does not exist: the scenario still reads (the
        // program is built by crate::program before a run, and fails there).
        let text = STUDY.replace("\"well-mixed\"", "\"kilobots\"")
            + "[decision]\ncontroller = \"c\"\nprogram = \"missing.c\"\ndefines = { LAMBDA = 60 }\n";
        let s = Scenario::from_toml(&text, "/nowhere/s.toml", &Overrides::default()).unwrap();
        let source = s.program_source().unwrap();
        assert_eq!(source.files, vec![std::path::PathBuf::from("/nowhere/missing.c")]);
        assert_eq!(source.defines, vec![("LAMBDA".to_string(), "60".to_string())]);
        assert!(s.program().is_none());
        // Before the compiler: one line naming the path as given and the file looked for.
        let e = crate::program::load(s).unwrap_err();
        assert!(matches!(e, ScenarioError::Invalid { .. }), "{e}");
        let expect = "/nowhere/s.toml: decision.program: missing.c does not resolve relative to /nowhere/s.toml (no file /nowhere/missing.c)";
        assert_eq!(e.to_string(), expect);
    }

    #[test]
    fn a_run_directory_reads_back() {
        let dir = tempfile::tempdir().unwrap();
        let s = parse(STUDY).unwrap();
        std::fs::write(dir.path().join("scenario.toml"), s.to_toml()).unwrap();
        assert_eq!(Scenario::from_run_dir(dir.path()).unwrap(), s);
        let e = Scenario::from_run_dir(&dir.path().join("none")).unwrap_err();
        assert!(e.to_string().contains("an output directory of `kilobee run` has one"), "{e}");
    }

    #[test]
    fn syntax_errors_point_at_the_line() {
        let e = parse("level = \"well-mixed\"\n[model]\nlambda = \n").unwrap_err();
        let ScenarioError::Syntax { line, .. } = e else { panic!("{e}") };
        assert_eq!(line, 3);
        let e = parse(&STUDY.replace("n = 35", "n = 35\ncolour = 3")).unwrap_err();
        assert!(e.to_string().contains("s.toml:10:") && e.to_string().contains("colour"), "{e}");
        let e = parse(&STUDY.replace("\"well-mixed\"", "\"quantum\"")).unwrap_err();
        assert!(e.to_string().contains("s.toml:1:") && e.to_string().contains("mean-field"), "{e}");
        let e = parse(&STUDY.replace("lambda = 0.6", "lambda = \"high\"")).unwrap_err();
        assert!(e.to_string().contains("s.toml:5:"), "{e}");
        assert!(!e.to_string().contains('\n'), "one line: {e}");
    }

    #[test]
    fn positions_from_a_file() {
        let temp = tempfile::tempdir().unwrap();
        let dir = temp.path();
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
    }

    const GROUPS: &str = r#"level = "kilobots"
[model]
lambda = 0.6
sites = [ { quality = 7, discovery = 0.3 }, { quality = 10, discovery = 0.3 } ]
[decision]
controller = "c"
program = "bee.c"
defines = { LAMBDA = "model.lambda * 100", BEACON = 1 }
[[group]]
name = "beacon"
program = "beacon.c"
positions = [[0.0, 0.0]]
counted = false
[[group]]
name = "bees"
count = 6
initial = [2, 2, 2]
[[group]]
name = "walkers"
count = 3
controller = "walk"
"#;

    #[test]
    fn groups_resolve_in_id_order_and_read_back() {
        let s = Scenario::from_toml(GROUPS, "/x/s.toml", &Overrides::default()).unwrap();
        assert!(s.has_groups());
        let g = s.groups();
        assert_eq!(g.iter().map(|g| g.ids.clone()).collect::<Vec<_>>(), vec![0..1, 1..7, 7..10]);
        assert_eq!((s.robots(), s.swarm().n(), s.swarm().initial()), (10, 9, &[5u64, 2, 2][..]));
        assert_eq!(s.counted().unwrap(), [false, true, true, true, true, true, true, true, true, true]);
        assert_eq!(g[0].positions.as_deref(), Some(&[[0.0, 0.0]][..]));
        // Program keys fall back to [decision]'s; ties are evaluated.
        let beacon = s.group_source(0).unwrap();
        assert_eq!(beacon.files, vec![std::path::PathBuf::from("/x/beacon.c")]);
        let defines = vec![("BEACON".to_string(), "1".to_string()), ("LAMBDA".to_string(), "60".to_string())];
        assert_eq!(beacon.defines, defines);
        assert_eq!(s.group_source(1).unwrap().files, vec![std::path::PathBuf::from("/x/bee.c")]);
        assert!(s.group_source(2).is_none());
        assert_eq!(Scenario::from_toml(&s.to_toml(), "/y/s.toml", &Overrides::default()).unwrap(), s);
        // A sweep over model.lambda reaches the program through the tie.
        let e = s.edit([("model.lambda", 0.9.into())]).unwrap();
        assert_eq!(e.group_source(1).unwrap().defines[1].1, "90");
        let e = s.edit([("group.1.defines.LAMBDA", 30.into())]).unwrap();
        assert_eq!(e.group_source(1).unwrap().defines[1].1, "30");
        assert_eq!(e.group_source(0).unwrap().defines[1].1, "60");
    }

    #[test]
    fn group_errors_name_the_group() {
        let parse = |t: &str| Scenario::from_toml(t, "s.toml", &Overrides::default()).unwrap_err().to_string();
        let cases = [
            ("count = 6", "count = 0", "group.1.count = 0"),
            ("initial = [2, 2, 2]", "initial = [2, 2]", "group.1.initial = [2, 2]"),
            ("positions = [[0.0, 0.0]]", "positions = [[0.0, 0.0], [1.0, 0.0]]", "group.0.positions rows 1 and 2"),
            ("positions = [[0.0, 0.0]]", "positions = [[90.0, 0.0]]", "group.0.positions row 1"),
            ("controller = \"walk\"", "controller = \"walk\"\nprogram = \"w.c\"", "group.2.program = w.c"),
            ("level = \"kilobots\"", "level = \"quenched\"", "only at level = \"kilobots\""),
            ("[decision]", "[swarm]\nn = 4\n[decision]", "swarm.n = 4: allowed 10"),
            ("model.lambda * 100", "model.lambda x 100", "group.0.defines.LAMBDA"),
            ("model.lambda * 100", "model.dance * 100", "model.dance is \"geometric\", not a number"),
        ];
        for (from, to, expect) in cases {
            let e = parse(&GROUPS.replace(from, to));
            assert!(e.contains(expect), "{to}: {e}");
        }
        let none_counted = GROUPS
            .replace("count = 6\n", "count = 6\ncounted = false\n")
            .replace("count = 3\n", "count = 3\ncounted = false\n");
        assert!(parse(&none_counted).contains("at least one group with counted = true"));
    }

    #[test]
    fn a_camera_run_needs_no_model() {
        let text = "level = \"kilobots\"\n[swarm]\nn = 5\n[decision]\ncontroller = \"walk\"\n";
        let s = Scenario::from_toml(text, "s.toml", &Overrides::default()).unwrap();
        assert!(s.model().is_none());
        assert_eq!(s.states(), 8);
        assert_eq!(s.state_names()[7], "cyan");
        assert_eq!(Scenario::from_toml(&s.to_toml(), "s.toml", &Overrides::default()).unwrap(), s);
        let e = Scenario::from_toml(&text.replace("walk", "bee"), "s.toml", &Overrides::default()).unwrap_err();
        assert!(e.to_string().contains("robots of swarm run the bee rule"), "{e}");
        let e = Scenario::from_toml(&text.replace("kilobots", "quenched"), "s.toml", &Overrides::default());
        assert!(e.unwrap_err().to_string().contains("model = (unset): allowed a [model] table"));
        let e = Scenario::from_toml(&text.replace("n = 5", "n = 5\ninitial = [5]"), "s.toml", &Overrides::default());
        assert!(e.unwrap_err().to_string().contains("swarm.initial"));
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
