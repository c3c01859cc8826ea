//! The run's side: one program host per worker thread, started on first use
//! and replaced after it died; each replicate sent as a job and its records
//! handed to the replicate's recorder as they arrive.

use std::cell::RefCell;
use std::io::{self, BufReader, Read, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, ExitStatus, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use kilobee_kilobots::contacts::Network;
use kilobee_kilolib::call::CallSite;

use super::protocol::{self, Dec, Enc, End, Job, Record, Tag, Work};
use super::{Cause, HostCommand, call_timeout, command};
use crate::error::RunError;
use crate::record::{Recorder, Wants};
use crate::scenario::Scenario;

/// Process ids of the hosts alive (not yet waited for), for [`interrupt`].
static LIVE: Mutex<Vec<u32>> = Mutex::new(Vec::new());
/// Interrupts so far: a job that saw one begin is interrupted.
static INTERRUPTS: AtomicU64 = AtomicU64::new(0);

/// Kills every live host; see [`super::interrupt`].
pub(crate) fn interrupt() {
    INTERRUPTS.fetch_add(1, Ordering::SeqCst);
    let live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
    for &pid in live.iter() {
        // SAFETY: kill(2) takes no pointers; the pid is a child not yet
        // waited for (removed from LIVE before its wait), so not reused.
        unsafe {
            libc::kill(pid as libc::pid_t, libc::SIGKILL);
        }
    }
}

/// How a job ended, when not with its records.
enum Failure {
    /// The run's own error (the host lives on).
    Run(RunError),
    /// The host is gone or unusable; this is why.
    Host(RunError),
}

/// One program host process.
struct Host {
    child: Child,
    jobs: ChildStdin,
    frames: BufReader<ChildStdout>,
    /// The scenario last sent and its TOML, reused while it is the same.
    last: Option<(Scenario, String)>,
    payload: Vec<u8>,
    enc: Enc,
}

fn host_error(message: impl Into<String>) -> RunError {
    RunError::Host { message: message.into() }
}

impl Host {
    /// Starts a host with `command` and reads its hello.
    ///
    /// # Errors
    ///
    /// [`RunError::Host`] when it cannot be started or does not greet.
    fn start(command: &HostCommand) -> Result<Host, RunError> {
        let shown = command.program.to_string_lossy().into_owned();
        let mut child = Command::new(&command.program)
            .args(&command.args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| host_error(format!("cannot start {shown}: {e}")))?;
        LIVE.lock().unwrap_or_else(|e| e.into_inner()).push(child.id());
        let (jobs, frames) = (child.stdin.take().expect("piped"), child.stdout.take().expect("piped"));
        let mut host = Host {
            child,
            jobs,
            frames: BufReader::with_capacity(1 << 16, frames),
            last: None,
            payload: Vec::new(),
            enc: Enc::default(),
        };
        host.hello().map_err(|e| host_error(format!("{shown} did not start as a program host: {e}")))?;
        Ok(host)
    }

    /// Skips to the hello frame (anything a starting interpreter printed
    /// before it) and checks its version.
    fn hello(&mut self) -> io::Result<()> {
        let mut expect = vec![Tag::Hello as u8];
        expect.extend_from_slice(&(protocol::MAGIC.len() as u32 + 4).to_le_bytes());
        expect.extend_from_slice(protocol::MAGIC);
        let mut window = Vec::with_capacity(expect.len());
        let mut byte = [0u8; 1];
        while window != expect {
            if self.frames.read(&mut byte)? == 0 {
                return Err(io::Error::new(io::ErrorKind::UnexpectedEof, "it ended before its greeting"));
            }
            if window.len() == expect.len() {
                window.remove(0);
            }
            window.push(byte[0]);
        }
        let mut version = [0u8; 4];
        self.frames.read_exact(&mut version)?;
        match u32::from_le_bytes(version) {
            protocol::VERSION => Ok(()),
            v => Err(io::Error::other(format!("protocol {v}, this kilobee speaks {}", protocol::VERSION))),
        }
    }

    /// The scenario as the host reads it.
    fn toml(&mut self, scenario: &Scenario) -> String {
        match &self.last {
            Some((s, toml)) if s == scenario && s.origin() == scenario.origin() => toml.clone(),
            _ => {
                let toml = toml::to_string(&scenario.to_table()).expect("a scenario always serialises");
                self.last = Some((scenario.clone(), toml.clone()));
                toml
            }
        }
    }

    /// Sends `job` and hands its records to `on_record`; returns the
    /// networks of a networks job.
    fn run(
        &mut self,
        job: &Job,
        on_record: &mut dyn FnMut(Record) -> io::Result<()>,
    ) -> Result<Option<Vec<Vec<Network>>>, Failure> {
        let interrupts = INTERRUPTS.load(Ordering::SeqCst);
        self.enc.0.clear();
        job.encode(&mut self.enc);
        if self.jobs.write_all(&self.enc.0).and_then(|()| self.jobs.flush()).is_err() {
            return Err(Failure::Host(self.ended(job.replicate, None, interrupts)));
        }
        let mut networks = None;
        loop {
            let tag = match protocol::read_frame(&mut self.frames, &mut self.payload) {
                Ok(Some(tag)) => tag,
                Ok(None) => return Err(Failure::Host(self.ended(job.replicate, None, interrupts))),
                Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => {
                    return Err(Failure::Host(self.ended(job.replicate, None, interrupts)));
                }
                Err(e) => return Err(Failure::Host(host_error(format!("reading its frames: {e}")))),
            };
            let mut d = Dec::new(&self.payload);
            let malformed = |m: protocol::Malformed| Failure::Host(host_error(m.0));
            match tag {
                Tag::Done => return Ok(networks),
                Tag::Networks => networks = Some(protocol::decode_networks(&mut d).map_err(malformed)?),
                Tag::Failed => {
                    return Err(Failure::Run(protocol::decode_error(&mut d, job.replicate).map_err(malformed)?));
                }
                Tag::Died | Tag::Hung => {
                    let end = protocol::decode_end(&mut d).map_err(malformed)?;
                    return Err(Failure::Host(self.ended(job.replicate, Some(end), interrupts)));
                }
                _ => match Record::decode(tag, &mut d).map_err(malformed)? {
                    // The recorder's error ends the job; the host is mid-job.
                    Some(r) => on_record(r).map_err(|e| Failure::Host(RunError::Io(e)))?,
                    None => return Err(Failure::Host(host_error(format!("unexpected frame {tag:?}")))),
                },
            }
        }
    }

    /// The error of a host that ended during replicate `replicate`, with its
    /// last frame if it wrote one.
    fn ended(&mut self, replicate: u64, last: Option<(Option<CallSite>, End)>, interrupts: u64) -> RunError {
        let status = self.reap();
        if INTERRUPTS.load(Ordering::SeqCst) != interrupts {
            return RunError::Interrupted;
        }
        let (site, cause) = match last {
            Some((site, End::Signal(s))) => (site, Cause::Signal(s)),
            Some((site, End::Hung(ms))) => (site, Cause::Hung(Duration::from_millis(ms))),
            Some((site, End::Exit)) => match status.and_then(|s| s.code()) {
                Some(code) => (site, Cause::Exit(code)),
                None => (site, Cause::Ended(status_text(status))),
            },
            None => (None, Cause::Ended(status_text(status))),
        };
        RunError::ProgramCrashed { replicate, site, cause }
    }

    /// Waits for the host to end (killing it after a grace period); `None`
    /// when even that fails.
    fn reap(&mut self) -> Option<ExitStatus> {
        let deadline = Instant::now() + Duration::from_secs(2);
        loop {
            match self.child.try_wait() {
                Ok(Some(status)) => {
                    self.forget();
                    return Some(status);
                }
                Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(2)),
                _ => {
                    self.forget();
                    let _ = self.child.kill();
                    return self.child.wait().ok();
                }
            }
        }
    }

    /// Removes the host from [`LIVE`] (before it is waited for).
    fn forget(&self) {
        LIVE.lock().unwrap_or_else(|e| e.into_inner()).retain(|&p| p != self.child.id());
    }
}

