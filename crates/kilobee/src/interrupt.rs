//! SIGINT and SIGTERM: the run's temporary files (spools, files not yet
//! committed) are removed, and kilobee exits with the conventional status
//! 128 + the signal (130 for Ctrl-C, 143 for SIGTERM).
//!
//! The handler only writes the signal's number to a pipe (all a signal
//! handler may safely do); a thread waiting on the pipe does the rest.

use std::sync::atomic::{AtomicI32, Ordering};

/// The pipe's write end, for the handler.
static PIPE: AtomicI32 = AtomicI32::new(-1);

extern "C" fn on_signal(signal: libc::c_int) {
    let byte = signal as u8;
    // SAFETY: write(2) is async-signal-safe; the byte outlives the call.
    unsafe {
        libc::write(PIPE.load(Ordering::Relaxed), (&raw const byte).cast(), 1);
    }
}

/// Installs the handlers (once, at start-up). Without a pipe or a thread the
/// default actions stay: an interrupt then ends kilobee without clean-up.
pub fn install() {
    let mut fds = [0 as libc::c_int; 2];
    // SAFETY: pipe(2) writes two descriptors into the array.
    if unsafe { libc::pipe(fds.as_mut_ptr()) } != 0 {
        return;
    }
    let read = fds[0];
    let watcher = std::thread::Builder::new().name("interrupt".into()).spawn(move || {
        let mut byte = 0u8;
        loop {
            // SAFETY: reads one byte into a live local.
            let n = unsafe { libc::read(read, (&raw mut byte).cast(), 1) };
            if n == 1 {
                break;
            }
            if n < 0 && std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted {
                continue;
            }
            return;
        }
        let removed = kilobee_format::output::remove_tracked();
        let name = if i32::from(byte) == libc::SIGINT { "SIGINT" } else { "SIGTERM" };
        eprintln!("interrupted ({name}): removed {removed} temporary file(s)");
        std::process::exit(128 + i32::from(byte));
    });
    if watcher.is_err() {
        return;
    }
    PIPE.store(fds[1], Ordering::Relaxed);
    for signal in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: a zeroed sigaction with a handler of the right type and an
        // empty mask is a valid disposition.
        unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as usize;
            action.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut());
        }
    }
}
