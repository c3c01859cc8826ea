//! A robot's serial port: the line its program is printing (a buffer the C
//! side writes) and the whole lines printed since the recorder last asked;
//! beside them, what else only some calls touch (the sink's head, shared
//! with the C side: the bytes and lines printed, the calibration tables).

use std::ffi::{c_char, c_void};
use std::mem::size_of;
use std::ptr::NonNull;

use kilobee_kilobots::controller::IrCalibration;

use super::layout::SinkHead;

/// The longest line kept, bytes (`KILOBEE_LINE` in `c/host.c`): the rest of
/// a longer line is dropped.
pub const LINE: usize = 255;

/// Buffers shared with the C side by address: allocated apart from the
/// robot (which moves when the emulator reorders its storage).
pub struct Serial {
    line: NonNull<[u8; LINE + 1]>,
    sink: NonNull<Sink>,
}

/// What the C side's `sink` points to: the head it reads and writes, the
/// robot's copy of its calibration tables, the whole lines.
#[repr(C)]
struct Sink {
    head: SinkHead,
    ir: IrCalibration,
    lines: Vec<String>,
}

impl Serial {
    /// Empty buffers.
    pub fn new() -> Self {
        let line = NonNull::from(Box::leak(Box::new([0u8; LINE + 1])));
        let head = SinkHead { ir_high: std::ptr::null(), ir_low: std::ptr::null(), printed_bytes: 0, printed_lines: 0 };
        let sink = NonNull::from(Box::leak(Box::new(Sink { head, ir: IrCalibration::default(), lines: Vec::new() })));
        Serial { line, sink }
    }

    /// The line buffer, for `kilobee_boot`.
    pub fn line(&self) -> *mut c_char {
        self.line.as_ptr().cast()
    }

    /// The sink, for `kilobee_boot`.
    pub fn sink(&self) -> *mut c_void {
        self.sink.as_ptr().cast()
    }

    /// Keeps `calibration` as the robot's own copy of its tables and points
    /// `estimate_distance` at them: at `high` and `low` when given (the
    /// program's own tables in its image), else at the copy.
    ///
    /// # Safety
    ///
    /// No call into the program is running; `high` and `low` point to 14
    /// values each while the robot's calls run.
    pub unsafe fn calibrate(&mut self, calibration: IrCalibration, tables: Option<(*const u16, *const u16)>) {
        let sink = self.sink.as_ptr();
        // SAFETY: allocated in `new`; the C side does not touch it now. The
        // copy stays where it is while the robot lives.
        unsafe {
            (*sink).ir = calibration;
            let (high, low) = tables.unwrap_or(((*sink).ir.high.as_ptr(), (*sink).ir.low.as_ptr()));
            ((*sink).head.ir_high, (*sink).head.ir_low) = (high, low);
        }
    }

    /// The bytes and lines printed since last asked, as (lines, bytes), and
    /// starts counting again.
    ///
    /// # Safety
    ///
    /// No call into the program is running (it counts into them).
    pub unsafe fn take_printed(&mut self) -> (u32, u32) {
        let head = self.sink.as_ptr();
        // SAFETY: allocated in `new`, not otherwise borrowed outside calls.
        unsafe {
            let printed = ((*head).head.printed_lines, (*head).head.printed_bytes);
            ((*head).head.printed_lines, (*head).head.printed_bytes) = (0, 0);
            printed
        }
    }

    /// Moves the whole lines printed so far to `out`.
    ///
    /// # Safety
    ///
    /// No call into the program is running (it may append to the lines).
    pub unsafe fn drain_into(&mut self, out: &mut Vec<String>) {
        // SAFETY: allocated in `new`, not otherwise borrowed outside calls.
        out.append(unsafe { &mut (*self.sink.as_ptr()).lines });
    }
}

/// A serial port's state, saved ([`Serial::save`]): the line being printed,
/// the counters and the whole lines not yet drained.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SerialSaved {
    line: Box<[u8; LINE + 1]>,
    printed: (u32, u32),
    lines: Vec<String>,
}

impl SerialSaved {
    /// Bytes it holds, inline and on the heap.
    pub fn bytes(&self) -> usize {
        size_of::<Self>() + LINE + 1 + self.lines.iter().map(|l| 24 + l.capacity()).sum::<usize>()
    }
}

impl Serial {
    /// The port's state now.
    ///
    /// # Safety
    ///
    /// No call into the program is running.
    pub unsafe fn save(&self) -> SerialSaved {
        // SAFETY: allocated in `new`, not otherwise borrowed outside calls.
        unsafe {
            let sink = &*self.sink.as_ptr();
            SerialSaved {
                line: Box::new(*self.line.as_ptr()),
                printed: (sink.head.printed_lines, sink.head.printed_bytes),
                lines: sink.lines.clone(),
            }
        }
    }

    /// Puts `saved` back, in place (the calibration tables stay: they are
    /// the robot's for its life).
    ///
    /// # Safety
    ///
    /// No call into the program is running.
    pub unsafe fn restore(&mut self, saved: &SerialSaved) {
        // SAFETY: as in `save`.
        unsafe {
            *self.line.as_ptr() = *saved.line;
            let sink = &mut *self.sink.as_ptr();
            (sink.head.printed_lines, sink.head.printed_bytes) = saved.printed;
            sink.lines.clone_from(&saved.lines);
        }
    }
}

impl Drop for Serial {
    fn drop(&mut self) {
        // SAFETY: allocated in `new` by Box, freed once here.
        unsafe {
            drop(Box::from_raw(self.line.as_ptr()));
            drop(Box::from_raw(self.sink.as_ptr()));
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
        unsafe { (&mut (*sink.cast::<Sink>()).lines, std::slice::from_raw_parts(line.cast::<u8>(), len as usize)) };
    lines.push(String::from_utf8_lossy(bytes).into_owned());
}
