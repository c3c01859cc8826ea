//! The bytes between a run and its program host: frames of a tag, a
//! little-endian `u32` payload length and the payload. Numbers are
//! little-endian, floats their IEEE bits (so records arrive bit for bit),
//! text a `u32` length and UTF-8 bytes.
//!
//! Parent to host: [`Tag::Job`]. Host to parent: [`Tag::Hello`] once, then
//! for each job its records ([`Tag::Counts`] ... [`Tag::Botinfo`], or
//! [`Tag::Networks`]) and one end: [`Tag::Done`], [`Tag::Failed`] (an error
//! of the run that the host reports and survives), or, written by a signal
//! handler, the exit hook or the watchdog, [`Tag::Died`] / [`Tag::Hung`]
//! before the host ends.

use std::io::{self, Read};

use kilobee_kilobots::contacts::Network;
use kilobee_kilolib::call::{CallSite, Callback};
use kilobee_space::PlacementError;

use crate::error::RunError;
use crate::record::{Contact, Detection, Pose, Wants};

/// The payload of [`Tag::Hello`]: what a host writes first. The parent skips
/// anything before it (an interpreter's start-up message on the descriptor).
pub(crate) const MAGIC: &[u8; 12] = b"kilobee-host";
/// Bumped whenever a frame changes.
pub(crate) const VERSION: u32 = 1;

/// What a frame holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub(crate) enum Tag {
    Hello = 1,
    Job = 2,
    Counts = 10,
    Detection = 11,
    Pose = 12,
    Contact = 13,
    Serial = 14,
    Botinfo = 15,
    Networks = 16,
    Done = 20,
    Failed = 21,
    Died = 22,
    Hung = 23,
}

impl Tag {
    fn of(b: u8) -> Option<Tag> {
        use Tag::*;
        [Hello, Job, Counts, Detection, Pose, Contact, Serial, Botinfo, Networks, Done, Failed, Died, Hung]
            .into_iter()
            .find(|t| *t as u8 == b)
    }
}

/// A frame that does not decode: a host of another kilobee, or a stream cut
/// in the middle of a frame.
#[derive(Debug)]
pub(crate) struct Malformed(pub(crate) String);

fn malformed(what: &str) -> Malformed {
    Malformed(format!("malformed frame ({what})"))
}

/// A frame under construction.
#[derive(Debug, Default)]
pub(crate) struct Enc(pub(crate) Vec<u8>);

impl Enc {
    /// Starts a frame of `tag` (its length is filled in by [`Enc::end`]).
    pub(crate) fn begin(&mut self, tag: Tag) -> usize {
        let at = self.0.len();
        self.0.push(tag as u8);
        self.0.extend_from_slice(&[0; 4]);
        at
    }

    /// Closes the frame begun at `at`.
    pub(crate) fn end(&mut self, at: usize) {
        let len = (self.0.len() - at - 5) as u32;
        self.0[at + 1..at + 5].copy_from_slice(&len.to_le_bytes());
    }

    pub(crate) fn u8(&mut self, v: u8) -> &mut Self {
        self.0.push(v);
        self
    }
    pub(crate) fn u32(&mut self, v: u32) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub(crate) fn u64(&mut self, v: u64) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub(crate) fn f64(&mut self, v: f64) -> &mut Self {
        self.u64(v.to_bits())
    }
    pub(crate) fn str(&mut self, s: &str) -> &mut Self {
        self.u32(s.len() as u32);
        self.0.extend_from_slice(s.as_bytes());
        self
    }
}

/// Reads one frame's payload.
pub(crate) struct Dec<'a> {
    bytes: &'a [u8],
}

impl<'a> Dec<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Dec { bytes }
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], Malformed> {
        if self.bytes.len() < n {
            return Err(malformed("short payload"));
        }
        let (head, rest) = self.bytes.split_at(n);
        self.bytes = rest;
        Ok(head)
    }
    pub(crate) fn u8(&mut self) -> Result<u8, Malformed> {
        Ok(self.take(1)?[0])
    }
    pub(crate) fn u32(&mut self) -> Result<u32, Malformed> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().expect("four bytes")))
    }
    pub(crate) fn u64(&mut self) -> Result<u64, Malformed> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().expect("eight bytes")))
    }
    pub(crate) fn f64(&mut self) -> Result<f64, Malformed> {
        Ok(f64::from_bits(self.u64()?))
    }
    pub(crate) fn str(&mut self) -> Result<&'a str, Malformed> {
        let n = self.u32()? as usize;
        std::str::from_utf8(self.take(n)?).map_err(|_| malformed("text not UTF-8"))
    }
}

