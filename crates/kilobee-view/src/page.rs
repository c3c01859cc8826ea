//! The page: the viewer's HTML, script and style (`assets/viewer.html`) with
//! the run's data inline, so one file opens from `file://` with no network.

use base64::Engine as _;
use base64::engine::general_purpose::STANDARD;
use serde::Serialize;

use crate::replay::{Facts, Replay};

const TEMPLATE: &str = include_str!("../assets/viewer.html");
const MARKER: &str = "/*KILOBEE_DATA*/null";

fn b64<T: Copy, const W: usize>(values: &[T], bytes: impl Fn(T) -> [u8; W]) -> String {
    let mut raw = Vec::with_capacity(values.len() * W);
    values.iter().for_each(|&v| raw.extend_from_slice(&bytes(v)));
    STANDARD.encode(raw)
}

#[derive(Serialize)]
struct Group {
    window: u32,
    delta_t: u32,
    /// u16 little-endian triples (i, j, distance in 0.01 cm).
    links: String,
}

#[derive(Serialize)]
struct Rep {
    replicate: u64,
    frames: usize,
    /// Little-endian arrays, base64: u32 loops, i16 x/y pairs (0.01 cm),
    /// u8 headings (1/256 turn), u8 LED codes, f32 fractions, u16 detections.
    loops: String,
    xy: String,
    heading: String,
    led: String,
    fractions: String,
    contacts: Vec<Group>,
    detections: String,
    /// u32 pairs: the quenched proximity network.
    edges: String,
}

#[derive(Serialize)]
struct Data<'a> {
    facts: &'a Facts,
    /// LED names by code, for the page's robot details.
    leds: &'a [&'a str],
    replicates: Vec<Rep>,
}

/// The viewer page for `replay`.
///
/// # Complexity
///
/// O(data): the page holds 8 bytes (base64 of 6) per robot and frame.
pub fn page(replay: &Replay) -> String {
    let replicates = replay
        .replicates
        .iter()
        .enumerate()
        .map(|(i, r)| Rep {
            replicate: r.replicate,
            frames: r.loops.len(),
            loops: b64(&r.loops, u32::to_le_bytes),
            xy: b64(&r.xy, i16::to_le_bytes),
            heading: STANDARD.encode(&r.heading),
            led: STANDARD.encode(&r.led),
            fractions: b64(&r.fractions, f32::to_le_bytes),
            contacts: r
                .contacts
                .iter()
                .map(|g| Group { window: g.window, delta_t: g.delta_t, links: b64(&g.links, u16::to_le_bytes) })
                .collect(),
            detections: b64(&r.detections, u16::to_le_bytes),
            edges: b64(replay.edges.get(i).map_or(&[][..], Vec::as_slice), u32::to_le_bytes),
        })
        .collect();
    let json = serde_json::to_string(&Data { facts: &replay.facts, leds: &kilobee_format::Led::NAMES, replicates })
        .unwrap_or_else(|_| "null".into());
    // Inside a <script>, "</" would end it.
    TEMPLATE.replacen(MARKER, &json.replace("</", "<\\/"), 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn template_has_one_marker() {
        assert_eq!(TEMPLATE.matches(MARKER).count(), 1);
    }

    #[test]
    fn arrays_are_little_endian_base64() {
        assert_eq!(b64(&[1u16, 258], u16::to_le_bytes), STANDARD.encode([1, 0, 2, 1]));
        assert_eq!(b64(&[-2i16], i16::to_le_bytes), STANDARD.encode([0xfe, 0xff]));
    }
}
