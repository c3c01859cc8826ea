//! Which robot's program is running, in which callback, at which loop: kept
//! in process-wide atomics around every call into a C program, so that a
//! crash handler or a watchdog can name the call that crashed or hung.
//!
//! Tracking is off unless [`set_tracking`] turns it on, as a program host
//! process does (kilobee's fault isolation): there one thread runs programs
//! and the values are exact. In-process runs on many threads skip it, so
//! that their threads never write the same cache lines at every call.

use std::fmt;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};

/// A callback of a Kilobot program, as kilobee calls it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Callback {
    /// `main()`, up to `kilo_start` (once per robot, at boot).
    Main = 1,
    /// `setup()`.
    Setup = 2,
    /// `loop()`.
    Loop = 3,
    /// `kilo_message_tx`.
    MessageTx = 4,
    /// `kilo_message_tx_success`.
    MessageTxSuccess = 5,
    /// `kilo_message_rx`.
    MessageRx = 6,
    /// Kilombo's `botinfo` callback.
    Botinfo = 7,
}

impl Callback {
    /// The callback's name in kilolib (`message_rx`, `loop`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Callback::Main => "main",
            Callback::Setup => "setup",
            Callback::Loop => "loop",
            Callback::MessageTx => "message_tx",
            Callback::MessageTxSuccess => "message_tx_success",
            Callback::MessageRx => "message_rx",
            Callback::Botinfo => "botinfo",
        }
    }

    fn of(code: u32) -> Option<Callback> {
        Some(match code {
            1 => Callback::Main,
            2 => Callback::Setup,
            3 => Callback::Loop,
            4 => Callback::MessageTx,
            5 => Callback::MessageTxSuccess,
            6 => Callback::MessageRx,
            7 => Callback::Botinfo,
            _ => return None,
        })
    }
}

impl fmt::Display for Callback {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A call into a program: whose, which callback, at which loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CallSite {
    /// The robot's id.
    pub robot: u32,
    /// The callback running.
    pub callback: Callback,
    /// The loop (0-based; `kilo_ticks` in loops).
    pub loop_index: u64,
}

impl fmt::Display for CallSite {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "robot {} in {} at loop {}", self.robot, self.callback, self.loop_index)
    }
}

static ROBOT: AtomicU32 = AtomicU32::new(0);
/// The callback's code while inside a call, 0 outside.
static CALLBACK: AtomicU32 = AtomicU32::new(0);
static LOOP: AtomicU64 = AtomicU64::new(0);
/// Calls entered so far.
static CALLS: AtomicU64 = AtomicU64::new(0);
/// Whether calls are tracked at all: only a process whose one thread runs
/// programs (a program host) turns it on, since threads writing these shared
/// lines at every call would contend for them.
static TRACKING: AtomicBool = AtomicBool::new(false);

/// Turns call tracking on or off for the process (a program host turns it
/// on before it runs programs; off by default).
pub fn set_tracking(on: bool) {
    TRACKING.store(on, Ordering::Relaxed);
}

/// Marks the start of a call (relaxed loads and stores: plain moves, no
/// locked instruction on the hot path; the count is exact when one thread
/// runs programs, and changes with every call on any thread).
#[inline]
pub(crate) fn enter(robot: u32, callback: Callback, loop_index: u64) {
    if !TRACKING.load(Ordering::Relaxed) {
        return;
    }
    ROBOT.store(robot, Ordering::Relaxed);
    LOOP.store(loop_index, Ordering::Relaxed);
    CALLBACK.store(callback as u32, Ordering::Relaxed);
    CALLS.store(CALLS.load(Ordering::Relaxed).wrapping_add(1), Ordering::Relaxed);
}

/// Marks the end of the call.
#[inline]
pub(crate) fn leave() {
    if !TRACKING.load(Ordering::Relaxed) {
        return;
    }
    CALLBACK.store(0, Ordering::Relaxed);
}

/// The call running now, if a program is running. Async-signal-safe (atomic
/// loads only): a crash handler may call it.
pub fn current() -> Option<CallSite> {
    let callback = Callback::of(CALLBACK.load(Ordering::Relaxed))?;
    Some(CallSite { robot: ROBOT.load(Ordering::Relaxed), callback, loop_index: LOOP.load(Ordering::Relaxed) })
}

/// Calls entered so far: a watchdog that sees the same count and a call
/// running at two checks knows the call has not returned in between.
pub fn calls() -> u64 {
    CALLS.load(Ordering::Relaxed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_call_is_current_until_it_returns() {
        set_tracking(true);
        let before = calls();
        enter(4, Callback::MessageRx, 17);
        let site = current().unwrap();
        assert_eq!(site, CallSite { robot: 4, callback: Callback::MessageRx, loop_index: 17 });
        assert_eq!(site.to_string(), "robot 4 in message_rx at loop 17");
        assert!(calls() > before);
        leave();
        assert_eq!(current(), None);
    }
}
