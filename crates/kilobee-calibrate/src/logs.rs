//! Serial logs read into records and runs, the same code for a real robot's
//! capture and the emulator's serial lines.
//!
//! Reading is forgiving where real captures are messy and strict where a
//! log cannot be what the format says:
//!
//! - **Truncated or garbled records** (a capture that starts or stops in the
//!   middle of a loop's lines, a line without its value, a key seen twice
//!   because lines were lost) are left out, each noted with its file and
//!   line; the records around them are kept.
//! - **Several receivers in one file** (each logged in turn on one cable):
//!   a new receiver id starts a new run.
//! - **Restarts**: a loop count that does not go forward (or, in a log
//!   without loop counts, `kilo_ticks` going back) starts a new run of the
//!   same receiver.
//! - **Counters that wrap** (`bits` in the format): each step is read modulo
//!   `2^bits`, so `32767` then `-32768` is one tick forward.
//! - **Inconsistent records** within a run (`kilo_ticks` going back while the
//!   loop count goes on, a count of loops with a message that falls or grows
//!   faster than the loops: the tail of one receiver's record spliced onto
//!   another's) are left out and noted.
//! - A file with no complete record is an error naming its first line that
//!   does not fit.

use std::path::Path;

use crate::CalibrateError;
use crate::format::{Layout, LogFormat, Per, Role};

/// One record, its counters unwrapped once it is in a [`Run`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Record {
    /// 1-based line of its first line in the log.
    pub line: usize,
    /// The value of each role ([`Role::ALL`] order), where the record has it.
    pub values: [Option<i64>; 9],
    /// Bytes the robot printed for it (its lines with their newlines).
    pub bytes: u32,
}

impl Record {
    fn new(line: usize) -> Self {
        Record { line, values: [None; 9], bytes: 0 }
    }

    /// The value of `role`.
    pub fn get(&self, role: Role) -> Option<i64> {
        self.values[index(role)]
    }

    fn set(&mut self, role: Role, v: i64) {
        self.values[index(role)] = Some(v);
    }
}

fn index(role: Role) -> usize {
    Role::ALL.iter().position(|&r| r == role).expect("every role is in ALL")
}

/// A record left out, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Dropped {
    /// 1-based line of the record (or of the line that broke it).
    pub line: usize,
    /// Why, in a few words.
    pub why: String,
}

/// Consecutive records of one receiver between restarts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Run {
    /// The receiver's id (the robot that logged).
    pub receiver: i64,
    /// Its records in order, counters unwrapped.
    pub records: Vec<Record>,
}

/// A log read into runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Log {
    /// The file (or the simulated robot) it came from, for messages.
    pub name: String,
    /// Its runs in order.
    pub runs: Vec<Run>,
    /// Complete records read (before the consistency checks).
    pub records: usize,
    /// Records left out.
    pub dropped: Vec<Dropped>,
    /// Runs that began with a restart of the same receiver.
    pub restarts: usize,
}

impl Log {
    /// A one-line note of what was left out, if anything: the count and the
    /// first few places.
    pub fn note(&self) -> Option<String> {
        if self.dropped.is_empty() && self.restarts == 0 {
            return None;
        }
        let mut parts = Vec::new();
        if !self.dropped.is_empty() {
            let first: Vec<String> =
                self.dropped.iter().take(3).map(|d| format!("{}:{}: {}", self.name, d.line, d.why)).collect();
            let more = if self.dropped.len() > 3 { ", ..." } else { "" };
            parts.push(format!("{} record(s) left out ({}{more})", self.dropped.len(), first.join("; ")));
        }
        if self.restarts > 0 {
            parts.push(format!("{} restart(s)", self.restarts));
        }
        Some(format!("{}: {}", self.name, parts.join(", ")))
    }
}

