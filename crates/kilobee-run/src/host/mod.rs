//! Fault isolation: the replicates of a C-program scenario run in a child
//! process, the *program host*, so that a crash, `exit()`, `abort()`, an
//! endless loop or memory corruption in the robots' C code is reported as a
//! [`ProgramCrashed`](crate::RunError::ProgramCrashed) error instead of
//! taking kilobee (or a Python interpreter) down.
//!
//! - **Who starts hosts.** A process-wide registry says how to start one:
//!   [`set_command`]. The `kilobee` command registers itself with a hidden
//!   subcommand (`kilobee __program-host`); the Python module registers its
//!   interpreter (`python -c "...; _serve_program_host()"`). Both end up in
//!   [`serve`]. With no command registered (a plain library user, this
//!   crate's own tests) C replicates run in-process as before, and a crash
//!   in the program is a crash of the process.
//! - **One host per worker.** Each worker thread keeps one long-lived host
//!   (thread-local) and sends it replicates one after another; a host that
//!   died is replaced for the next replicate. A job is the resolved scenario
//!   as TOML, the replicate and what to record. The host builds nothing: the
//!   parent's load step compiled the program, and the host finds it in the
//!   compile cache. It runs the emulator through the same code as an
//!   in-process run (the same `Plan` and `record::record`) and streams every
//!   observer record (counts, detections, poses, contacts, serial lines,
//!   botinfo texts) back over a pipe (`host/protocol.rs`), bit for bit; the
//!   parent hands them to its own `Tally` and recorder, so statistics and files are
//!   computed in one place and are byte-identical to an in-process run, at
//!   any thread count. Percolation's contact networks of C scenarios go the
//!   same way.
//! - **Faults.** In the host, handlers of SIGSEGV, SIGBUS, SIGFPE, SIGILL,
//!   SIGABRT, SIGSYS and SIGTRAP (on an alternate stack) and an `atexit`
//!   hook write a last frame naming the call that was running
//!   ([`kilobee_kilolib::call::current`]: robot, callback, loop) before the
//!   host dies; a watchdog thread ends the host with a "hung" frame when one
//!   call into the program has not returned within the call time limit
//!   ([`call_timeout`]: 10 s by default, `KILOBEE_CALL_TIMEOUT` seconds, or
//!   [`set_call_timeout`]; the program pays only the relaxed atomics of
//!   `call::enter`). A host also ends when its parent goes away (end of its
//!   input, and `PR_SET_PDEATHSIG` on Linux).
//! - **In the parent** each of these becomes one
//!   [`ProgramCrashed`](crate::RunError::ProgramCrashed) error with a
//!   one-line message (`replicate 0: robot 4's program crashed in loop() at
//!   loop 17: SIGSEGV (invalid memory access)`); the replicate's spools are
//!   dropped with it, so no temporary file and no result of an unfinished run
//!   is left. [`interrupt`] kills every host of the process (Python's
//!   Ctrl-C); their replicates end with
//!   [`Interrupted`](crate::RunError::Interrupted).
//!
//! Unix only; elsewhere C programs always run in-process.

use std::ffi::OsString;
use std::fmt;
use std::sync::RwLock;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

use kilobee_kilolib::call::CallSite;
use kilobee_model::ParamError;

use crate::scenario::Scenario;

#[cfg(unix)]
mod child;
#[cfg(unix)]
mod parent;
pub(crate) mod protocol;

#[cfg(unix)]
pub(crate) use parent::{networks, replicate};

/// How to start a program host: a program and its arguments.
#[derive(Debug, Clone, PartialEq, Eq)]
struct HostCommand {
    program: OsString,
    args: Vec<OsString>,
}

static COMMAND: RwLock<Option<HostCommand>> = RwLock::new(None);
/// Set in a program host: it runs its jobs itself.
static IS_HOST: AtomicBool = AtomicBool::new(false);
/// The call time limit in ms; 0 = not set ([`call_timeout`]).
static CALL_TIMEOUT_MS: AtomicU64 = AtomicU64::new(0);

/// The call time limit when neither [`set_call_timeout`] nor
/// `KILOBEE_CALL_TIMEOUT` says otherwise.
pub const DEFAULT_CALL_TIMEOUT: Duration = Duration::from_secs(10);

