//! Breakpoints: conditions on one loop of the swarm that stop a forward run
//! at the first loop where one holds.

use kilobee_kilobots::controller::Led;
use kilobee_kilobots::emulator::Heard;
use kilobee_model::ParamError;
use regex_lite::Regex;
use serde::{Deserialize, Serialize};

use crate::DebugError;

/// A condition on one loop, as the page and the protocol spell it
/// (`{"kind": "led", "robot": 3}`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Breakpoint {
    /// The LED of robot `robot` (any robot's, without one) differs from
    /// the loop before.
    Led {
        /// The robot's id; `None`: any robot.
        #[serde(default)]
        robot: Option<u32>,
    },
    /// Robot `robot` receives a message from robot `from` in this loop.
    Receives {
        /// The receiver's id.
        robot: u32,
        /// The sender's id.
        from: u32,
    },
    /// Robot `robot` (any robot, without one) prints a line matching
    /// `pattern` (a regular expression) in this loop.
    Serial {
        /// The robot's id; `None`: any robot.
        #[serde(default)]
        robot: Option<u32>,
        /// The regular expression (`regex-lite` syntax).
        pattern: String,
    },
    /// The C variable `name` of robot `robot` holds `value` (read unsigned
    /// or signed; `mydata[k]` is byte `k` of the user data).
    Global {
        /// The robot's id.
        robot: u32,
        /// The variable's name.
        name: String,
        /// The value to stop at.
        value: i64,
    },
}

/// A breakpoint checked and ready: its pattern compiled.
#[derive(Debug, Clone)]
pub struct Armed {
    /// The breakpoint as given.
    pub spec: Breakpoint,
    regex: Option<Regex>,
}

/// Why a run stopped at a breakpoint.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Hit {
    /// Its index in the session's list.
    pub breakpoint: usize,
    /// The robot it stopped for.
    pub robot: u32,
    /// What happened, in words.
    pub what: String,
}

/// What one loop did, for the checks: LEDs by id before and after, the
/// deliveries, the lines printed (by robot id), and a reader of a robot's
/// C variable.
pub struct LoopView<'a> {
    /// LEDs by robot id in the loop before (empty when no LED breakpoint
    /// is armed).
    pub before: &'a [Led],
    /// LEDs by robot id now.
    pub now: &'a [Led],
    /// This loop's deliveries.
    pub heard: &'a [Heard],
    /// This loop's serial lines: (robot id, line).
    pub lines: &'a [(u32, String)],
    /// Robot `id`'s variable `name`, read now.
    pub global: &'a dyn Fn(u32, &str) -> Option<crate::memory::Global>,
}

fn check_robot(field: &str, robot: u32, n: u32) -> Result<(), DebugError> {
    if robot >= n {
        return Err(ParamError::new(field, robot, format!("a robot id, 0..={}", n.saturating_sub(1))).into());
    }
    Ok(())
}

impl Armed {
    /// `spec` checked against a swarm of `n` robots.
    ///
    /// # Errors
    ///
    /// A robot id not below `n`, a pattern that does not compile, an empty
    /// variable name.
    pub fn new(spec: Breakpoint, n: u32) -> Result<Self, DebugError> {
        let mut regex = None;
        match &spec {
            Breakpoint::Led { robot } => robot.map_or(Ok(()), |r| check_robot("robot", r, n))?,
            Breakpoint::Receives { robot, from } => {
                check_robot("robot", *robot, n)?;
                check_robot("from", *from, n)?;
            }
            Breakpoint::Serial { robot, pattern } => {
                robot.map_or(Ok(()), |r| check_robot("robot", r, n))?;
                let compiled = Regex::new(pattern).map_err(|e| {
                    ParamError::new("pattern", format!("{pattern:?}"), format!("a regular expression ({e})"))
                })?;
                regex = Some(compiled);
            }
            Breakpoint::Global { robot, name, .. } => {
                check_robot("robot", *robot, n)?;
                if name.trim().is_empty() {
                    return Err(ParamError::new("name", "\"\"", "a variable of the program").into());
                }
            }
        }
        Ok(Armed { spec, regex })
    }

    /// Whether this breakpoint needs the LEDs of the loop before.
    pub fn wants_leds(&self) -> bool {
        matches!(self.spec, Breakpoint::Led { .. })
    }

    /// Whether it holds in the loop `view` shows; `index` is its place in
    /// the session's list.
    ///
    /// # Complexity
    ///
    /// O(N) for an LED breakpoint on any robot, O(deliveries) or O(lines)
    /// for the others, O(1) but a variable's read for a variable's.
    pub fn check(&self, index: usize, view: &LoopView<'_>) -> Option<Hit> {
        let hit = |robot: u32, what: String| Some(Hit { breakpoint: index, robot, what });
        match &self.spec {
            Breakpoint::Led { robot } => {
                let changed = |id: u32| {
                    let (b, n) = (view.before.get(id as usize)?, view.now.get(id as usize)?);
                    (b != n).then(|| format!("robot {id}'s LED: {} -> {}", b.name(), n.name()))
                };
                match robot {
                    Some(id) => changed(*id).and_then(|w| hit(*id, w)),
                    None => (0..view.now.len() as u32)
                        .find_map(|id| changed(id).map(|w| (id, w)))
                        .and_then(|(id, w)| hit(id, w)),
                }
            }
            Breakpoint::Receives { robot, from } => {
                let h = view.heard.iter().find(|h| h.to == *robot && h.from == *from)?;
                hit(*robot, format!("robot {robot} received from robot {from} at {:.2} cm", h.reception.distance))
            }
            Breakpoint::Serial { robot, .. } => {
                let regex = self.regex.as_ref()?;
                let (id, line) =
                    view.lines.iter().find(|(id, line)| robot.is_none_or(|r| r == *id) && regex.is_match(line))?;
                hit(*id, format!("robot {id} printed {line:?}"))
            }
            Breakpoint::Global { robot, name, value } => {
                let g = (view.global)(*robot, name)?;
                g.holds(*value).then(|| format!("robot {robot}'s {name} = {value}")).and_then(|w| hit(*robot, w))
            }
        }
    }
}