/// Reads the log at `path` in `format`.
///
/// # Errors
///
/// [`CalibrateError::Log`] when the file cannot be read or holds no complete
/// record (naming its first line that does not fit).
pub fn read_log(path: &Path, format: &LogFormat) -> Result<Log, CalibrateError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| CalibrateError::Log {
        file: name.clone(),
        line: 0,
        message: format!("cannot read: {e}"),
    })?;
    let text = String::from_utf8_lossy(&bytes);
    parse_text(&name, &text, format, 0)
}

/// Reads a log's text; `receiver` is the id of records without a receiver
/// field (a one-robot log).
///
/// # Errors
///
/// As [`read_log`].
pub fn parse_text(name: &str, text: &str, format: &LogFormat, receiver: i64) -> Result<Log, CalibrateError> {
    let mut parser = Parser::new(format);
    for (i, line) in text.lines().enumerate() {
        parser.line(i + 1, line);
    }
    parser.finish(name, receiver)
}

/// Reads a log line by line (the emulator's serial lines arrive so).
#[derive(Debug)]
pub struct Parser<'f> {
    format: &'f LogFormat,
    /// `(role, key)` of each field.
    keys: Vec<(Role, String)>,
    separators: Vec<String>,
    current: Option<Record>,
    records: Vec<Record>,
    dropped: Vec<Dropped>,
    /// CSV: the column of each role, once a header (or `columns`) gave them,
    /// and the number of columns.
    columns: Option<(Vec<(Role, usize)>, usize)>,
    /// The first line that did not fit, for the error of a log without records.
    first_unfit: Option<(usize, String)>,
}

impl<'f> Parser<'f> {
    /// A parser of `format`.
    pub fn new(format: &'f LogFormat) -> Self {
        let keys = format.fields.iter().map(|(&r, k)| (r, k.clone())).collect();
        let separators = format.separators().into_iter().map(String::from).collect();
        let mut p = Parser {
            format,
            keys,
            separators,
            current: None,
            records: Vec::new(),
            dropped: Vec::new(),
            columns: None,
            first_unfit: None,
        };
        if let Some(cols) = &format.columns {
            p.columns = Some(p.map_columns(cols));
        }
        p
    }

    fn unfit(&mut self, line: usize, text: &str) {
        if self.first_unfit.is_none() {
            let shown: String = text.chars().take(60).collect();
            self.first_unfit = Some((line, shown));
        }
    }

    fn map_columns(&self, cols: &[String]) -> (Vec<(Role, usize)>, usize) {
        let map = self.keys.iter().filter_map(|(r, k)| cols.iter().position(|c| c == k).map(|i| (*r, i))).collect();
        (map, cols.len())
    }

    /// Reads line `number` (1-based) of the log.
    pub fn line(&mut self, number: usize, text: &str) {
        match self.format.layout {
            Layout::Records => self.record_line(number, text),
            Layout::Csv => self.csv_line(number, text),
        }
    }

    fn drop_current(&mut self, line: usize, why: String) {
        if let Some(r) = self.current.take() {
            self.dropped.push(Dropped { line: r.line.min(line), why });
        }
    }

    /// Closes the record in progress: kept when complete.
    fn close(&mut self) {
        if let Some(r) = self.current.take() {
            let missing: Vec<&str> = self
                .keys
                .iter()
                .filter(|(role, _)| self.format.requires(*role) && r.get(*role).is_none())
                .map(|(_, k)| k.as_str())
                .collect();
            if missing.is_empty() {
                self.records.push(r);
            } else {
                self.dropped
                    .push(Dropped { line: r.line, why: format!("truncated record (no {})", missing.join(", ")) });
            }
        }
    }