impl Drop for Host {
    fn drop(&mut self) {
        // Idle or broken: nothing to wait for.
        if self.child.try_wait().ok().flatten().is_none() {
            let _ = self.child.kill();
        }
        self.forget();
        let _ = self.child.wait();
    }
}

/// How a host that left no last frame ended.
fn status_text(status: Option<ExitStatus>) -> String {
    use std::os::unix::process::ExitStatusExt;
    match status {
        Some(s) if s.code().is_some() => {
            format!("the program host ended with exit status {}", s.code().unwrap_or_default())
        }
        Some(s) => match s.signal() {
            Some(sig) => format!("the program host was ended by {}", super::signal_text(sig)),
            None => format!("the program host ended ({s})"),
        },
        None => "the program host ended and could not be waited for".to_string(),
    }
}

thread_local! {
    /// This worker's host.
    static HOST: RefCell<Option<Host>> = const { RefCell::new(None) };
}

/// Runs `job` on this thread's host (starting one if needed).
fn on_host(
    scenario: &Scenario,
    make_job: impl FnOnce(String) -> Job,
    on_record: &mut dyn FnMut(Record) -> io::Result<()>,
) -> Result<Option<Vec<Vec<Network>>>, RunError> {
    let command = command().ok_or_else(|| host_error("no program host command is registered"))?;
    HOST.with(|cell| {
        let mut slot = cell.borrow_mut();
        let host = match slot.as_mut() {
            Some(h) => h,
            None => slot.insert(Host::start(&command)?),
        };
        let job = make_job(host.toml(scenario));
        match host.run(&job, on_record) {
            Ok(out) => Ok(out),
            Err(Failure::Run(e)) => Err(e),
            Err(Failure::Host(e)) => {
                // Dropping it kills what is left; the next job starts a new one.
                *slot = None;
                Err(e)
            }
        }
    })
}