/// Reads the next frame into `payload`; `None` at the end of the stream.
///
/// # Errors
///
/// An I/O error, or [`io::ErrorKind::InvalidData`] for an unknown tag or a
/// stream that ends inside a frame.
pub(crate) fn read_frame(r: &mut impl Read, payload: &mut Vec<u8>) -> io::Result<Option<Tag>> {
    let mut head = [0u8; 5];
    loop {
        match r.read(&mut head[..1]) {
            Ok(0) => return Ok(None),
            Ok(_) => break,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    r.read_exact(&mut head[1..])?;
    let tag = Tag::of(head[0])
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidData, format!("unknown frame tag {}", head[0])))?;
    let len = u32::from_le_bytes(head[1..].try_into().expect("four bytes")) as usize;
    payload.clear();
    payload.resize(len, 0);
    r.read_exact(payload)?;
    Ok(Some(tag))
}

/// What a job asks the host to do.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Work {
    /// Record the replicate with these recordings.
    Record(Wants),
    /// The replicate's time-integrated contact networks for these `delta_t`.
    Networks(Vec<u64>),
}

/// One replicate to run.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Job {
    pub(crate) work: Work,
    pub(crate) replicate: u64,
    /// The call time limit, ms.
    pub(crate) timeout_ms: u64,
    /// The scenario's file, for messages and relative paths.
    pub(crate) origin: String,
    /// The resolved scenario ([`crate::Scenario::to_table`] as TOML).
    pub(crate) toml: String,
}

fn wants_bits(w: Wants) -> u8 {
    [w.detections, w.trajectory, w.contacts, w.serial, w.botinfo]
        .into_iter()
        .enumerate()
        .fold(0, |b, (i, on)| b | (u8::from(on) << i))
}

fn wants_of(b: u8) -> Wants {
    let on = |i: u8| b & (1 << i) != 0;
    Wants { detections: on(0), trajectory: on(1), contacts: on(2), serial: on(3), botinfo: on(4) }
}

impl Job {
    pub(crate) fn encode(&self, e: &mut Enc) {
        let at = e.begin(Tag::Job);
        match &self.work {
            Work::Record(w) => {
                e.u8(0).u8(wants_bits(*w));
            }
            Work::Networks(d) => {
                e.u8(1).u32(d.len() as u32);
                d.iter().for_each(|&x| {
                    e.u64(x);
                });
            }
        }
        e.u64(self.replicate).u64(self.timeout_ms).str(&self.origin).str(&self.toml);
        e.end(at);
    }

    pub(crate) fn decode(d: &mut Dec) -> Result<Job, Malformed> {
        let work = match d.u8()? {
            0 => Work::Record(wants_of(d.u8()?)),
            1 => {
                let n = d.u32()?;
                Work::Networks((0..n).map(|_| d.u64()).collect::<Result<_, _>>()?)
            }
            _ => return Err(malformed("job kind")),
        };
        let (replicate, timeout_ms) = (d.u64()?, d.u64()?);
        Ok(Job { work, replicate, timeout_ms, origin: d.str()?.to_string(), toml: d.str()?.to_string() })
    }
}

