//! The program host's side: jobs in, frames out, and the last frame written
//! by a signal handler, the exit hook or the watchdog when the program takes
//! the process down.
//!
//! Frames go to a private duplicate of the standard output; the standard
//! output itself is pointed at the standard error and the standard input at
//! `/dev/null`, so that whatever a program (or an interpreter) prints cannot
//! corrupt the stream. Jobs run on the thread that called [`serve`], one at a
//! time, which is what makes [`call::current`] exact here.

use std::fs::File;
use std::io::{self, BufReader, Write};
use std::os::fd::FromRawFd;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, AtomicI32, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use kilobee_kilolib::call;

use super::protocol::{self, Dec, END_FRAME, Enc, End, Job, Record, Tag, Work};
use crate::error::RunError;
use crate::kilobots;
use crate::program::Programs;
use crate::record::{Contact, Detection, Pose, Recorder, Wants};
use crate::scenario::{Overrides, Scenario};

/// The descriptor frames are written to (also from the signal handler).
static FRAMES: AtomicI32 = AtomicI32::new(-1);
/// Whether a job is running: an `exit()` then is the program's.
static IN_JOB: AtomicBool = AtomicBool::new(false);
/// The call time limit of the job running, ms.
static LIMIT_MS: AtomicU64 = AtomicU64::new(10_000);
/// Exit status of a host the watchdog ended.
const HUNG_STATUS: i32 = 124;

/// Frames are written out once this many bytes are waiting.
const FLUSH_AT: usize = 64 * 1024;

/// Writes all of `bytes` to `fd` with `write(2)` alone (async-signal-safe).
fn write_raw(fd: i32, mut bytes: &[u8]) {
    while !bytes.is_empty() {
        // SAFETY: write(2) reads at most `bytes.len()` bytes of a live slice.
        let n = unsafe { libc::write(fd, bytes.as_ptr().cast(), bytes.len()) };
        if n <= 0 {
            // SAFETY: errno is thread-local; reading it is always sound.
            if n < 0 && unsafe { *libc::__errno_location() } == libc::EINTR {
                continue;
            }
            return;
        }
        bytes = &bytes[n as usize..];
    }
}

/// Writes the last frame: the call running and how the host ends.
fn write_end(end: End) {
    let mut buf = [0u8; END_FRAME];
    let n = protocol::encode_end(&mut buf, call::current(), end);
    write_raw(FRAMES.load(Ordering::Relaxed), &buf[..n]);
}

extern "C" fn on_fatal_signal(signal: libc::c_int) {
    write_end(End::Signal(signal));
    // SAFETY: signal(2) and raise(3) are async-signal-safe. With the default
    // action restored, the signal (raised again, or the fault repeated when
    // the handler returns) ends the process, whose wait status names it.
    unsafe {
        libc::signal(signal, libc::SIG_DFL);
        libc::raise(signal);
    }
}

extern "C" fn on_exit() {
    if IN_JOB.load(Ordering::Relaxed) {
        write_end(End::Exit);
    }
}

/// The signals a program's fault raises.
const FATAL: [libc::c_int; 7] =
    [libc::SIGSEGV, libc::SIGBUS, libc::SIGFPE, libc::SIGILL, libc::SIGABRT, libc::SIGSYS, libc::SIGTRAP];

/// Installs the fault handlers on an alternate stack of this thread (a
/// stack overflow in a program still reports), and the exit hook.
fn install_handlers() {
    const STACK: usize = 256 * 1024;
    let stack: &'static mut [u8] = Box::leak(vec![0u8; STACK].into_boxed_slice());
    let alt = libc::stack_t { ss_sp: stack.as_mut_ptr().cast(), ss_flags: 0, ss_size: STACK };
    // SAFETY: the stack is leaked, so it outlives every handler run; the
    // sigaction struct is zeroed and then filled with a valid handler, flags
    // and an empty mask; atexit takes a plain extern "C" function.
    unsafe {
        libc::sigaltstack(&alt, std::ptr::null_mut());
        for signal in FATAL {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_fatal_signal as extern "C" fn(libc::c_int) as usize;
            action.sa_flags = libc::SA_ONSTACK;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut());
        }
        libc::atexit(on_exit);
    }
}

