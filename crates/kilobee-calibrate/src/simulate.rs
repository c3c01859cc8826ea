//! A set-up simulated with candidate parameters: its scenario run for as
//! long as the logs span, each robot's serial lines read with the built-in
//! format of the calibration program it runs, the same reading as for a
//! real log ([`crate::logs`], [`crate::quantities`]).

use std::collections::BTreeMap;
use std::path::Path;

use kilobee_run::program::Programs;
use kilobee_run::run::run_with;
use kilobee_run::{Overrides, Recorder, Scenario, Wants};

use crate::CalibrateError;
use crate::format::LogFormat;
use crate::logs::{Log, Parser};
use kilobee_kilobots::params::IrModel;

use crate::quantities::{Observed, Quantity};

/// A set-up: a scenario whose robots run a calibration program, its
/// programs loaded.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The scenario file, as given.
    pub file: String,
    /// The scenario, its programs attached.
    pub scenario: Scenario,
    /// The built-in format of the calibration program its robots print with.
    pub format: LogFormat,
    /// Robots left out as senders: those of groups with `counted = false`
    /// (a beacon, a robot standing for one that shared another's id).
    pub left_out: Vec<i64>,
}

/// One dotted-key edit of a scenario, as `--set` takes it.
pub type Edit = (String, toml::Value);

impl Setup {
    /// Reads the set-up at `path` with `edits` (as `--set` makes them) and
    /// loads its programs (built once in `programs` however many set-ups
    /// share them).
    ///
    /// # Errors
    ///
    /// [`CalibrateError::Scenario`] for a scenario that is refused or whose
    /// program does not build; [`CalibrateError::Input`] when it is not at the
    /// kilobots level or no robot (or more than one kind) runs a calibration
    /// program (`robots/messages.c`, `distance.c`, `timing.c`).
    pub fn load(path: &Path, programs: &mut Programs, edits: &[Edit]) -> Result<Setup, CalibrateError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| CalibrateError::Input(format!("cannot read set-up {file}: {e}")))?;
        let scenario = Scenario::from_toml_edited(&text, &file, &Overrides::default(), edits)?;
        if scenario.level() != kilobee_run::Level::Kilobots {
            return Err(CalibrateError::Input(format!(
                "{file}: level = \"{}\": allowed \"kilobots\" (a set-up of emulated robots)",
                scenario.level().name()
            )));
        }
        let mut formats: BTreeMap<String, LogFormat> = BTreeMap::new();
        let mut left_out = Vec::new();
        for g in scenario.groups() {
            let format = g.program.files().iter().find_map(|f| LogFormat::of_program(Path::new(f)));
            if let Some(f) = format {
                formats.insert(f.name.clone(), f);
            }
            if !g.counted {
                left_out.extend(g.ids.clone().map(i64::from));
            }
        }
        if formats.len() != 1 {
            let found: Vec<&str> = formats.keys().map(String::as_str).collect();
            return Err(CalibrateError::Input(format!(
                "{file}: {} of kilobee's calibration programs run in it{}: allowed one of robots/messages.c, distance.c or timing.c",
                formats.len(),
                if found.is_empty() { String::new() } else { format!(" ({})", found.join(", ")) }
            )));
        }
        let format = formats.into_values().next().expect("one format");
        let scenario = programs.attach(scenario)?;
        Ok(Setup { file, scenario, format, left_out })
    }

    /// The edits that make the set-up run under the ideal channel:
    /// `ir.model = "ideal"`, and every group's `loop_s` at `robot.loop_s`
    /// (the ideal channel steps every robot together).
    pub fn ideal_edits(&self) -> Vec<Edit> {
        let table = self.scenario.to_table();
        let loop_s = self.scenario.kilobots().robot.loop_s;
        let mut edits: Vec<Edit> = vec![("ir.model".into(), toml::Value::String("ideal".into()))];
        if let Some(toml::Value::Array(groups)) = table.get("group") {
            for (g, group) in groups.iter().enumerate() {
                if group.get("loop_s").is_some() {
                    edits.push((format!("group.{g}.loop_s"), toml::Value::Float(loop_s)));
                }
            }
        }
        edits
    }

    /// The edits that make the scenario run `seconds` of swarm time, from
    /// window 0 without a transient: `time.steps` windows of
    /// `decision.window` loops of `robot.loop_s`.
    pub fn span_edits(&self, seconds: f64) -> Vec<Edit> {
        let p = self.scenario.kilobots();
        let window = p.decision.window as f64 * p.robot.loop_s;
        let steps = (seconds / window).ceil().max(1.0) as i64;
        vec![("time.steps".into(), toml::Value::Integer(steps)), ("time.transient".into(), toml::Value::Integer(0))]
    }

    /// The set-up with `edits` (then the span), simulated with seed `seed`
    /// (every replicate of the set-up file, pooled as the logs of one data
    /// set: replicate `r` is one log holding every robot that printed).
    ///
    /// # Errors
    ///
    /// [`CalibrateError::Scenario`] for edits the scenario refuses (a value
    /// out of its range), [`CalibrateError::Run`] when the run fails.
    pub fn simulate(
        &self,
        edits: &[Edit],
        seconds: f64,
        seed: u64,
        min_seconds: f64,
    ) -> Result<Simulated, CalibrateError> {
        let all: Vec<Edit> = edits.iter().cloned().chain(self.span_edits(seconds)).collect();
        let scenario = self.scenario.edit(all.iter().map(|(k, v)| (k.as_str(), v.clone())))?.with_seed(seed);
        let p = scenario.kilobots();
        let byte_seconds =
            if p.ir.model == IrModel::Robot && p.robot.serial_baud > 0.0 { 10.0 / p.robot.serial_baud } else { 0.0 };
        let wants = Wants { serial: true, ..Wants::default() };
        let mut logs: Vec<Log> = Vec::new();
        run_with(
            &scenario,
            wants,
            |_| Ok(Lines { format: &self.format, robots: BTreeMap::new() }),
            |r, lines, _| {
                logs.push(lines.finish(&format!("{} replicate {r}", self.file)));
                Ok(())
            },
            &|| {},
        )?;
        let leave_out = vec![self.left_out.clone(); logs.len()];
        Ok(Simulated { observed: Observed::from_logs(&logs, &self.format, &leave_out, min_seconds), byte_seconds })
    }
}