/// One record of a replicate, as the emulator's observer received it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Record<'a> {
    Counts(u64, Vec<u64>),
    Detection(u32, Detection),
    Pose(Pose),
    Contact(Contact),
    Serial(u32, u64, &'a str),
    Botinfo(u32, u64, &'a str),
}

impl Record<'_> {
    pub(crate) fn encode(&self, e: &mut Enc) {
        match self {
            Record::Counts(t, counts) => {
                let at = e.begin(Tag::Counts);
                e.u64(*t).u32(counts.len() as u32);
                counts.iter().for_each(|&c| {
                    e.u64(c);
                });
                e.end(at);
            }
            Record::Detection(robot, d) => {
                let at = e.begin(Tag::Detection);
                e.u32(*robot).u64(d.window).u32(d.detected).u32(d.per_site.len() as u32);
                d.per_site.iter().for_each(|&s| {
                    e.u32(s);
                });
                e.end(at);
            }
            Record::Pose(p) => {
                let at = e.begin(Tag::Pose);
                e.u64(p.loop_index).u32(p.robot).f64(p.x).f64(p.y).f64(p.heading).u8(p.led.code());
                e.end(at);
            }
            Record::Contact(c) => {
                let at = e.begin(Tag::Contact);
                e.u64(c.window).u64(c.delta_t).u32(c.i).u32(c.j).f64(c.distance);
                e.end(at);
            }
            Record::Serial(robot, l, text) | Record::Botinfo(robot, l, text) => {
                let tag = if matches!(self, Record::Serial(..)) { Tag::Serial } else { Tag::Botinfo };
                let at = e.begin(tag);
                e.u32(*robot).u64(*l).str(text);
                e.end(at);
            }
        }
    }

    /// The record of a frame of `tag`, or `None` when `tag` is no record.
    pub(crate) fn decode<'a>(tag: Tag, d: &mut Dec<'a>) -> Result<Option<Record<'a>>, Malformed> {
        Ok(Some(match tag {
            Tag::Counts => {
                let t = d.u64()?;
                let n = d.u32()?;
                Record::Counts(t, (0..n).map(|_| d.u64()).collect::<Result<_, _>>()?)
            }
            Tag::Detection => {
                let (robot, window, detected, n) = (d.u32()?, d.u64()?, d.u32()?, d.u32()?);
                let per_site = (0..n).map(|_| d.u32()).collect::<Result<_, _>>()?;
                Record::Detection(robot, Detection { window, detected, per_site })
            }
            Tag::Pose => {
                let (loop_index, robot, x, y, heading) = (d.u64()?, d.u32()?, d.f64()?, d.f64()?, d.f64()?);
                let led = kilobee_format::Led::from_code(d.u8()?).ok_or_else(|| malformed("LED code"))?;
                Record::Pose(Pose { loop_index, robot, x, y, heading, led })
            }
            Tag::Contact => Record::Contact(Contact {
                window: d.u64()?,
                delta_t: d.u64()?,
                i: d.u32()?,
                j: d.u32()?,
                distance: d.f64()?,
            }),
            Tag::Serial => Record::Serial(d.u32()?, d.u64()?, d.str()?),
            Tag::Botinfo => Record::Botinfo(d.u32()?, d.u64()?, d.str()?),
            _ => return Ok(None),
        }))
    }
}

/// `networks[d][w]`, each a list of links.
pub(crate) fn encode_networks(e: &mut Enc, networks: &[Vec<Network>]) {
    let at = e.begin(Tag::Networks);
    e.u32(networks.len() as u32);
    for per_window in networks {
        e.u32(per_window.len() as u32);
        for net in per_window {
            e.u32(net.len() as u32);
            for &(i, j, dist) in net {
                e.u32(i).u32(j).f64(dist);
            }
        }
    }
    e.end(at);
}

pub(crate) fn decode_networks(d: &mut Dec) -> Result<Vec<Vec<Network>>, Malformed> {
    let list = |d: &mut Dec| -> Result<Network, Malformed> {
        let n = d.u32()?;
        (0..n).map(|_| Ok((d.u32()?, d.u32()?, d.f64()?))).collect()
    };
    let deltas = d.u32()?;
    (0..deltas)
        .map(|_| {
            let windows = d.u32()?;
            (0..windows).map(|_| list(d)).collect()
        })
        .collect()
}

/// What the host reports in a [`Tag::Failed`] frame: every error a replicate
/// of a C program can end with in the emulator, typed again in the parent.
pub(crate) fn encode_error(e: &mut Enc, error: &RunError) {
    let at = e.begin(Tag::Failed);
    match error {
        RunError::State { robot, state, sites, colour, .. } => {
            // No colour travels as u8::MAX (classes are 0..8).
            e.u8(1).u32(*robot).u8(*state).u64(*sites as u64).u8(colour.unwrap_or(u8::MAX));
        }
        RunError::Program { robot, fault, .. } => {
            e.u8(2).u32(*robot).str(&fault.to_string());
        }
        RunError::Param(p) => {
            e.u8(3).str(&p.field).str(&p.value).str(&p.allowed);
        }
        RunError::Placement(PlacementError::TooDense { n, radius, d, fraction }) => {
            e.u8(4).u64(*n).f64(*radius).f64(*d).f64(*fraction);
        }
        RunError::Placement(PlacementError::Stuck { n, radius, d, attempts, placed }) => {
            e.u8(5).u64(*n).f64(*radius).f64(*d).u64(*attempts).u64(*placed);
        }
        other => {
            e.u8(6).str(&other.to_string());
        }
    }
    e.end(at);
}

