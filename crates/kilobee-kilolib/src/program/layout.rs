//! The structs `c/host.c` shares with Rust, and the check on load that both
//! sides lay them out alike.

use std::ffi::{c_char, c_void};
use std::mem::{offset_of, size_of};

use crate::KilolibError;

/// `kilobee_host.flags`: the program reported a detection.
pub const DETECTION: u8 = 1;
/// `kilobee_host.flags`: the program set Kilombo's `obstacles` callback.
pub const OBSTACLES: u8 = 2;
/// `kilobee_host.flags`: the program set Kilombo's `botinfo` callback.
pub const BOTINFO: u8 = 4;
/// `kilobee_host.flags`: the program printed a whole line.
pub const SERIAL: u8 = 8;
/// `kilobee_host.flags`: the program printed (counted in [`SinkHead`]).
pub const PRINTED: u8 = 16;

/// The serial sink's function (`kilobee_emit_t`).
pub type Emit = unsafe extern "C" fn(sink: *mut c_void, line: *const c_char, len: u32);

/// One robot's host state (`kilobee_host_t` in `c/host.c`), beside the
/// robot's image: naturally aligned fields with no padding, so that packing
/// cannot change it; what a loop call touches first (in the cache line of a
/// small image).
#[repr(C)]
pub struct Host {
    pub loop_fn: usize,
    pub left: u8,
    pub right: u8,
    pub color: u8,
    pub flags: u8,
    pub delay_ticks: u32,
    pub setup: usize,
    pub botinfo: usize,
    pub sink: *mut c_void,
    pub emit: Option<Emit>,
    pub line: *mut c_char,
    pub soft: u32,
    pub hard: u32,
    pub delay_ms: u32,
    pub detection_window: u32,
    pub line_len: u32,
    pub detected: u16,
    pub per_site: [u16; 8],
    pub initial: u8,
    pub detection_sites: u8,
}

/// The start of a robot's serial sink (`kilobee_sink_t` in `c/host.c`),
/// what only some calls touch.
#[repr(C)]
pub struct SinkHead {
    /// The robot's `kilo_irhigh` and `kilo_irlow` as `estimate_distance`
    /// reads them; null without a calibration.
    pub ir_high: *const u16,
    pub ir_low: *const u16,
    /// Bytes and lines printed since the flag [`PRINTED`] was last cleared.
    pub printed_bytes: u32,
    pub printed_lines: u32,
}

/// Sizes and offsets of [`SinkHead`], in the order of `kilobee_sink_layout`.
pub const SINK_LAYOUT: [(&str, usize); 5] = [
    ("sizeof(kilobee_sink_t)", size_of::<SinkHead>()),
    ("offsetof(kilobee_sink_t, ir_high)", offset_of!(SinkHead, ir_high)),
    ("offsetof(kilobee_sink_t, ir_low)", offset_of!(SinkHead, ir_low)),
    ("offsetof(kilobee_sink_t, printed_bytes)", offset_of!(SinkHead, printed_bytes)),
    ("offsetof(kilobee_sink_t, printed_lines)", offset_of!(SinkHead, printed_lines)),
];

/// `left`, `right`, `color` and `flags` as one little-endian word (read
/// after every call).
pub const OUTPUTS: usize = offset_of!(Host, left);
const _: () = assert!(OUTPUTS.is_multiple_of(4) && offset_of!(Host, flags) == OUTPUTS + 3);

/// kilolib's `message_t`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct CMessage {
    pub data: [u8; 9],
    pub kind: u8,
    pub crc: u16,
}

