//! A robot's serial port: the line its program is printing (a buffer the C
//! side writes) and the whole lines printed since the recorder last asked.

use std::ffi::{c_char, c_void};
use std::ptr::NonNull;

/// The longest line kept, bytes (`KILOBEE_LINE` in `c/host.c`): the rest of
/// a longer line is dropped.
pub const LINE: usize = 255;

/// Buffers shared with the C side by address: allocated apart from the
/// robot (which moves when the emulator reorders its storage).
pub struct Serial {
    line: NonNull<[u8; LINE + 1]>,
    lines: NonNull<Vec<String>>,
}

impl Serial {
    /// Empty buffers.
    pub fn new() -> Self {
        let line = NonNull::from(Box::leak(Box::new([0u8; LINE + 1])));
        let lines = NonNull::from(Box::leak(Box::new(Vec::new())));
        Serial { line, lines }
    }

    /// The line buffer, for `kilobee_boot`.
    pub fn line(&self) -> *mut c_char {
        self.line.as_ptr().cast()
    }

    /// The sink, for `kilobee_boot`.
    pub fn sink(&self) -> *mut c_void {
        self.lines.as_ptr().cast()
    }

    /// Moves the whole lines printed so far to `out`.
    ///
    /// # Safety
    ///
    /// No call into the program is running (it may append to the lines).
    pub unsafe fn drain_into(&mut self, out: &mut Vec<String>) {
        // SAFETY: allocated in `new`, not otherwise borrowed outside calls.
        out.append(unsafe { self.lines.as_mut() });
    }
}

impl Drop for Serial {
    fn drop(&mut self) {
        // SAFETY: allocated in `new` by Box, freed once here.
        unsafe {
            drop(Box::from_raw(self.line.as_ptr()));
            drop(Box::from_raw(self.lines.as_ptr()));
        }
    }
}

/// `kilobee_emit_t`: a whole line printed by the program.
///
/// # Safety
///
/// `sink` is a [`Serial::sink`] and `line` holds `len` bytes.
pub unsafe extern "C" fn emit(sink: *mut c_void, line: *const c_char, len: u32) {
    // SAFETY: as the caller (host.c's serial port) promises; the robot does
    // not touch its lines during a call.
    let (lines, bytes) =
        unsafe { (&mut *sink.cast::<Vec<String>>(), std::slice::from_raw_parts(line.cast::<u8>(), len as usize)) };
    lines.push(String::from_utf8_lossy(bytes).into_owned());
}
