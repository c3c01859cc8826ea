//! Log formats: how a lab's serial log lays out what its robots printed,
//! declared in a small TOML file (every lab prints differently), and the
//! built-in formats of kilobee's own calibration programs (`robots/`).
//!
//! Two layouts:
//!
//! - `records`: one `KEY SEP VALUE` line per printed line, a record being
//!   the lines from its `start` key to the next one (what a program that
//!   prints several `printf("Key: %d\n", ...)` lines a loop produces). A line
//!   may be wrapped in double quotes (a serial capture saved as CSV).
//! - `csv`: one record per line, columns named by a header line (or given
//!   by `columns` when the log has none).
//!
//! A record holds some of these roles, each named by its key (or column) in
//! `[fields]`: `receiver` (the logging robot's id), `sender` (the last robot
//! heard), `loop` (its loop count), `ticks` (`kilo_ticks`), `received`
//! (loops with a message), `distance` (`estimate_distance`, mm), `high_gain`
//! and `low_gain` (the raw readings), `set_mm` (the distance the
//! experimenter set). Records are per loop (`per = "loop"`: one record each
//! loop, the message counts in `received`) or per message (`per =
//! "message"`: one record for each message heard).

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::CalibrateError;

/// How records are laid out in a log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Layout {
    /// `KEY SEP VALUE` lines, a record from one `start` key to the next.
    Records,
    /// One record per line, columns from a header (or `columns`).
    Csv,
}

/// What one record stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Per {
    /// One record each loop of the logging robot.
    Loop,
    /// One record for each message the logging robot heard.
    Message,
}

/// A field's role in a record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// The logging robot's id.
    Receiver,
    /// The sender of the last message heard (per loop) or of this message.
    Sender,
    /// The logging robot's loop count.
    Loop,
    /// Its `kilo_ticks`.
    Ticks,
    /// Its count of loops in which a message had arrived.
    Received,
    /// `estimate_distance` of the message, mm.
    Distance,
    /// The raw high-gain reading.
    HighGain,
    /// The raw low-gain reading.
    LowGain,
    /// The distance the experimenter set, mm.
    SetMm,
}

impl Role {
    /// Every role, in the order records are described.
    pub const ALL: [Role; 9] = [
        Role::Receiver,
        Role::Sender,
        Role::Loop,
        Role::Ticks,
        Role::Received,
        Role::Distance,
        Role::HighGain,
        Role::LowGain,
        Role::SetMm,
    ];

    /// Its name in `[fields]`.
    pub fn name(self) -> &'static str {
        match self {
            Role::Receiver => "receiver",
            Role::Sender => "sender",
            Role::Loop => "loop",
            Role::Ticks => "ticks",
            Role::Received => "received",
            Role::Distance => "distance",
            Role::HighGain => "high_gain",
            Role::LowGain => "low_gain",
            Role::SetMm => "set_mm",
        }
    }
}

/// One separator or several accepted ones.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Separators {
    /// One separator.
    One(String),
    /// Any of these (the first found in a line splits it).
    Any(Vec<String>),
}

impl Separators {
    /// The separators, in order.
    pub fn list(&self) -> Vec<&str> {
        match self {
            Separators::One(s) => vec![s.as_str()],
            Separators::Any(v) => v.iter().map(String::as_str).collect(),
        }
    }
}

/// A log format, as its TOML file declares it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogFormat {
    /// Its name, for messages and the report.
    pub name: String,
    /// `records` or `csv`.
    pub layout: Layout,
    /// `loop` or `message`.
    pub per: Per,
    /// Between key and value (`records`; default `":"`), or between columns
    /// (`csv`; default `","`). A list accepts any of them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub separator: Option<Separators>,
    /// `records`: the key that begins a record (the first line a loop prints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
    /// `records`: the separator as the robot printed it, when the capture
    /// changed it (KiloGUI's CSV wrote `"ID, 34"` for `ID: 34`), for the
    /// bytes a loop printed; default the separator found in each line.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wire_separator: Option<String>,
    /// `csv`: the columns, for a log without a header line.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub columns: Option<Vec<String>>,
    /// The key (or column) of each role a record has.
    pub fields: BTreeMap<Role, String>,
    /// Roles a record may lack (it is kept without them).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub optional: Vec<Role>,
    /// Bits a counter was printed with, when it wraps (`%d` of a 32-bit
    /// value on the ATmega328P prints its low 16 bits as a signed number):
    /// `loop`, `ticks`, `received`. Absent: it does not wrap.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub bits: BTreeMap<Role, u32>,
    /// The `distance` value that means "no message yet" (left out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub no_distance: Option<i64>,
}

