//! The files of a run: each record type serialised as CSV, streamed to disk
//! while replicates run.
//!
//! | file | columns ([`kilobee_format::columns`]) | when |
//! |---|---|---|
//! | `timeseries.csv` | `replicate,step,f_0..f_k`; without a model `replicate,window,off,red,..,cyan` (robots per camera colour) | always |
//! | `detections.csv` | `replicate,window,robot,detected,site_1..site_k` (without a model no sites: rows only of programs that report detections) | kilobots |
//! | `trajectory.csv` | [`TRAJECTORY_HEADER`] | kilobots or quenched, `record.trajectory_every > 0` (quenched: `loop` is the step, heading 0, the LED the state's colour, [`kilobee_format::Led::of_state`]) |
//! | `contacts.csv` | [`CONTACTS_HEADER`] | kilobots, `record.contacts_delta_t` |
//! | `serial.csv` | [`SERIAL_HEADER`] | kilobots with a C program: every line a robot printed (kilolib's `debug.h`), by replicate, loop, robot |
//! | `botinfo.csv` | [`BOTINFO_HEADER`] | kilobots with a C program, `record.trajectory_every > 0`: Kilombo's `botinfo` text of each robot at each frame (none when the program has no botinfo callback) |
//!
//! Which files a scenario's run writes is [`Scenario::recordings`]: the Rust
//! controllers never print, so their runs write no `serial.csv`.
//!
//! Each replicate in flight writes into its own [`Spool`]: memory up to
//! [`SPILL`] bytes, then a temporary file beside the output. Spools are
//! copied to the files in replicate order, so the bytes do not depend on the
//! thread count and memory stays bounded however long a replicate runs.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use kilobee_format::columns::{
    BOTINFO_HEADER, CONTACTS_HEADER, SERIAL_HEADER, TRAJECTORY_HEADER, camera_timeseries_header, detections_header,
    timeseries_header,
};
use kilobee_format::trajectory::{self, Robot};
use kilobee_format::{OutputDir, Row};

use crate::error::RunError;
use crate::record::{Contact, Detection, Pose, Recorder, Wants};
use crate::run::{Summary, run_with};
use crate::scenario::Scenario;

/// Bytes a spool keeps in memory before it moves to a file.
pub const SPILL: usize = 256 * 1024;

/// One replicate's bytes for one file: in memory up to [`SPILL`] bytes, then
/// in a temporary file of the spool directory (removed when dropped).
#[derive(Debug)]
pub struct Spool {
    memory: Vec<u8>,
    file: Option<(PathBuf, BufWriter<File>)>,
    dir: Option<PathBuf>,
    name: String,
}

impl Spool {
    /// A spool named `name` (unique among spools alive at once) that spills
    /// into `dir`; without a directory it stays in memory.
    pub fn new(dir: Option<&Path>, name: String) -> Self {
        Spool { memory: Vec::new(), file: None, dir: dir.map(Path::to_path_buf), name }
    }

    /// Appends the spooled bytes to `sink`.
    ///
    /// # Errors
    ///
    /// When reading the spill file or writing fails.
    pub fn drain_into(mut self, sink: &mut dyn Write) -> io::Result<()> {
        if let Some((path, w)) = self.file.as_mut() {
            w.flush()?;
            io::copy(&mut File::open(&*path)?, sink)?;
        }
        sink.write_all(&self.memory)
    }
}