/// Ends the host when one call into the program has run past the limit: the
/// same call (the call count unchanged, a call running) at every check for
/// that long.
fn watchdog() {
    let mut seen: Option<(call::CallSite, u64)> = None;
    let mut since = Instant::now();
    loop {
        let limit = Duration::from_millis(LIMIT_MS.load(Ordering::Relaxed));
        std::thread::sleep((limit / 20).clamp(Duration::from_millis(1), Duration::from_millis(100)));
        let now = call::current().map(|site| (site, call::calls()));
        if now.is_none() || now != seen {
            seen = now;
            since = Instant::now();
            continue;
        }
        if since.elapsed() >= limit {
            write_end(End::Hung(limit.as_millis() as u64));
            // SAFETY: _exit ends the process at once, whatever the other thread does.
            unsafe { libc::_exit(HUNG_STATUS) };
        }
    }
}

/// Takes the standard input and output for the protocol; returns the
/// descriptors of jobs and frames.
fn take_stdio() -> io::Result<(i32, i32)> {
    // SAFETY: plain descriptor calls on this process's own descriptors; the
    // path is a NUL-terminated literal.
    unsafe {
        let jobs = libc::fcntl(0, libc::F_DUPFD_CLOEXEC, 3);
        let frames = libc::fcntl(1, libc::F_DUPFD_CLOEXEC, 3);
        let null = libc::open(c"/dev/null".as_ptr(), libc::O_RDONLY | libc::O_CLOEXEC);
        if jobs < 0 || frames < 0 || null < 0 || libc::dup2(null, 0) < 0 || libc::dup2(2, 1) < 0 {
            return Err(io::Error::last_os_error());
        }
        libc::close(null);
        Ok((jobs, frames))
    }
}

/// Frames of one job, written out in whole frames.
struct Frames {
    out: File,
    enc: Enc,
    wants: Wants,
}

impl Frames {
    fn flush_if_full(&mut self) -> io::Result<()> {
        if self.enc.0.len() >= FLUSH_AT { self.flush() } else { Ok(()) }
    }

    fn flush(&mut self) -> io::Result<()> {
        self.out.write_all(&self.enc.0)?;
        self.enc.0.clear();
        Ok(())
    }

    fn record(&mut self, r: Record) -> io::Result<()> {
        r.encode(&mut self.enc);
        self.flush_if_full()
    }
}

impl Recorder for Frames {
    fn counts(&mut self, t: u64, counts: &[u64]) -> io::Result<()> {
        self.record(Record::Counts(t, counts.to_vec()))
    }
    fn detection(&mut self, robot: u32, d: &Detection) -> io::Result<()> {
        self.record(Record::Detection(robot, d.clone()))
    }
    fn pose(&mut self, pose: &Pose) -> io::Result<()> {
        self.record(Record::Pose(*pose))
    }
    fn contact(&mut self, contact: &Contact) -> io::Result<()> {
        self.record(Record::Contact(*contact))
    }
    fn serial(&mut self, robot: u32, loop_index: u64, line: &str) -> io::Result<()> {
        if self.wants.serial { self.record(Record::Serial(robot, loop_index, line)) } else { Ok(()) }
    }
    fn botinfo(&mut self, robot: u32, loop_index: u64, text: &str) -> io::Result<()> {
        if self.wants.botinfo { self.record(Record::Botinfo(robot, loop_index, text)) } else { Ok(()) }
    }
}

/// What a host keeps between jobs: the programs it loaded and the last
/// scenario it read (a run sends the same one for every replicate).
#[derive(Default)]
struct Cache {
    programs: Programs,
    last: Option<(String, String, Scenario)>,
}