    fn record_line(&mut self, number: usize, raw: &str) {
        let text = unquote(raw);
        if text.is_empty() {
            return;
        }
        let split =
            self.separators.iter().filter_map(|s| text.find(s.as_str()).map(|i| (i, s.len()))).min_by_key(|&(i, _)| i);
        let Some((at, len)) = split else {
            self.unfit(number, text);
            if self.current.is_some() {
                self.drop_current(number, format!("line {number} `{}` has no value", short(text)));
            }
            return;
        };
        let (key, value) = (text[..at].trim(), text[at + len..].trim());
        let bytes = match &self.format.wire_separator {
            Some(w) => key.len() + w.len() + value.len() + 1,
            None => text.len() + 1,
        } as u32;
        let role = self.keys.iter().find(|(_, k)| k == key).map(|(r, _)| *r);
        let is_start = self.format.start.as_deref() == Some(key);
        if is_start {
            self.close();
            self.current = Some(Record::new(number));
        }
        let Some(current) = self.current.as_mut() else {
            if role.is_none() && !is_start {
                self.unfit(number, text);
            }
            return;
        };
        current.bytes += bytes;
        let Some(role) = role else { return };
        if current.get(role).is_some() {
            self.drop_current(number, format!("`{key}` twice (lines lost at line {number})"));
            return;
        }
        match value.parse::<i64>() {
            Ok(v) => current.set(role, v),
            Err(_) => {
                self.unfit(number, text);
                self.drop_current(number, format!("`{key}` = `{}` is not a whole number", short(value)));
            }
        }
    }

    fn csv_line(&mut self, number: usize, raw: &str) {
        let text = raw.trim();
        if text.is_empty() {
            return;
        }
        let sep = self.separators[0].clone();
        let cells: Vec<&str> = text.split(sep.as_str()).map(unquote).collect();
        // A header: every field's column is named.
        if self.keys.iter().all(|(_, k)| cells.contains(&k.as_str())) {
            let cols: Vec<String> = cells.iter().map(|c| c.to_string()).collect();
            self.columns = Some(self.map_columns(&cols));
            return;
        }
        let Some((map, width)) = self.columns.clone() else {
            self.unfit(number, text);
            return;
        };
        if cells.len() != width {
            self.unfit(number, text);
            self.dropped
                .push(Dropped { line: number, why: format!("{} columns where the header has {width}", cells.len()) });
            return;
        }
        let mut r = Record::new(number);
        r.bytes = text.len() as u32 + 1;
        for (role, i) in map {
            let cell = cells[i];
            if cell.is_empty() && !self.format.requires(role) {
                continue;
            }
            match cell.parse::<i64>() {
                Ok(v) => r.set(role, v),
                Err(_) => {
                    self.unfit(number, text);
                    let key = &self.keys.iter().find(|(k, _)| *k == role).expect("mapped").1;
                    self.dropped.push(Dropped {
                        line: number,
                        why: format!("`{key}` = `{}` is not a whole number", short(cell)),
                    });
                    return;
                }
            }
        }
        self.records.push(r);
    }

    /// The log read so far, in runs; `receiver` is the id of records without
    /// a receiver field.
    ///
    /// # Errors
    ///
    /// [`CalibrateError::Log`] when no record was complete.
    pub fn finish(mut self, name: &str, receiver: i64) -> Result<Log, CalibrateError> {
        self.close();
        if self.records.is_empty() {
            let (line, message) = match self.first_unfit.take() {
                Some((line, text)) => {
                    (line, format!("`{text}` is not a record of format \"{}\" ({})", self.format.name, self.expects()))
                }
                None => (0, format!("no complete record of format \"{}\" ({})", self.format.name, self.expects())),
            };
            return Err(CalibrateError::Log { file: name.to_string(), line, message });
        }
        let records = self.records.len();
        let (runs, mut dropped, restarts) = runs(self.records, self.format, receiver);
        self.dropped.append(&mut dropped);
        self.dropped.sort_by_key(|d| d.line);
        Ok(Log { name: name.to_string(), runs, records, dropped: self.dropped, restarts })
    }