/// The built-in formats' names: those of kilobee's calibration programs
/// (`robots/messages.c`, `robots/distance.c`, `robots/timing.c`).
pub const BUILT_IN: [&str; 3] = ["messages", "distance", "timing"];

impl LogFormat {
    /// Reads and checks a format file.
    ///
    /// # Errors
    ///
    /// [`CalibrateError::Format`] naming the file (and line and column for
    /// TOML errors), the field, the value and what is allowed.
    pub fn from_file(path: &Path) -> Result<LogFormat, CalibrateError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| CalibrateError::Format { file: file.clone(), message: format!("cannot read: {e}") })?;
        LogFormat::from_toml(&text, &file)
    }

    /// Reads and checks a format from TOML text (`file` names it in errors).
    ///
    /// # Errors
    ///
    /// As [`LogFormat::from_file`].
    pub fn from_toml(text: &str, file: &str) -> Result<LogFormat, CalibrateError> {
        let format: LogFormat = toml::from_str(text).map_err(|e| {
            let at = e.span().map(|s| line_col(text, s.start)).map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default();
            CalibrateError::Format { file: format!("{file}{at}"), message: e.message().trim().to_string() }
        })?;
        format.check().map_err(|message| CalibrateError::Format { file: file.to_string(), message })?;
        Ok(format)
    }

    /// The built-in format `name` (one of [`BUILT_IN`]).
    pub fn built_in(name: &str) -> Option<LogFormat> {
        let text = match name {
            "messages" => MESSAGES,
            "distance" => DISTANCE,
            "timing" => TIMING,
            _ => return None,
        };
        Some(LogFormat::from_toml(text, name).expect("the built-in formats are valid"))
    }

    /// The built-in format of a calibration program, by its file name
    /// (`messages.c` is read with `messages`).
    pub fn of_program(path: &Path) -> Option<LogFormat> {
        let stem = path.file_stem()?.to_str()?;
        BUILT_IN.contains(&stem).then(|| LogFormat::built_in(stem)).flatten()
    }

    /// The key of `role`, if records have it.
    pub fn key(&self, role: Role) -> Option<&str> {
        self.fields.get(&role).map(String::as_str)
    }

    /// Whether every record must hold `role`.
    pub fn requires(&self, role: Role) -> bool {
        self.fields.contains_key(&role) && !self.optional.contains(&role)
    }

    /// The separators of the layout.
    pub fn separators(&self) -> Vec<&str> {
        match &self.separator {
            Some(s) => s.list(),
            None => match self.layout {
                Layout::Records => vec![":"],
                Layout::Csv => vec![","],
            },
        }
    }

    /// The checks of a format: one message naming the field, the value and
    /// what is allowed.
    fn check(&self) -> Result<(), String> {
        if self.name.trim().is_empty() {
            return Err("name = \"\": allowed a non-empty name".into());
        }
        if self.fields.is_empty() {
            return Err("[fields] is empty: allowed keys for some of receiver, sender, loop, ticks, received, distance, high_gain, low_gain, set_mm".into());
        }
        for (role, key) in &self.fields {
            if key.trim().is_empty() {
                return Err(format!(
                    "fields.{} = \"\": allowed the key (or column) the log names it with",
                    role.name()
                ));
            }
        }
        let mut keys: Vec<&String> = self.fields.values().collect();
        keys.sort();
        if let Some(w) = keys.windows(2).find(|w| w[0] == w[1]) {
            return Err(format!("[fields]: key \"{}\" is given to two roles: allowed one role per key", w[0]));
        }
        let separators = self.separators();
        if separators.is_empty() || separators.iter().any(|s| s.is_empty()) {
            return Err("separator: allowed a non-empty string or a list of them".into());
        }
        for role in &self.optional {
            if !self.fields.contains_key(role) {
                return Err(format!("optional = [.., \"{}\", ..]: allowed only roles listed in [fields]", role.name()));
            }
        }
        for (role, &bits) in &self.bits {
            if !matches!(role, Role::Loop | Role::Ticks | Role::Received) {
                return Err(format!("bits.{} = {bits}: allowed only for loop, ticks and received", role.name()));
            }
            if !(2..=63).contains(&bits) {
                return Err(format!(
                    "bits.{} = {bits}: allowed 2..63 (omit it for a counter that does not wrap)",
                    role.name()
                ));
            }
        }
        match self.layout {
            Layout::Records => {
                let Some(start) = &self.start else {
                    return Err(
                        "start: missing; allowed the key that begins a record (the first line a loop prints)".into()
                    );
                };
                if !self.fields.values().any(|k| k == start) {
                    let known: Vec<&str> = self.fields.values().map(String::as_str).collect();
                    return Err(format!(
                        "start = \"{start}\": allowed one of the keys in [fields] ({})",
                        known.join(", ")
                    ));
                }
                if self.columns.is_some() {
                    return Err("columns: allowed only with layout = \"csv\"".into());
                }
            }
            Layout::Csv => {
                if self.start.is_some() {
                    return Err("start: allowed only with layout = \"records\"".into());
                }
                if let Some(cols) = &self.columns {
                    for key in self.fields.values() {
                        if !cols.contains(key) {
                            return Err(format!(
                                "columns: \"{key}\" of [fields] is not among them: allowed columns that name every field"
                            ));
                        }
                    }
                }
            }
        }
        let has = |r: Role| self.fields.contains_key(&r);
        match self.per {
            Per::Loop => {
                if has(Role::Received) && !(has(Role::Sender) && has(Role::Loop) && has(Role::Ticks)) {
                    return Err("fields.received: allowed with fields.sender, fields.loop and fields.ticks (messages per sender per second)".into());
                }
                if !(has(Role::Distance) || has(Role::Loop) && has(Role::Ticks)) {
                    return Err("per = \"loop\": allowed with fields.loop and fields.ticks (the loop count and kilo_ticks), or fields.distance".into());
                }
            }
            Per::Message => {
                if !has(Role::Sender) {
                    return Err("per = \"message\": allowed with fields.sender (who sent each message)".into());
                }
                if has(Role::Received) || has(Role::Loop) {
                    return Err(
                        "per = \"message\": fields.received and fields.loop belong to per = \"loop\" logs".into()
                    );
                }
            }
        }
        Ok(())
    }

    /// The format as TOML (what a format file holds).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a format serialises")
    }
}