impl Write for Spool {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if let Some((_, w)) = self.file.as_mut() {
            return w.write(buf);
        }
        self.memory.extend_from_slice(buf);
        if self.memory.len() > SPILL
            && let Some(dir) = &self.dir
        {
            let path = dir.join(format!(".{}.tmp", self.name));
            let mut w = BufWriter::new(File::create(&path)?);
            kilobee_format::output::track(&path);
            w.write_all(&self.memory)?;
            self.memory = Vec::new();
            self.file = Some((path, w));
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        match self.file.as_mut() {
            Some((_, w)) => w.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for Spool {
    fn drop(&mut self) {
        if let Some((path, _)) = self.file.take() {
            let _ = fs::remove_file(&path);
            kilobee_format::output::untrack(&path);
        }
    }
}

/// Serialises one replicate's records as CSV rows into spools.
#[derive(Debug)]
pub struct CsvRecorder {
    replicate: u64,
    /// Whether detection rows carry counts per site (runs of the model).
    sites: bool,
    row: Row,
    /// `timeseries.csv` rows of this replicate.
    pub timeseries: Spool,
    /// `detections.csv` rows, when recorded.
    pub detections: Option<Spool>,
    /// `trajectory.csv` rows, when recorded.
    pub trajectory: Option<Spool>,
    /// `contacts.csv` rows, when recorded.
    pub contacts: Option<Spool>,
    /// `serial.csv` rows, when recorded.
    pub serial: Option<Spool>,
    /// `botinfo.csv` rows, when recorded.
    pub botinfo: Option<Spool>,
}

impl CsvRecorder {
    /// Spools for the files `wants` asks for (the time series always);
    /// detection rows with their counts per site when `sites` (a run of the
    /// model: a camera run has no sites).
    pub fn new(replicate: u64, wants: Wants, sites: bool, dir: Option<&Path>) -> Self {
        let spool = |name: &str| Spool::new(dir, format!("{name}.{replicate}"));
        CsvRecorder {
            replicate,
            sites,
            row: Row::new(),
            timeseries: spool("timeseries"),
            detections: wants.detections.then(|| spool("detections")),
            trajectory: wants.trajectory.then(|| spool("trajectory")),
            contacts: wants.contacts.then(|| spool("contacts")),
            serial: wants.serial.then(|| spool("serial")),
            botinfo: wants.botinfo.then(|| spool("botinfo")),
        }
    }
}

impl Recorder for CsvRecorder {
    /// Whole counts (a camera run: its `Tally` hands on counts, not fractions).
    fn counts(&mut self, window: u64, counts: &[u64]) -> io::Result<()> {
        self.row.int(self.replicate).int(window);
        counts.iter().for_each(|&c| {
            self.row.int(c);
        });
        self.row.write_to(&mut self.timeseries)
    }

    fn fractions(&mut self, step: u64, f: &[f64]) -> io::Result<()> {
        self.row.int(self.replicate).int(step);
        f.iter().for_each(|&x| {
            self.row.float(x);
        });
        self.row.write_to(&mut self.timeseries)
    }

    fn detection(&mut self, robot: u32, d: &Detection) -> io::Result<()> {
        let Some(out) = self.detections.as_mut() else { return Ok(()) };
        self.row.int(self.replicate).int(d.window).int(robot).int(d.detected);
        if self.sites {
            d.per_site.iter().for_each(|&s| {
                self.row.int(s);
            });
        }
        self.row.write_to(out)
    }

    fn pose(&mut self, p: &Pose) -> io::Result<()> {
        let Some(out) = self.trajectory.as_mut() else { return Ok(()) };
        let robot = Robot { id: p.robot, x: p.x, y: p.y, heading: p.heading, led: p.led };
        trajectory::push_row(&mut self.row, self.replicate, p.loop_index, &robot).write_to(out)
    }

    fn contact(&mut self, c: &Contact) -> io::Result<()> {
        let Some(out) = self.contacts.as_mut() else { return Ok(()) };
        self.row.int(self.replicate).int(c.window).int(c.delta_t).int(c.i).int(c.j).float(c.distance);
        self.row.write_to(out)
    }

    fn serial(&mut self, robot: u32, loop_index: u64, line: &str) -> io::Result<()> {
        let Some(out) = self.serial.as_mut() else { return Ok(()) };
        self.row.int(self.replicate).int(loop_index).int(robot).text(line);
        self.row.write_to(out)
    }

    fn botinfo(&mut self, robot: u32, loop_index: u64, text: &str) -> io::Result<()> {
        let Some(out) = self.botinfo.as_mut() else { return Ok(()) };
        self.row.int(self.replicate).int(loop_index).int(robot).text(text);
        self.row.write_to(out)
    }
}

/// Where a run's files go. Every level writes `timeseries`; the kilobots
/// level also writes the others that are given.
pub struct Sinks<'a> {
    /// Where `timeseries.csv` goes (always written).
    pub timeseries: &'a mut dyn Write,
    /// Where `detections.csv` goes (kilobots), or nowhere.
    pub detections: Option<&'a mut dyn Write>,
    /// Where `trajectory.csv` goes (kilobots, quenched), or nowhere.
    pub trajectory: Option<&'a mut dyn Write>,
    /// Where `contacts.csv` goes (kilobots), or nowhere.
    pub contacts: Option<&'a mut dyn Write>,
    /// Where `serial.csv` goes (kilobots, C programs), or nowhere.
    pub serial: Option<&'a mut dyn Write>,
    /// Where `botinfo.csv` goes (kilobots, C programs), or nowhere.
    pub botinfo: Option<&'a mut dyn Write>,
    /// Directory for spill files, so long replicates are streamed to disk
    /// instead of held in memory; `None` keeps them in memory.
    pub spool: Option<&'a Path>,
}

impl<'a> Sinks<'a> {
    /// Only a time series.
    pub fn timeseries(timeseries: &'a mut dyn Write) -> Self {
        Sinks {
            timeseries,
            detections: None,
            trajectory: None,
            contacts: None,
            serial: None,
            botinfo: None,
            spool: None,
        }
    }
}

/// Runs every replicate of `scenario` and writes its CSV files (headers
/// first) to `sinks`, in replicate order; returns the summary.
///
/// # Errors
///
/// As [`run_with`].
///
/// # Complexity
///
/// As [`run_with`]; memory at most [`crate::run::CHUNK`] x 6 x [`SPILL`]
/// bytes of spools with a spool directory, whatever the number of steps.
pub fn write(scenario: &Scenario, sinks: &mut Sinks, progress: &(dyn Fn() + Sync)) -> Result<Summary, RunError> {
    let made = scenario.recordings();
    let wants = Wants {
        detections: made.detections && sinks.detections.is_some(),
        trajectory: made.trajectory && sinks.trajectory.is_some(),
        contacts: made.contacts && sinks.contacts.is_some(),
        serial: made.serial && sinks.serial.is_some(),
        botinfo: made.botinfo && sinks.botinfo.is_some(),
    };
    let (timeseries, k) = match scenario.model() {
        Some(m) => (timeseries_header(m.k()), m.k()),
        None => (camera_timeseries_header(&scenario.state_names()), 0),
    };
    writeln!(sinks.timeseries, "{timeseries}")?;
    let headers = [
        detections_header(k),
        TRAJECTORY_HEADER.into(),
        CONTACTS_HEADER.into(),
        SERIAL_HEADER.into(),
        BOTINFO_HEADER.into(),
    ];
    for (sink, header) in optional(sinks).into_iter().zip(headers) {
        if let Some(w) = sink {
            writeln!(w, "{header}")?;
        }
    }
    let spool = sinks.spool;
    let summary = run_with(
        scenario,
        wants,
        |r| Ok(CsvRecorder::new(r, wants, scenario.model().is_some(), spool)),
        |_, rec, _| {
            rec.timeseries.drain_into(sinks.timeseries)?;
            let spools = [rec.detections, rec.trajectory, rec.contacts, rec.serial, rec.botinfo];
            for (spool, sink) in spools.into_iter().zip(optional(sinks)) {
                if let (Some(b), Some(s)) = (spool, sink) {
                    b.drain_into(*s)?;
                }
            }
            Ok(())
        },
        progress,
    )?;
    sinks.timeseries.flush()?;
    for s in optional(sinks).into_iter().flatten() {
        s.flush()?;
    }
    Ok(summary)
}

/// The optional sinks, in the order of [`OPTIONAL`].
fn optional<'s, 'a>(sinks: &'s mut Sinks<'a>) -> [&'s mut Option<&'a mut dyn Write>; 5] {
    [&mut sinks.detections, &mut sinks.trajectory, &mut sinks.contacts, &mut sinks.serial, &mut sinks.botinfo]
}

/// The files besides `timeseries.csv`, in the order of the [`Sinks`] fields.
const OPTIONAL: [&str; 5] = ["detections.csv", "trajectory.csv", "contacts.csv", "serial.csv", "botinfo.csv"];

/// Every file a run may write: a new run into a directory removes those of
/// an earlier run it does not write itself.
pub const RUN_FILES: [&str; 8] = [
    "timeseries.csv",
    "detections.csv",
    "trajectory.csv",
    "contacts.csv",
    "serial.csv",
    "botinfo.csv",
    "summary.json",
    "scenario.toml",
];

/// The files a scenario's run writes, by name.
pub fn file_names(scenario: &Scenario) -> Vec<&'static str> {
    let m = scenario.recordings();
    let made = [m.detections, m.trajectory, m.contacts, m.serial, m.botinfo];
    std::iter::once("timeseries.csv").chain(OPTIONAL.into_iter().zip(made).filter(|p| p.1).map(|p| p.0)).collect()
}

/// Runs `scenario` into `out`: the CSV files of [`file_names`], spooled in
/// `out`'s directory, then `summary.json` and the resolved `scenario.toml`.
/// Nothing is final until the caller commits `out`.
///
/// # Errors
///
/// As [`run_with`], and when a file cannot be written.
pub fn write_run(scenario: &Scenario, out: &mut OutputDir, progress: &(dyn Fn() + Sync)) -> Result<Summary, RunError> {
    out.owns(&RUN_FILES);
    let names = file_names(scenario);
    let mut files: Vec<BufWriter<File>> = names.iter().map(|n| out.file(n)).collect::<io::Result<_>>()?;
    let spool = out.path().to_path_buf();
    let summary = {
        let (timeseries, rest) = files.split_first_mut().expect("a time series");
        let mut sinks = Sinks::timeseries(timeseries);
        sinks.spool = Some(&spool);
        let mut rest = names[1..].iter().zip(rest);
        let mut next = rest.next();
        for (name, sink) in OPTIONAL.iter().zip(optional(&mut sinks)) {
            if let Some((_, w)) = next.take_if(|(n, _)| *n == name) {
                *sink = Some(w as &mut dyn Write);
                next = rest.next();
            }
        }
        write(scenario, &mut sinks, progress)?
    };
    for mut f in files {
        f.flush()?;
    }
    let mut w = out.file("summary.json")?;
    serde_json::to_writer_pretty(&mut w, &summary).map_err(io::Error::other)?;
    writeln!(w)?;
    w.flush()?;
    let mut w = out.file("scenario.toml")?;
    w.write_all(scenario.to_toml().as_bytes())?;
    w.flush()?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::tests::scenario;

    #[test]
    fn timeseries_shape() {
        let mut buf = Vec::new();
        let s = write(&scenario("well-mixed"), &mut Sinks::timeseries(&mut buf), &|| {}).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "replicate,step,f_0,f_1,f_2");
        assert_eq!(lines.len(), 1 + 5 * 21);
        assert!(lines[1].starts_with("0,0,0.14285714285714285,0.42857142857142855,"));
        assert!(lines.last().unwrap().starts_with("4,20,"));
        assert_eq!(s.samples, 5 * 16);
        // The same values as the run kept in memory.
        let mem = crate::run::run(&scenario("well-mixed"), Wants::default(), &|| {}).unwrap();
        assert_eq!(mem.summary, s);
        for (line, f) in lines[1..].iter().zip(mem.replicates.iter().flat_map(|r| &r.series)) {
            let got: Vec<f64> = line.split(',').skip(2).map(|x| x.parse().unwrap()).collect();
            assert_eq!(&got, f);
        }
    }