impl Cache {
    fn scenario(&mut self, job: &Job) -> Result<&Scenario, RunError> {
        let fresh = !matches!(&self.last, Some((o, t, _)) if *o == job.origin && *t == job.toml);
        if fresh {
            let host = |e: crate::ScenarioError| RunError::Host { message: e.to_string() };
            let parsed = Scenario::from_toml(&job.toml, &job.origin, &Overrides::default()).map_err(host)?;
            let loaded = self.programs.attach(parsed).map_err(host)?;
            self.last = Some((job.origin.clone(), job.toml.clone(), loaded));
        }
        Ok(&self.last.as_ref().expect("just read").2)
    }
}

/// Runs one job, its records into `frames`.
fn run_job(job: &Job, cache: &mut Cache, frames: &mut Frames) -> Result<(), RunError> {
    let scenario = cache.scenario(job)?;
    match &job.work {
        Work::Record(wants) => kilobots::replicate(scenario, job.replicate, *wants, frames),
        Work::Networks(delta_t) => {
            let nets = kilobots::networks_here(scenario, job.replicate, delta_t)?;
            protocol::encode_networks(&mut frames.enc, &nets);
            Ok(())
        }
    }
}

/// Runs `job` and writes its end: done, or the error it failed with.
fn answer(job: &Job, cache: &mut Cache, frames: &mut Frames) -> io::Result<()> {
    LIMIT_MS.store(job.timeout_ms.max(1), Ordering::Relaxed);
    frames.wants = match &job.work {
        Work::Record(w) => *w,
        Work::Networks(_) => Wants::default(),
    };
    IN_JOB.store(true, Ordering::Relaxed);
    let result = catch_unwind(AssertUnwindSafe(|| run_job(job, cache, frames)));
    IN_JOB.store(false, Ordering::Relaxed);
    let result = result.unwrap_or_else(|panic| {
        let what =
            panic.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| panic.downcast_ref::<String>().cloned());
        Err(RunError::Host { message: format!("the host panicked: {}", what.unwrap_or_default()) })
    });
    match result {
        Ok(()) => {
            let at = frames.enc.begin(Tag::Done);
            frames.enc.end(at);
        }
        Err(e) => {
            // Records already sent are dropped by the parent with the replicate.
            protocol::encode_error(&mut frames.enc, &e);
        }
    }
    frames.flush()
}

/// The host's main loop; see [`super::serve`].
pub(super) fn serve() -> i32 {
    let (jobs, frames) = match take_stdio() {
        Ok(fds) => fds,
        Err(e) => {
            eprintln!("error: program host: taking the standard streams: {e}");
            return 1;
        }
    };
    FRAMES.store(frames, Ordering::Relaxed);
    #[cfg(target_os = "linux")]
    // SAFETY: prctl with PR_SET_PDEATHSIG and a signal number takes no pointers.
    unsafe {
        libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
    }
    install_handlers();
    std::thread::spawn(watchdog);
    // SAFETY: both descriptors were just duplicated for this function alone.
    let (jobs, out) = unsafe { (File::from_raw_fd(jobs), File::from_raw_fd(frames)) };
    let mut jobs = BufReader::new(jobs);
    let mut frames = Frames { out, enc: Enc::default(), wants: Wants::default() };
    let at = frames.enc.begin(Tag::Hello);
    frames.enc.0.extend_from_slice(protocol::MAGIC);
    frames.enc.u32(protocol::VERSION);
    frames.enc.end(at);
    if frames.flush().is_err() {
        return 1;
    }
    let mut cache = Cache::default();
    let mut payload = Vec::new();
    loop {
        let job = match protocol::read_frame(&mut jobs, &mut payload) {
            Ok(Some(Tag::Job)) => Job::decode(&mut Dec::new(&payload)),
            // The parent is done (or gone).
            Ok(None) => return 0,
            Ok(Some(tag)) => Err(protocol::Malformed(format!("unexpected frame {tag:?}"))),
            Err(e) => Err(protocol::Malformed(e.to_string())),
        };
        let job = match job {
            Ok(job) => job,
            Err(protocol::Malformed(m)) => {
                eprintln!("error: program host: {m}");
                return 1;
            }
        };
        if answer(&job, &mut cache, &mut frames).is_err() {
            return 1;
        }
    }
}