/// Registers how this process starts a program host: `program` with `args`,
/// which must end up calling [`serve`]. From then on the replicates of C
/// scenarios run in hosts.
pub fn set_command(program: impl Into<OsString>, args: impl IntoIterator<Item = impl Into<OsString>>) {
    let command = HostCommand { program: program.into(), args: args.into_iter().map(Into::into).collect() };
    *COMMAND.write().unwrap_or_else(|e| e.into_inner()) = Some(command);
}

/// Forgets the registered command: C replicates run in-process again.
pub fn clear_command() {
    *COMMAND.write().unwrap_or_else(|e| e.into_inner()) = None;
}

fn command() -> Option<HostCommand> {
    COMMAND.read().unwrap_or_else(|e| e.into_inner()).clone()
}

/// Whether the replicates of `scenario` run in a program host: a C program,
/// a registered command, and this process not a host itself.
pub fn isolates(scenario: &Scenario) -> bool {
    cfg!(unix) && scenario.program_source().is_some() && !IS_HOST.load(Ordering::Relaxed) && command().is_some()
}

/// The bounds of the call time limit, seconds.
const TIMEOUT_RANGE: (f64, f64) = (0.01, 86_400.0);

/// `seconds` as a call time limit, checked; `name` is how the user gave it
/// (a flag, an environment variable).
///
/// # Errors
///
/// A [`ParamError`] naming `name` unless `seconds` is a number in [0.01, 86400].
pub fn parse_call_timeout(name: &str, seconds: &str) -> Result<Duration, ParamError> {
    let (lo, hi) = TIMEOUT_RANGE;
    match seconds.trim().parse::<f64>() {
        Ok(s) if (lo..=hi).contains(&s) => Ok(Duration::from_secs_f64(s)),
        _ => Err(ParamError::new(name, seconds, format!("seconds in [{lo}, {hi}]"))),
    }
}

/// Sets the call time limit: a call into a program (`setup`, `loop`,
/// `message_rx`, ...) that has not returned after `limit` ends its replicate
/// with a "hung" [`RunError::ProgramCrashed`](crate::RunError::ProgramCrashed).
pub fn set_call_timeout(limit: Duration) {
    CALL_TIMEOUT_MS.store((limit.as_millis() as u64).max(1), Ordering::Relaxed);
}

/// The call time limit: [`set_call_timeout`]'s, else `KILOBEE_CALL_TIMEOUT`
/// (seconds), else [`DEFAULT_CALL_TIMEOUT`].
///
/// # Errors
///
/// A [`ParamError`] when `KILOBEE_CALL_TIMEOUT` is not a number of seconds in
/// [0.01, 86400].
pub fn call_timeout() -> Result<Duration, ParamError> {
    match CALL_TIMEOUT_MS.load(Ordering::Relaxed) {
        0 => match std::env::var("KILOBEE_CALL_TIMEOUT") {
            Ok(v) => parse_call_timeout("KILOBEE_CALL_TIMEOUT", &v),
            Err(_) => Ok(DEFAULT_CALL_TIMEOUT),
        },
        ms => Ok(Duration::from_millis(ms)),
    }
}

/// Interrupts every program host of this process (killing it); the
/// replicates they were running end with [`RunError::Interrupted`](crate::RunError::Interrupted).
pub fn interrupt() {
    #[cfg(unix)]
    parent::interrupt();
}

/// Serves jobs on this process's standard input and output until the input
/// ends: the body of a program host. Returns the process's exit status.
pub fn serve() -> i32 {
    IS_HOST.store(true, Ordering::Relaxed);
    kilobee_kilolib::call::set_tracking(true);
    #[cfg(unix)]
    return child::serve();
    #[cfg(not(unix))]
    {
        eprintln!("error: a program host runs on Unix only");
        1
    }
}

/// Why a program host ended in the middle of a replicate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Cause {
    /// A fatal signal (its number): a crash, or `abort()` (SIGABRT).
    Signal(i32),
    /// The program called `exit(status)`.
    Exit(i32),
    /// One call did not return within the call time limit.
    Hung(Duration),
    /// The host ended without saying why: how, in words.
    Ended(String),
}