    /// What a record of the format looks like, for messages.
    fn expects(&self) -> String {
        let keys: Vec<&str> = self.keys.iter().map(|(_, k)| k.as_str()).collect();
        match self.format.layout {
            Layout::Records => format!(
                "records of `KEY{}VALUE` lines from `{}` on, keys {}",
                self.separators[0],
                self.format.start.as_deref().unwrap_or(""),
                keys.join(", ")
            ),
            Layout::Csv => format!("CSV lines with the columns {}", keys.join(", ")),
        }
    }
}

/// A line without its line end, surrounding blanks and one pair of
/// surrounding double quotes.
fn unquote(raw: &str) -> &str {
    let t = raw.trim();
    let t = t.strip_prefix('"').and_then(|s| s.strip_suffix('"')).unwrap_or(t);
    t.trim()
}

fn short(s: &str) -> String {
    let mut t: String = s.chars().take(40).collect();
    if s.chars().count() > 40 {
        t.push_str("...");
    }
    t
}

/// The step from `prev` to `next` of a counter printed with `bits` bits
/// (absent: plain difference): `next - prev` modulo `2^bits`, read in
/// `[-2^(bits-1), 2^(bits-1))`.
pub fn wrapped_step(prev: i64, next: i64, bits: Option<u32>) -> i64 {
    let d = next.wrapping_sub(prev);
    match bits {
        Some(b) if b < 64 => {
            let m = 1i64 << b;
            let r = d.rem_euclid(m);
            if r >= m / 2 { r - m } else { r }
        }
        _ => d,
    }
}