/// The error of a [`Tag::Failed`] frame, in replicate `replicate`.
pub(crate) fn decode_error(d: &mut Dec, replicate: u64) -> Result<RunError, Malformed> {
    Ok(match d.u8()? {
        1 => RunError::State {
            replicate,
            robot: d.u32()?,
            state: d.u8()?,
            sites: d.u64()? as usize,
            colour: Some(d.u8()?).filter(|&c| c != u8::MAX),
        },
        2 => RunError::Program { replicate, robot: d.u32()?, fault: d.str()?.to_string().into() },
        3 => RunError::Param(kilobee_model::ParamError::new(d.str()?, d.str()?, d.str()?)),
        4 => RunError::Placement(PlacementError::TooDense {
            n: d.u64()?,
            radius: d.f64()?,
            d: d.f64()?,
            fraction: d.f64()?,
        }),
        5 => RunError::Placement(PlacementError::Stuck {
            n: d.u64()?,
            radius: d.f64()?,
            d: d.f64()?,
            attempts: d.u64()?,
            placed: d.u64()?,
        }),
        6 => RunError::Host { message: d.str()?.to_string() },
        _ => return Err(malformed("error kind")),
    })
}

/// How a host ended on its own, as its last frame says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum End {
    /// A fatal signal (its number).
    Signal(i32),
    /// `exit()` (the status comes from the process's wait status).
    Exit,
    /// A call ran longer than the limit (ms).
    Hung(u64),
}

/// Room for a [`Tag::Died`] or [`Tag::Hung`] frame.
pub(crate) const END_FRAME: usize = 40;

/// The last frame, `site` the call running, written into `buf` without
/// allocating (a signal handler writes it); returns its length.
pub(crate) fn encode_end(buf: &mut [u8; END_FRAME], site: Option<CallSite>, end: End) -> usize {
    let (tag, kind, value) = match end {
        End::Signal(s) => (Tag::Died, 1u8, s as u64),
        End::Exit => (Tag::Died, 2, 0),
        End::Hung(ms) => (Tag::Hung, 3, ms),
    };
    let (has, robot, callback, loop_index) = match site {
        Some(s) => (1u8, s.robot, s.callback as u32, s.loop_index),
        None => (0, 0, 0, 0),
    };
    let mut n = 0;
    let mut put = |bytes: &[u8]| {
        buf[n..n + bytes.len()].copy_from_slice(bytes);
        n += bytes.len();
    };
    put(&[tag as u8]);
    put(&26u32.to_le_bytes());
    put(&[kind]);
    put(&value.to_le_bytes());
    put(&[has]);
    put(&robot.to_le_bytes());
    put(&callback.to_le_bytes());
    put(&loop_index.to_le_bytes());
    n
}

/// Every callback, to read one back from its code.
const CALLBACKS: [Callback; 7] = [
    Callback::Main,
    Callback::Setup,
    Callback::Loop,
    Callback::MessageTx,
    Callback::MessageTxSuccess,
    Callback::MessageRx,
    Callback::Botinfo,
];