/// Sizes and offsets of the shared structs, in the order of `kilobee_layout`
/// in `c/host.c`.
pub const LAYOUT: [(&str, usize); 21] = [
    ("sizeof(kilobee_host_t)", size_of::<Host>()),
    ("offsetof(kilobee_host_t, sink)", offset_of!(Host, sink)),
    ("offsetof(kilobee_host_t, emit)", offset_of!(Host, emit)),
    ("offsetof(kilobee_host_t, line)", offset_of!(Host, line)),
    ("offsetof(kilobee_host_t, soft)", offset_of!(Host, soft)),
    ("offsetof(kilobee_host_t, hard)", offset_of!(Host, hard)),
    ("offsetof(kilobee_host_t, delay_ms)", offset_of!(Host, delay_ms)),
    ("offsetof(kilobee_host_t, detection_window)", offset_of!(Host, detection_window)),
    ("offsetof(kilobee_host_t, line_len)", offset_of!(Host, line_len)),
    ("offsetof(kilobee_host_t, detected)", offset_of!(Host, detected)),
    ("offsetof(kilobee_host_t, per_site)", offset_of!(Host, per_site)),
    ("offsetof(kilobee_host_t, initial)", offset_of!(Host, initial)),
    ("offsetof(kilobee_host_t, detection_sites)", offset_of!(Host, detection_sites)),
    ("offsetof(kilobee_host_t, left)", offset_of!(Host, left)),
    ("offsetof(kilobee_host_t, right)", offset_of!(Host, right)),
    ("offsetof(kilobee_host_t, color)", offset_of!(Host, color)),
    ("offsetof(kilobee_host_t, flags)", offset_of!(Host, flags)),
    ("sizeof(message_t)", size_of::<CMessage>()),
    ("offsetof(message_t, data)", offset_of!(CMessage, data)),
    ("offsetof(message_t, type)", offset_of!(CMessage, kind)),
    ("offsetof(message_t, crc)", offset_of!(CMessage, crc)),
];

/// Compares the layout a library's C runtime reports (`kilobee_layout`) with
/// Rust's.
///
/// # Errors
///
/// [`KilolibError::Layout`] at the first size or offset that differs.
pub fn check(c: &[u32]) -> Result<(), KilolibError> {
    check_table(c, &LAYOUT, "kilobee_layout")
}

/// Compares `kilobee_sink_layout` with Rust's [`SINK_LAYOUT`].
///
/// # Errors
///
/// As [`check`].
pub fn check_sink(c: &[u32]) -> Result<(), KilolibError> {
    check_table(c, &SINK_LAYOUT, "kilobee_sink_layout")
}

fn check_table(c: &[u32], table: &[(&str, usize)], name: &str) -> Result<(), KilolibError> {
    if c.len() != table.len() {
        let (c, rust) = (c.len() as u64, table.len() as u64);
        return Err(KilolibError::Layout { item: format!("entries of {name}"), c, rust });
    }
    for (&(item, rust), &c) in table.iter().zip(c) {
        if u64::from(c) != rust as u64 {
            return Err(KilolibError::Layout { item: item.into(), c: c.into(), rust: rust as u64 });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layout_check_names_the_first_size_or_offset_that_differs() {
        let rust: Vec<u32> = LAYOUT.iter().map(|&(_, v)| v as u32).collect();
        assert_eq!(check(&rust), Ok(()));
        let mut wrong = rust.clone();
        wrong[4] += 2;
        let item = "offsetof(kilobee_host_t, soft)".to_string();
        let expect = KilolibError::Layout { item, c: u64::from(rust[4]) + 2, rust: u64::from(rust[4]) };
        assert_eq!(check(&wrong), Err(expect));
        let e = check(&rust[..20]).unwrap_err();
        assert!(matches!(e, KilolibError::Layout { c: 20, rust: 21, .. }), "{e}");
    }

    #[test]
    fn the_sink_layout_check_names_its_table() {
        let rust: Vec<u32> = SINK_LAYOUT.iter().map(|&(_, v)| v as u32).collect();
        assert_eq!(check_sink(&rust), Ok(()));
        let mut wrong = rust.clone();
        wrong[3] += 4;
        let item = "offsetof(kilobee_sink_t, printed_bytes)".to_string();
        assert_eq!(check_sink(&wrong), Err(KilolibError::Layout { item, c: 20, rust: 16 }));
        let item = "entries of kilobee_sink_layout".to_string();
        assert_eq!(check_sink(&rust[..4]), Err(KilolibError::Layout { item, c: 4, rust: 5 }));
    }
}