/// The call time limit of a job of `scenario`, ms, once its program is
/// known to be loaded.
///
/// # Errors
///
/// [`RunError::ProgramNotLoaded`]; [`RunError::Param`] for a bad
/// `KILOBEE_CALL_TIMEOUT`.
fn limit_ms(scenario: &Scenario) -> Result<u64, RunError> {
    crate::kilobots::programs_loaded(scenario)?;
    Ok(call_timeout()?.as_millis() as u64)
}

/// Runs replicate `replicate` of a C scenario in this thread's program host,
/// its records into `obs` (the replicate's `Tally`) as they arrive.
///
/// # Errors
///
/// [`RunError::ProgramCrashed`] when the program crashed, exited or hung;
/// the errors of an in-process run otherwise ([`RunError::State`], ...);
/// [`RunError::Host`] when no host could be started.
pub(crate) fn replicate<O: Recorder + ?Sized>(
    scenario: &Scenario,
    replicate: u64,
    wants: Wants,
    obs: &mut O,
) -> Result<(), RunError> {
    let timeout_ms = limit_ms(scenario)?;
    let origin = scenario.origin().to_string();
    let mut feed = |r: Record| match r {
        Record::Counts(t, counts) => obs.counts(t, &counts),
        Record::Detection(robot, d) => obs.detection(robot, &d),
        Record::Pose(p) => obs.pose(&p),
        Record::Contact(c) => obs.contact(&c),
        Record::Serial(robot, l, line) => obs.serial(robot, l, line),
        Record::Botinfo(robot, l, text) => obs.botinfo(robot, l, text),
    };
    let job = |toml| Job { work: Work::Record(wants), replicate, timeout_ms, origin, toml };
    on_host(scenario, job, &mut feed).map(|_| ())
}

/// [`crate::kilobots::contact_networks`] of a C scenario, in this thread's
/// program host.
///
/// # Errors
///
/// As [`replicate`].
pub(crate) fn networks(scenario: &Scenario, replicate: u64, delta_t: &[u64]) -> Result<Vec<Vec<Network>>, RunError> {
    let timeout_ms = limit_ms(scenario)?;
    let origin = scenario.origin().to_string();
    let job = |toml| Job { work: Work::Networks(delta_t.to_vec()), replicate, timeout_ms, origin, toml };
    let nets = on_host(scenario, job, &mut |_| Ok(()))?;
    nets.ok_or_else(|| host_error("it answered a networks job without networks"))
}