pub(crate) fn decode_end(d: &mut Dec) -> Result<(Option<CallSite>, End), Malformed> {
    let (kind, value, has) = (d.u8()?, d.u64()?, d.u8()?);
    let (robot, code, loop_index) = (d.u32()?, d.u32()?, d.u64()?);
    let end = match kind {
        1 => End::Signal(value as i32),
        2 => End::Exit,
        3 => End::Hung(value),
        _ => return Err(malformed("end kind")),
    };
    let callback = CALLBACKS.into_iter().find(|c| *c as u32 == code);
    let site = match (has, callback) {
        (1, Some(callback)) => Some(CallSite { robot, callback, loop_index }),
        _ => None,
    };
    Ok((site, end))
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobee_format::Led;

    fn frames(e: &Enc) -> Vec<(Tag, Vec<u8>)> {
        let mut r = &e.0[..];
        let mut out = Vec::new();
        let mut payload = Vec::new();
        while let Some(tag) = read_frame(&mut r, &mut payload).unwrap() {
            out.push((tag, payload.clone()));
        }
        out
    }

    #[test]
    fn records_and_jobs_come_back_bit_for_bit() {
        let records = [
            Record::Counts(3, vec![1, 2, 32]),
            Record::Detection(4, Detection { window: 2, detected: 9, per_site: vec![3, 4] }),
            Record::Pose(Pose { loop_index: 7, robot: 1, x: 0.1 + 0.2, y: -1e-300, heading: f64::NAN, led: Led::Blue }),
            Record::Contact(Contact { window: 1, delta_t: 400, i: 2, j: 5, distance: 3.3 }),
            Record::Serial(4, 17, "x = 3, \"y\"\té"),
            Record::Botinfo(0, 0, ""),
        ];
        let mut e = Enc::default();
        records.iter().for_each(|r| r.encode(&mut e));
        let job = Job {
            work: Work::Record(Wants { detections: true, serial: true, ..Wants::default() }),
            replicate: 11,
            timeout_ms: 10_000,
            origin: "s.toml".into(),
            toml: "seed = 3\n".into(),
        };
        job.encode(&mut e);
        let nets = Job { work: Work::Networks(vec![0, 800]), ..job.clone() };
        nets.encode(&mut e);
        let got = frames(&e);
        assert_eq!(got.len(), records.len() + 2);
        for (r, (tag, payload)) in records.iter().zip(&got) {
            let back = Record::decode(*tag, &mut Dec::new(payload)).unwrap().unwrap();
            match (r, &back) {
                // NaN != NaN: compare the bits.
                (Record::Pose(a), Record::Pose(b)) => assert_eq!(a.heading.to_bits(), b.heading.to_bits()),
                _ => assert_eq!(r, &back),
            }
        }
        assert_eq!(Job::decode(&mut Dec::new(&got[6].1)).unwrap(), job);
        assert_eq!(Job::decode(&mut Dec::new(&got[7].1)).unwrap(), nets);
    }

    #[test]
    fn ends_and_errors_decode() {
        let site = CallSite { robot: 4, callback: Callback::MessageRx, loop_index: 17 };
        for (site, end) in [(Some(site), End::Signal(11)), (None, End::Exit), (Some(site), End::Hung(500))] {
            let mut buf = [0; END_FRAME];
            let n = encode_end(&mut buf, site, end);
            let mut r = &buf[..n];
            let mut payload = Vec::new();
            let tag = read_frame(&mut r, &mut payload).unwrap().unwrap();
            assert_eq!(tag, if matches!(end, End::Hung(_)) { Tag::Hung } else { Tag::Died });
            assert_eq!(decode_end(&mut Dec::new(&payload)).unwrap(), (site, end));
        }
        let mut e = Enc::default();
        encode_error(&mut e, &RunError::State { replicate: 0, robot: 3, state: 9, sites: 2, colour: None });
        encode_error(&mut e, &RunError::State { replicate: 0, robot: 4, state: 2, sites: 1, colour: Some(3) });
        let got = frames(&e);
        let back = decode_error(&mut Dec::new(&got[0].1), 5).unwrap();
        assert_eq!(back.to_string(), "replicate 5: robot 3 reports state 9: allowed 0..=2 (a program bug)");
        let back = decode_error(&mut Dec::new(&got[1].1), 5).unwrap();
        assert_eq!(
            back.to_string(),
            "replicate 5: robot 4 shows blue, which led_states maps to state 2, but the model has 1 site: set led_states or add a site"
        );
    }

    #[test]
    fn a_stream_cut_inside_a_frame_is_an_error_not_a_frame() {
        let mut e = Enc::default();
        Record::Serial(1, 2, "hello").encode(&mut e);
        let cut = &e.0[..e.0.len() - 2];
        let mut r = cut;
        assert!(read_frame(&mut r, &mut Vec::new()).is_err());
        let mut r: &[u8] = &[99, 0, 0, 0, 0];
        assert!(read_frame(&mut r, &mut Vec::new()).is_err());
    }
}