/// Records split into runs: a new receiver or a restart starts one;
/// counters unwrapped; inconsistent records left out.
fn runs(records: Vec<Record>, format: &LogFormat, default_receiver: i64) -> (Vec<Run>, Vec<Dropped>, usize) {
    let bits = |role| format.bits.get(&role).copied();
    let mut out: Vec<Run> = Vec::new();
    let mut dropped = Vec::new();
    let mut restarts = 0;
    // The raw values of the last record kept in the current run.
    let mut last_raw: Option<Record> = None;
    for rec in records {
        let receiver = rec.get(Role::Receiver).unwrap_or(default_receiver);
        let set = rec.get(Role::SetMm);
        let same = out.last().is_some_and(|r| r.receiver == receiver)
            && last_raw.as_ref().is_some_and(|l| l.get(Role::SetMm) == set);
        if !same {
            out.push(Run { receiver, records: vec![rec.clone()] });
            last_raw = Some(rec);
            continue;
        }
        let prev_raw = last_raw.as_ref().expect("a run has a last record");
        let run = out.last_mut().expect("a run");
        let prev = run.records.last().expect("a run has a record");
        let step = |role: Role| match (prev_raw.get(role), rec.get(role)) {
            (Some(a), Some(b)) => Some(wrapped_step(a, b, bits(role))),
            _ => None,
        };
        let (dl, dt, dm) = (step(Role::Loop), step(Role::Ticks), step(Role::Received));
        let restart = match format.per {
            Per::Loop => dl.is_some_and(|d| d <= 0),
            Per::Message => dt.is_some_and(|d| d < 0),
        };
        if restart {
            restarts += 1;
            out.push(Run { receiver, records: vec![rec.clone()] });
            last_raw = Some(rec);
            continue;
        }
        if dt.is_some_and(|d| d < 0) {
            dropped.push(Dropped { line: rec.line, why: "kilo_ticks went back while the loop count went on".into() });
            continue;
        }
        if let (Some(dm), Some(dl)) = (dm, dl)
            && (dm < 0 || dm > dl)
        {
            dropped.push(Dropped {
                line: rec.line,
                why: format!("loops with a message {} by {dm} in {dl} loop(s)", if dm < 0 { "fell" } else { "rose" }),
            });
            continue;
        }
        let mut kept = rec.clone();
        for (role, d) in [(Role::Loop, dl), (Role::Ticks, dt), (Role::Received, dm)] {
            if let (Some(d), Some(p)) = (d, prev.get(role)) {
                kept.set(role, p + d);
            }
        }
        run.records.push(kept);
        last_raw = Some(rec);
    }
    (out, dropped, restarts)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nestsite() -> LogFormat {
        LogFormat::from_toml(
            r#"
name = "nestsite-messages"
layout = "records"
per = "loop"
separator = ","
wire_separator = ": "
start = "ID"
[fields]
receiver = "ID"
sender = "Neighbor ID"
loop = "Contador"
ticks = "Ticks"
received = "Messages Received"
[bits]
loop = 16
ticks = 16
received = 16
"#,
            "nestsite.toml",
        )
        .unwrap()
    }

    fn rec(id: i64, from: i64, lp: i64, t: i64, m: i64) -> String {
        format!(
            "\"ID, {id}\"\n\"Neighbor ID, {from}\"\n\"Contador, {lp}\"\n\"Ticks, {t}\"\n\"Messages Received, {m}\"\n"
        )
    }

    fn values(log: &Log, role: Role) -> Vec<Vec<i64>> {
        log.runs.iter().map(|r| r.records.iter().map(|x| x.get(role).unwrap()).collect()).collect()
    }

    #[test]
    fn records_of_quoted_key_value_lines_with_the_bytes_the_robot_printed() {
        let text = format!("{}{}", rec(34, 9, 1, 50, 0), rec(34, 9, 2, 51, 1));
        let log = parse_text("a.csv", &text, &nestsite(), 0).unwrap();
        assert_eq!((log.records, log.runs.len()), (2, 1));
        let r = &log.runs[0].records[1];
        assert_eq!(r.line, 6);
        assert_eq!([r.get(Role::Receiver), r.get(Role::Sender), r.get(Role::Received)], [Some(34), Some(9), Some(1)]);
        // "ID: 34\n" 7 + "Neighbor ID: 9\n" 15 + "Contador: 2\n" 12 + "Ticks: 51\n" 10 + "Messages Received: 1\n" 21.
        assert_eq!(r.bytes, 7 + 15 + 12 + 10 + 21);
        assert!(log.note().is_none());
    }

    #[test]
    fn a_capture_that_starts_and_ends_mid_record_keeps_the_whole_ones() {
        // Starts at a record's last line, a line without its value inside the
        // second record, ends after a record's Ticks.
        let text = format!(
            "\"Messages Received, 3\"\n{}\"ID, 34\"\n\"Neighbor ID, 9\"\nMessages Received\n\"Ticks, 52\"\n{}\"ID, 34\"\n\"Neighbor ID, 9\"\n\"Contador, 9\"\n\"Ticks, 60\"\n",
            rec(34, 9, 1, 50, 0),
            rec(34, 9, 8, 59, 2)
        );
        let log = parse_text("a.csv", &text, &nestsite(), 0).unwrap();
        assert_eq!(values(&log, Role::Loop), [vec![1, 8]]);
        let why: Vec<(usize, &str)> = log.dropped.iter().map(|d| (d.line, d.why.as_str())).collect();
        assert_eq!(
            why,
            [(7, "line 9 `Messages Received` has no value"), (16, "truncated record (no Messages Received)")]
        );
        assert!(log.note().unwrap().starts_with("a.csv: 2 record(s) left out (a.csv:7: line 9"), "{:?}", log.note());
    }

    #[test]
    fn ticks_that_wrap_at_16_bits_are_unwrapped_and_a_restart_starts_a_run() {
        let text = [
            rec(5, 1, 100, 32766, 10),
            rec(5, 1, 101, 32767, 10),
            rec(5, 1, 102, -32768, 11),
            rec(5, 1, 103, -32767, 12),
            // Restart: the loop count starts again.
            rec(5, 1, 1, 3, 0),
            rec(5, 1, 2, 4, 1),
        ]
        .concat();
        let log = parse_text("w.csv", &text, &nestsite(), 0).unwrap();
        assert_eq!(log.restarts, 1);
        assert_eq!(values(&log, Role::Ticks), [vec![32766, 32767, 32768, 32769], vec![3, 4]]);
        assert_eq!(values(&log, Role::Received), [vec![10, 10, 11, 12], vec![0, 1]]);
        // The loop count wraps too: 32767 then -32768 is one loop on.
        let text = [rec(5, 1, 32767, 9000, 4), rec(5, 1, -32768, 9001, 5)].concat();
        let log = parse_text("w.csv", &text, &nestsite(), 0).unwrap();
        assert_eq!(values(&log, Role::Loop), [vec![32767, 32768]]);
    }

    #[test]
    fn receivers_in_turn_are_runs_and_a_spliced_record_is_left_out() {
        // The capture of receiver 34 ends; its last record's "Messages
        // Received" belongs to receiver 31, whose capture begins.
        let text = format!(
            "{}\"ID, 34\"\n\"Neighbor ID, 29\"\n\"Contador, 3430\"\n\"Ticks, 2013\"\n\"Messages Received, 28\"\n{}",
            rec(34, 29, 3429, 2012, 291),
            rec(31, 9, 328, 200, 28)
        );
        let log = parse_text("r.csv", &text, &nestsite(), 0).unwrap();
        let ids: Vec<i64> = log.runs.iter().map(|r| r.receiver).collect();
        assert_eq!(ids, [34, 31]);
        assert_eq!(log.dropped.len(), 1);
        assert_eq!(log.dropped[0].line, 6);
        assert_eq!(log.dropped[0].why, "loops with a message fell by -263 in 1 loop(s)");
        assert_eq!(log.restarts, 0);
    }

    #[test]
    fn a_file_of_another_format_is_an_error_at_its_first_line() {
        let e = parse_text("x.csv", "window 3 heard 27 robots\nmore\n", &nestsite(), 0).unwrap_err().to_string();
        assert_eq!(
            e,
            "x.csv:1: `window 3 heard 27 robots` is not a record of format \"nestsite-messages\" (records of `KEY,VALUE` lines from `ID` on, keys ID, Neighbor ID, Contador, Ticks, Messages Received)"
        );
    }

    #[test]
    fn csv_with_a_header_and_without_one() {
        let f = LogFormat::built_in("distance").unwrap();
        let text = "robot,set_mm,sender,kilo_ticks,distance_mm,high_gain,low_gain\n3,40,7,100,52,812,190\n3,40,7,116,garbage,1,1\n3,40,7\n3,40,7,132,51,820,191\n";
        let log = parse_text("d.csv", text, &f, 0).unwrap();
        assert_eq!(log.runs.len(), 1);
        assert_eq!(values(&log, Role::Distance), [vec![52, 51]]);
        assert_eq!(values(&log, Role::HighGain), [vec![812, 820]]);
        let lines: Vec<usize> = log.dropped.iter().map(|d| d.line).collect();
        assert_eq!(lines, [3, 4]);
        // The built-in format names its columns: a capture without the header reads.
        let log = parse_text("d.csv", "3,40,7,100,52,812,190\n", &f, 0).unwrap();
        assert_eq!(log.records, 1);
        // A restart (kilo_ticks back) starts a run; another set distance too.
        let text = "3,40,7,100,52,812,190\n3,40,7,10,52,812,190\n3,50,7,20,61,700,160\n";
        let log = parse_text("d.csv", text, &f, 0).unwrap();
        assert_eq!((log.runs.len(), log.restarts), (3, 1));
    }

    #[test]
    fn steps_modulo_the_printed_width() {
        assert_eq!(wrapped_step(32767, -32768, Some(16)), 1);
        assert_eq!(wrapped_step(-32768, 32767, Some(16)), -1);
        assert_eq!(wrapped_step(65535, 0, Some(16)), 1);
        assert_eq!(wrapped_step(10, 5, None), -5);
        assert_eq!(wrapped_step(100, 40000, Some(16)), 39900 - 65536);
    }
}
