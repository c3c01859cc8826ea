//! Robot groups (`[[group]]`): robots with their own controller, program,
//! initial states, placement and camera status, as the real experiments are
//! set up (a still beacon and relays beside the bees; a counting robot among
//! still ones). Without `[[group]]` tables the swarm is one implicit group
//! made of `[swarm]` and `[decision]`, exactly as before groups existed.
//!
//! Robot ids are consecutive in the order the groups are listed.

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

use kilobee_kilobots::params::{ControllerKind, DecisionParams, Define, IrModel, LedStates, Params, ProgramFiles};
use kilobee_kilolib::compile::Source;
use kilobee_model::ParamError;
use kilobee_space::{Arena, Point};

use super::file::{FileGroup, GroupPositions};
use super::positions;

/// One resolved group of robots.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// Its name (`group.N.name`, default `group N`), for messages and the viewer.
    pub name: String,
    /// The robot ids it holds.
    pub ids: Range<u32>,
    /// What its robots run (default `decision.controller`).
    pub controller: ControllerKind,
    /// Its C program's files, absolute (default `decision.program`).
    pub program: ProgramFiles,
    /// Its C program's defines: `decision.defines` overlaid by the group's own.
    pub defines: BTreeMap<String, Define>,
    /// Camera state of each LED colour (default `decision.led_states`).
    pub led_states: LedStates,
    /// Robots per initial state `0..=k` (default all uncommitted); without a
    /// model a single entry.
    pub initial: Vec<u64>,
    /// Fixed positions, one per robot, or `None` for random ones among the others.
    pub positions: Option<Vec<Point>>,
    /// The positions file the fixed positions came from (absolute), if any.
    pub positions_file: Option<String>,
    /// Whether the camera counts its robots (default true): uncounted robots
    /// (beacons, relays) are left out of the fractions, detections and outcomes.
    pub counted: bool,
    /// Its robots' loop duration without printing, s (`group.N.loop_s`,
    /// default `robot.loop_s`); other than `robot.loop_s` only under
    /// `ir.model = "robot"`, whose robots keep their own clocks.
    pub loop_s: f64,
    /// The C program's source with every define rendered (ties evaluated);
    /// set by the scenario once resolved.
    pub source: Option<Source>,
}

impl Group {
    /// Robots in the group.
    pub fn count(&self) -> u64 {
        u64::from(self.ids.end - self.ids.start)
    }

    /// The group of the whole swarm when the file lists no groups.
    pub(super) fn implicit(n: u64, decision: &DecisionParams, initial: Vec<u64>, loop_s: f64) -> Group {
        Group {
            name: "swarm".into(),
            ids: 0..n as u32,
            controller: decision.controller,
            program: decision.program.clone(),
            defines: decision.defines.clone(),
            led_states: decision.led_states,
            initial,
            positions: None,
            positions_file: None,
            counted: true,
            loop_s,
            source: None,
        }
    }

    /// The group as the file writes it back (every default filled in).
    pub(super) fn to_file(&self) -> FileGroup {
        FileGroup {
            name: Some(self.name.clone()),
            count: Some(self.count()),
            controller: Some(self.controller),
            program: self.program.clone(),
            defines: self.defines.clone(),
            led_states: Some(self.led_states),
            initial: Some(self.initial.clone()),
            positions: match (&self.positions_file, &self.positions) {
                (Some(f), _) => Some(GroupPositions::File(f.clone())),
                (None, Some(p)) => Some(GroupPositions::List(p.clone())),
                (None, None) => None,
            },
            counted: Some(self.counted),
            loop_s: Some(self.loop_s),
        }
    }
}