/// The name and meaning of the fatal signals a program can raise.
fn signal_text(signal: i32) -> String {
    #[cfg(unix)]
    {
        let known = [
            (libc::SIGSEGV, "SIGSEGV (invalid memory access)"),
            (libc::SIGBUS, "SIGBUS (invalid memory access: unmapped or misaligned)"),
            (libc::SIGFPE, "SIGFPE (arithmetic error: integer division by zero or overflow)"),
            (libc::SIGILL, "SIGILL (illegal instruction)"),
            (libc::SIGABRT, "abort()"),
            (libc::SIGSYS, "SIGSYS (bad system call)"),
            (libc::SIGTRAP, "SIGTRAP (trap instruction)"),
            (libc::SIGKILL, "SIGKILL"),
            (libc::SIGTERM, "SIGTERM"),
        ];
        if let Some((_, text)) = known.iter().find(|k| k.0 == signal) {
            return text.to_string();
        }
    }
    format!("signal {signal}")
}

/// `d` in seconds, as short as it reads (10, 0.5).
fn seconds(d: Duration) -> String {
    let s = d.as_secs_f64();
    if s.fract() == 0.0 { format!("{s:.0}") } else { format!("{s}") }
}

impl Cause {
    fn verb(&self) -> &'static str {
        match self {
            Cause::Signal(_) => "crashed",
            Cause::Exit(_) => "exited",
            Cause::Hung(_) => "hung",
            Cause::Ended(_) => "ended",
        }
    }
}

impl fmt::Display for Cause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Cause::Signal(s) => f.write_str(&signal_text(*s)),
            Cause::Exit(status) => write!(f, "exit({status})"),
            Cause::Hung(limit) => write!(f, "no return within {} s (the call time limit)", seconds(*limit)),
            Cause::Ended(how) => f.write_str(how),
        }
    }
}

/// The one line of a [`RunError::ProgramCrashed`](crate::RunError::ProgramCrashed).
pub(crate) fn crash_message(replicate: u64, site: &Option<CallSite>, cause: &Cause) -> String {
    match (site, cause) {
        (_, Cause::Ended(how)) => format!("replicate {replicate}: {how}"),
        (Some(s), _) => format!(
            "replicate {replicate}: robot {}'s program {} in {}() at loop {}: {cause}",
            s.robot,
            cause.verb(),
            s.callback,
            s.loop_index
        ),
        (None, _) => {
            format!("replicate {replicate}: the program host {} outside a call into the program: {cause}", cause.verb())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobee_kilolib::call::Callback;

    #[test]
    fn crashes_read_as_one_line() {
        let site = Some(CallSite { robot: 4, callback: Callback::Loop, loop_index: 17 });
        let m = |site: &Option<CallSite>, cause| crash_message(0, site, &cause);
        assert_eq!(
            m(&site, Cause::Signal(libc::SIGSEGV)),
            "replicate 0: robot 4's program crashed in loop() at loop 17: SIGSEGV (invalid memory access)"
        );
        assert_eq!(
            m(&site, Cause::Signal(libc::SIGABRT)),
            "replicate 0: robot 4's program crashed in loop() at loop 17: abort()"
        );
        assert_eq!(m(&site, Cause::Exit(3)), "replicate 0: robot 4's program exited in loop() at loop 17: exit(3)");
        assert_eq!(
            m(&site, Cause::Hung(Duration::from_millis(500))),
            "replicate 0: robot 4's program hung in loop() at loop 17: no return within 0.5 s (the call time limit)"
        );
        assert_eq!(
            m(&None, Cause::Ended("the program host ended with exit status 1".into())),
            "replicate 0: the program host ended with exit status 1"
        );
        assert!(m(&None, Cause::Signal(99)).ends_with("outside a call into the program: signal 99"));
    }

    #[test]
    fn call_timeouts_are_checked() {
        assert_eq!(parse_call_timeout("--call-timeout", "0.5").unwrap(), Duration::from_millis(500));
        assert_eq!(seconds(DEFAULT_CALL_TIMEOUT), "10");
        for bad in ["0", "-1", "x", "1e9", "NaN"] {
            let e = parse_call_timeout("--call-timeout", bad).unwrap_err();
            assert_eq!(e.to_string(), format!("--call-timeout = {bad}: allowed seconds in [0.01, 86400]"));
        }
    }
}