    #[test]
    fn serial_lines_and_botinfo_texts_are_quoted_rows() {
        let wants = Wants { serial: true, botinfo: true, ..Wants::default() };
        let mut rec = CsvRecorder::new(2, wants, true, None);
        rec.serial(4, 17, "x = 3, \"y\"").unwrap();
        rec.serial(5, 17, "plain").unwrap();
        rec.botinfo(0, 20, "{\"state\": 1}").unwrap();
        let mut serial = Vec::new();
        rec.serial.take().unwrap().drain_into(&mut serial).unwrap();
        assert_eq!(String::from_utf8(serial).unwrap(), "2,17,4,\"x = 3, \"\"y\"\"\"\n2,17,5,plain\n");
        let mut botinfo = Vec::new();
        rec.botinfo.take().unwrap().drain_into(&mut botinfo).unwrap();
        assert_eq!(String::from_utf8(botinfo).unwrap(), "2,20,0,\"{\"\"state\"\": 1}\"\n");
        // Not wanted: no spool, nothing kept.
        let mut rec = CsvRecorder::new(0, Wants::default(), true, None);
        rec.serial(1, 1, "dropped").unwrap();
        assert!(rec.serial.is_none() && rec.botinfo.is_none());
    }

    #[test]
    fn the_rust_controllers_write_no_serial_log() {
        let k = scenario("kilobots").edit([("record.trajectory_every", 10.into())]).unwrap();
        assert_eq!(file_names(&k), ["timeseries.csv", "detections.csv", "trajectory.csv"]);
        let c = k.edit([("decision.controller", "c".into()), ("decision.program", "p.c".into())]).unwrap();
        assert_eq!(file_names(&c), ["timeseries.csv", "detections.csv", "trajectory.csv", "serial.csv", "botinfo.csv"]);
    }

    #[test]
    fn spools_spill_to_disk_and_drain_in_order() {
        let dir = std::env::temp_dir().join(format!("kilobee-spool-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let mut s = Spool::new(Some(&dir), "t.0".into());
        let chunk = vec![b'x'; 1000];
        let mut expect = Vec::new();
        for i in 0..(SPILL / 1000 + 5) {
            let line = [&chunk[..], format!("{i}\n").as_bytes()].concat();
            s.write_all(&line).unwrap();
            expect.extend_from_slice(&line);
        }
        assert!(dir.join(".t.0.tmp").exists(), "spilled");
        assert!(s.memory.is_empty());
        let mut out = Vec::new();
        s.drain_into(&mut out).unwrap();
        assert!(out == expect);
        assert!(!dir.join(".t.0.tmp").exists(), "removed");
        fs::remove_dir_all(&dir).unwrap();
    }
}