/// Resolves the file's groups: `states` observed states (k + 1 with a
/// model), relative files from `dir`, program keys defaulting to
/// `decision`'s. Checks counts, initial states and programs; positions are
/// checked against the arena by [`check_positions`].
///
/// # Errors
///
/// A [`ParamError`] naming `group.N.FIELD`.
pub(super) fn resolve(raw: &[FileGroup], params: &Params, states: usize, dir: &Path) -> Result<Vec<Group>, ParamError> {
    let decision = &params.decision;
    let mut groups = Vec::with_capacity(raw.len());
    let mut next: u64 = 0;
    for (g, file) in raw.iter().enumerate() {
        let field = |f: &str| format!("group.{g}.{f}");
        let (positions, positions_file) = match &file.positions {
            None => (None, None),
            Some(GroupPositions::List(p)) => (Some(p.clone()), None),
            Some(GroupPositions::File(f)) => {
                let path = super::paths::existing_file(&field("positions"), f, dir)?;
                let points = positions::read_field(&path, &field("positions"))?;
                let shown = std::fs::canonicalize(&path).unwrap_or(path).display().to_string();
                (Some(points), Some(shown))
            }
        };
        let count = match (file.count, &positions) {
            (Some(c), Some(p)) if c != p.len() as u64 => {
                return Err(ParamError::new(field("count"), c, format!("{} (the group's positions)", p.len())));
            }
            (Some(c), _) => c,
            (None, Some(p)) => p.len() as u64,
            (None, None) => return Err(ParamError::new(field("count"), "(unset)", "robots in the group, >= 1")),
        };
        if count == 0 || next + count > u64::from(u32::MAX / 2) {
            return Err(ParamError::new(field("count"), count, "[1, 2^31] robots in all groups"));
        }
        let controller = file.controller.unwrap_or(decision.controller);
        let program = match (&file.program, controller) {
            (ProgramFiles::None, ControllerKind::C) => decision.program.clone(),
            (p, _) => p.clone(),
        };
        check_program(&field("program"), controller, &program)?;
        let mut defines = decision.defines.clone();
        defines.extend(file.defines.iter().map(|(k, v)| (k.clone(), v.clone())));
        let initial = match &file.initial {
            None => std::iter::once(count).chain(std::iter::repeat_n(0, states - 1)).collect(),
            Some(i) if i.len() == states && i.iter().sum::<u64>() == count => i.clone(),
            Some(i) => {
                return Err(ParamError::new(
                    field("initial"),
                    format!("{i:?}"),
                    format!("{states} counts (states 0..={}) summing to the group's {count} robots", states - 1),
                ));
            }
        };
        let name = file.name.clone().unwrap_or_else(|| format!("group {g}"));
        let ids = next as u32..(next + count) as u32;
        next += count;
        let led_states = file.led_states.unwrap_or(decision.led_states);
        let counted = file.counted.unwrap_or(true);
        let loop_s = file.loop_s.unwrap_or(params.robot.loop_s);
        let base = params.robot.loop_s;
        if !(loop_s.is_finite() && loop_s >= base / 100.0 && loop_s <= 100.0 * base) {
            return Err(ParamError::new(field("loop_s"), loop_s, "[robot.loop_s / 100, 100 robot.loop_s] s"));
        }
        if loop_s != params.robot.loop_s && params.ir.model == IrModel::Ideal {
            return Err(ParamError::new(
                field("loop_s"),
                loop_s,
                format!(
                    "robot.loop_s ({}) under ir.model = \"ideal\", which steps every robot together (set ir.model = \"robot\")",
                    params.robot.loop_s
                ),
            ));
        }
        groups.push(Group {
            name,
            ids,
            controller,
            program,
            defines,
            led_states,
            initial,
            positions,
            positions_file,
            counted,
            loop_s,
            source: None,
        });
    }
    Ok(groups)
}

/// Every group's fixed positions lie in the arena and no two fixed robots,
/// of one group or of two, overlap.
///
/// # Errors
///
/// A [`ParamError`] naming `group.N.positions`.
pub(super) fn check_positions(groups: &[Group], arena: &Arena) -> Result<(), ParamError> {
    for (g, group) in groups.iter().enumerate() {
        if let Some(p) = &group.positions {
            arena.validate(p, group.count(), &format!("group.{g}.positions"))?;
        }
    }
    check_no_overlap(groups, arena)
}

/// `program` is set exactly when the controller is `c`.
fn check_program(field: &str, controller: ControllerKind, program: &ProgramFiles) -> Result<(), ParamError> {
    match controller {
        ControllerKind::C if program.is_none() => Err(ParamError::new(
            field,
            "(unset)",
            "a C file or a list of files with controller = \"c\" (here or in [decision])",
        )),
        ControllerKind::Bee | ControllerKind::Walk if !program.is_none() => {
            Err(ParamError::new(field, program.files().join(", "), "unset unless controller = \"c\""))
        }
        _ => Ok(()),
    }
}

/// Fixed robots of different groups do not overlap.
fn check_no_overlap(groups: &[Group], arena: &Arena) -> Result<(), ParamError> {
    let fixed: Vec<(usize, Point)> = groups
        .iter()
        .enumerate()
        .filter_map(|(g, group)| group.positions.as_ref().map(|p| p.iter().map(move |&x| (g, x))))
        .flatten()
        .collect();
    let points: Vec<Point> = fixed.iter().map(|f| f.1).collect();
    let mut overlap = None;
    kilobee_space::CellList::pairs_within(&points, arena.bot_diameter() - 1e-9, |i, j, _| {
        overlap.get_or_insert((i.min(j), i.max(j)));
    });
    match overlap {
        None => Ok(()),
        Some((i, j)) => Err(ParamError::new(
            format!("group.{}.positions and group.{}.positions", fixed[i].0, fixed[j].0),
            format!("({}, {}) and ({}, {})", points[i][0], points[i][1], points[j][0], points[j][1]),
            format!("centres at least bot_diameter = {} cm apart", arena.bot_diameter()),
        )),
    }
}
