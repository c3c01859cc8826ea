//! The robot model's distance measurement (docs/channel.md): a received
//! signal turned into the raw readings of kilolib's `distance_measurement_t`
//! by a nominal amplifier curve, each receiver's calibration table of that
//! curve, and kilolib's `estimate_distance` over them. The C host computes
//! the estimate with the same arithmetic, so a C program and a Rust
//! controller see the same millimetres.

use crate::controller::{DistanceMeasurement, IrCalibration};
use crate::params::IrParams;

/// The probability that a message from a sender of transmitter power `a`
/// reaches a receiver of sensitivity `b` at `d` cm (docs/channel.md):
/// `peak / (1 + (d / (reach sqrt(a b)))^(2 / softness))` with the `[ir]`
/// table's `peak`, `reach` (cm) and `softness`; the emulator cuts it at
/// `ir.range`.
pub fn reception_probability(ir: &IrParams, d: f64, a: f64, b: f64) -> f64 {
    ir.peak / (1.0 + (d / (ir.reach * (a * b).sqrt())).powf(2.0 / ir.softness))
}

/// The received signal of a message sent `d` cm by a pair of gains `a`, `b`,
/// in mm of a nominal pair: `10 d / sqrt(a b) * exp(signal_noise * z)`, with
/// `z` the message's standard normal draw.
pub fn signal(ir: &IrParams, d: f64, a: f64, b: f64, z: f64) -> f64 {
    10.0 * d / (a * b).sqrt() * (ir.signal_noise * z).exp()
}

/// Distance (mm) at which the nominal high-gain reading is 1020 counts.
const HIGH_AT: f64 = 38.0;

/// The nominal high-gain reading of a signal as bright as a nominal pair's
/// at `s` mm: `1020 (38 / s)^2`, clamped to the 10-bit ADC's [0, 1023].
pub fn high_gain(s: f64) -> i16 {
    (1020.0 * (HIGH_AT / s.max(1.0)).powi(2)).round().clamp(0.0, 1023.0) as i16
}

/// The nominal low-gain reading: `300 (38 / s)^2`, clamped to [0, 1023].
pub fn low_gain(s: f64) -> i16 {
    (300.0 * (HIGH_AT / s.max(1.0)).powi(2)).round().clamp(0.0, 1023.0) as i16
}

/// The raw readings of a signal as bright as a nominal pair's at `s` mm.
pub fn measurement(s: f64) -> DistanceMeasurement {
    DistanceMeasurement { high_gain: high_gain(s), low_gain: low_gain(s) }
}

/// The calibration table of a receiver whose estimates are `k` times too
/// long: the nominal readings at `(33 + 5 i) / k` mm, `i = 0..13`.
pub fn calibration(k: f64) -> IrCalibration {
    let at = |i: usize| (33.0 + 5.0 * i as f64) / k;
    IrCalibration {
        high: std::array::from_fn(|i| high_gain(at(i)) as u16),
        low: std::array::from_fn(|i| low_gain(at(i)) as u16),
    }
}

/// One gain's distance beyond 33 mm from its table, as kilolib computes it:
/// the first entry the reading exceeds and the segment before it (the last
/// segment when it exceeds none), integer division of the scaled offset by
/// the slope, stored in a byte.
fn from_table(reading: i16, table: &[u16; 14], none_above: Option<u8>) -> u8 {
    if i32::from(reading) > i32::from(table[0]) {
        return 0;
    }
    let index = match (1..14).find(|&i| i32::from(reading) > i32::from(table[i])) {
        Some(i) => i,
        None => match none_above {
            Some(d) => return d,
            None => 13,
        },
    };
    let slope = (i32::from(table[index]) - i32::from(table[index - 1])) as f64 / 0.5;
    let b = f64::from(table[index]) - slope * (index as f64 * 0.5);
    let b = (f64::from(reading) - b) * 10.0;
    let slope = slope as i32;
    if slope == 0 {
        // kilolib divides by zero here; a flat segment carries no distance.
        return 255;
    }
    // Rust's `as` saturates where C's conversion is undefined.
    ((b as i32) / slope) as u8
}

/// kilolib's `estimate_distance`: millimetres from the high-gain reading
/// while it is below 900, the low-gain one while the high-gain is above 700,
/// a blend of both between, 33 mm added (the robots' diameter).
pub fn estimate_distance(calibration: &IrCalibration, m: &DistanceMeasurement) -> u8 {
    let high = (m.high_gain < 900).then(|| from_table(m.high_gain, &calibration.high, None));
    let low = (m.high_gain > 700).then(|| from_table(m.low_gain, &calibration.low, Some(90)));
    let mm = match (high, low) {
        (Some(h), Some(l)) => {
            33.0 + (f64::from(h) * (900.0 - f64::from(m.high_gain)) + f64::from(l) * (f64::from(m.high_gain) - 700.0))
                / 200.0
        }
        (None, Some(l)) => 33.0 + f64::from(l),
        (Some(h), None) => 33.0 + f64::from(h),
        (None, None) => unreachable!("a reading is below 900 or above 700"),
    };
    // The C function returns a byte: the sum wraps.
    (mm as i32 as u32 & 0xff) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nominal_receiver_estimates_the_signal_distance_to_a_few_mm() {
        let cal = calibration(1.0);
        for s in [34.0, 40.0, 45.0, 50.0, 60.0, 70.0, 85.0, 97.0] {
            let e = f64::from(estimate_distance(&cal, &measurement(s)));
            assert!((e - s).abs() <= 3.0, "s {s} mm estimated {e}");
        }
        // Touching or closer saturates at the diameter.
        assert_eq!(estimate_distance(&cal, &measurement(20.0)), 33);
    }

    #[test]
    fn a_receiver_calibrated_long_estimates_long() {
        let cal = calibration(1.25);
        let e = f64::from(estimate_distance(&cal, &measurement(60.0)));
        assert!((e - 75.0).abs() <= 3.0, "{e}");
    }

    #[test]
    fn the_arithmetic_is_kilolibs_on_a_hand_computed_case() {
        // Table 1000, 900, ..., 0 (high) and a reading of 850: the first
        // entry below it is index 2 (800); slope (800 - 900) / 0.5 = -200,
        // b = 800 + 200 * 1 = 1000, (850 - 1000) * 10 = -1500, / -200 = 7.
        let mut cal = IrCalibration::default();
        for i in 0..14 {
            cal.high[i] = 1000u16.saturating_sub(100 * i as u16);
            cal.low[i] = 300u16.saturating_sub(20 * i as u16);
        }
        assert_eq!(estimate_distance(&cal, &DistanceMeasurement { high_gain: 650, low_gain: 0 }), 33 + 17);
        // 850 is above 700: low gain 250 against 300, 280, 260, 240: index 3,
        // slope -40, b = 240 + 40 * 1.5 = 300, (250 - 300) * 10 / -40 = 12;
        // high: index 2, 7; blend 33 + (7 * 50 + 12 * 150) / 200 = 43.75.
        assert_eq!(estimate_distance(&cal, &DistanceMeasurement { high_gain: 850, low_gain: 250 }), 43);
    }
}