/// A simulated data set.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulated {
    /// What its serial lines hold.
    pub observed: Observed,
    /// What one printed byte costs a loop under the simulated model, s
    /// (`10 / robot.serial_baud` under the robot model, 0 under the ideal one).
    pub byte_seconds: f64,
}

impl Simulated {
    /// Its quantities, the loop duration taken to `bytes` printed a loop
    /// (the logged program's, when known) at the model's cost per byte:
    /// `loop_ms + (bytes - simulated bytes) * byte_seconds * 1000`. The
    /// calibration programs print lines of the logged programs' length, but
    /// not their ids' and counters' digits (kilobee numbers robots from 0);
    /// this compares like with like.
    pub fn quantities(&self, bytes: Option<f64>) -> BTreeMap<Quantity, f64> {
        let mut q = self.observed.quantities();
        if let (Some(b), Some(&sim)) = (bytes, q.get(&Quantity::BytesPerLoop))
            && let Some(ms) = q.get_mut(&Quantity::LoopMs)
        {
            *ms += (b - sim) * self.byte_seconds * 1000.0;
        }
        q
    }
}

/// One replicate's serial lines, read as they arrive, robot by robot.
struct Lines<'f> {
    format: &'f LogFormat,
    /// Each printing robot's parser and its lines so far.
    robots: BTreeMap<u32, (Parser<'f>, usize)>,
}

impl Lines<'_> {
    /// The replicate as one log: every robot's runs, robot by robot. A robot
    /// that printed no complete record (a receiver that heard nothing, whose
    /// log is only its header) has no runs.
    fn finish(self, name: &str) -> Log {
        let mut log = Log { name: name.to_string(), runs: Vec::new(), records: 0, dropped: Vec::new(), restarts: 0 };
        for (robot, (parser, _)) in self.robots {
            if let Ok(mut l) = parser.finish(name, i64::from(robot)) {
                log.runs.append(&mut l.runs);
                log.records += l.records;
                log.dropped.append(&mut l.dropped);
                log.restarts += l.restarts;
            }
        }
        log
    }
}

impl Recorder for Lines<'_> {
    fn serial(&mut self, robot: u32, _loop_index: u64, line: &str) -> std::io::Result<()> {
        let format = self.format;
        let (parser, n) = self.robots.entry(robot).or_insert_with(|| (Parser::new(format), 0));
        *n += 1;
        parser.line(*n, line);
        Ok(())
    }
}