/// 1-based line and column of byte `at` in `text`.
fn line_col(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// `robots/messages.c`: five `Key: value` lines a loop.
const MESSAGES: &str = r#"
name = "messages"
layout = "records"
per = "loop"
separator = ":"
start = "robot"
[fields]
receiver = "robot"
sender = "last sender"
loop = "loop"
ticks = "kilo_ticks"
received = "loops with rx"
"#;

/// `robots/distance.c`: a CSV line per message heard.
const DISTANCE: &str = r#"
name = "distance"
layout = "csv"
per = "message"
separator = ","
columns = ["robot", "set_mm", "sender", "kilo_ticks", "distance_mm", "high_gain", "low_gain"]
[fields]
receiver = "robot"
set_mm = "set_mm"
sender = "sender"
ticks = "kilo_ticks"
distance = "distance_mm"
high_gain = "high_gain"
low_gain = "low_gain"
"#;

/// `robots/timing.c`: three `Key: value` lines a loop.
const TIMING: &str = r#"
name = "timing"
layout = "records"
per = "loop"
separator = ":"
start = "loop num"
[fields]
loop = "loop num"
ticks = "ticks"
"#;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_formats_read_and_name_their_programs() {
        for name in BUILT_IN {
            let f = LogFormat::built_in(name).unwrap();
            assert_eq!(f.name, name);
            // What a format file would hold reads back to the same format.
            assert_eq!(LogFormat::from_toml(&f.to_toml(), "x").unwrap(), f);
        }
        assert_eq!(LogFormat::of_program(Path::new("/a/robots/messages.c")).unwrap().name, "messages");
        assert!(LogFormat::of_program(Path::new("robots/bee.c")).is_none());
    }

    #[test]
    fn a_bad_format_is_one_line_naming_the_field() {
        let base = "name = \"lab\"\nlayout = \"records\"\nper = \"loop\"\n";
        let err = |text: &str| LogFormat::from_toml(text, "lab.toml").unwrap_err().to_string();
        let e = err(&format!("{base}start = \"X\"\n[fields]\nloop = \"L\"\nticks = \"T\"\n"));
        assert_eq!(e, "lab.toml: start = \"X\": allowed one of the keys in [fields] (L, T)");
        let e = err(&format!("{base}start = \"L\"\n[fields]\nloop = \"L\"\n"));
        assert!(e.contains("per = \"loop\": allowed with fields.loop and fields.ticks"), "{e}");
        let e = err(&format!("{base}start = \"L\"\n[fields]\nloop = \"L\"\nticks = \"T\"\n[bits]\nticks = 1\n"));
        assert!(e.contains("bits.ticks = 1: allowed 2..63"), "{e}");
        let e = err(&format!("{base}start = \"L\"\n[fields]\nloop = \"L\"\nticks = \"L\"\n"));
        assert!(e.contains("given to two roles"), "{e}");
        // A TOML error names the line and column.
        let e = err(&format!("{base}start = \"L\"\n[fields]\nlop = \"L\"\n"));
        assert!(e.starts_with("lab.toml:6:1: unknown variant `lop`"), "{e}");
        assert!(!e.contains('\n'), "{e}");
    }
}
