//! The robot model's distance measurement (docs/channel.md): a received
//! signal turned into the raw readings of kilolib's `distance_measurement_t`
//! by a nominal amplifier curve, each receiver's calibration table of that
//! curve, and kilolib's `estimate_distance` over them. The C host computes
//! the estimate with the same arithmetic, so a C program and a Rust
//! controller see the same millimetres.

use crate::controller::{DistanceMeasurement, IrCalibration};
use crate::params::IrParams;

/// The probability that a message from a sender of transmitter power `a`
/// reaches a receiver of sensitivity `b` and plateau `peak` (its drawn
/// `peak_j`; `ir.peak` for a nominal receiver) at `d` cm (docs/channel.md):
/// `peak / (1 + (d / (reach sqrt(a b)))^(2 / softness))` with the `[ir]`
/// table's `reach` (cm) and `softness`; the emulator cuts it at `ir.range`.
pub fn reception_probability(ir: &IrParams, d: f64, a: f64, b: f64, peak: f64) -> f64 {
    peak / (1.0 + (d / (ir.reach * (a * b).sqrt())).powf(2.0 / ir.softness))
}

/// Distance at which the received signal is the inverse-square law's
/// whatever `ir.falloff`, cm: the study's 7 cm filter, so that
/// `ir.distance_bias` keeps its meaning where estimates matter most.
pub const FALLOFF_AT: f64 = 7.0;

/// The received signal of a message sent `d` cm by a pair of gains `a`, `b`,
/// in mm of a nominal pair under the nominal inverse-square curve: `10 d
/// (d / d0)^(falloff / 2 - 1) / sqrt(a b) * exp(signal_noise * z)`, with
/// `d0` [`FALLOFF_AT`] and `z` the message's standard normal draw (a
/// brightness falling as `d^-falloff` seen through tables of `s^-2`).
pub fn signal(ir: &IrParams, d: f64, a: f64, b: f64, z: f64) -> f64 {
    10.0 * d * (d / FALLOFF_AT).powf(0.5 * ir.falloff - 1.0) / (a * b).sqrt() * (ir.signal_noise * z).exp()
}

/// Distance (mm) at which the nominal high-gain reading is 1020 counts.
const HIGH_AT: f64 = 38.0;

/// `x` rounded half away from zero, as `f64::round`, for `0 <= x < 2^31`
/// (without a call to libm's `round`).
#[inline]
fn round_small(x: f64) -> f64 {
    let t = f64::from(x as i32);
    if x - t >= 0.5 { t + 1.0 } else { t }
}

/// A reading of `scale (38 / s)^2` counts, rounded and clamped to the
/// 10-bit ADC's [0, 1023].
#[inline]
fn reading(scale: f64, ratio2: f64) -> i16 {
    // Clamped first: rounding cannot cross 1023 or 0, and the argument of
    // `round_small` stays small.
    round_small((scale * ratio2).clamp(0.0, 1023.0)) as i16
}

/// `(38 / s)^2`, with `s` at least 1 mm.
#[inline]
fn ratio2(s: f64) -> f64 {
    (HIGH_AT / s.max(1.0)).powi(2)
}

/// The nominal high-gain reading of a signal as bright as a nominal pair's
/// at `s` mm: `1020 (38 / s)^2`, clamped to the 10-bit ADC's [0, 1023].
pub fn high_gain(s: f64) -> i16 {
    reading(1020.0, ratio2(s))
}

/// The nominal low-gain reading: `300 (38 / s)^2`, clamped to [0, 1023].
pub fn low_gain(s: f64) -> i16 {
    reading(300.0, ratio2(s))
}

/// The raw readings of a signal as bright as a nominal pair's at `s` mm.
#[inline]
pub fn measurement(s: f64) -> DistanceMeasurement {
    let r2 = ratio2(s);
    DistanceMeasurement { high_gain: reading(1020.0, r2), low_gain: reading(300.0, r2) }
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
///
/// kilolib computes in doubles, but every value is a whole number exactly
/// representable (slope `2 (t_i - t_{i-1})`, intercept `t_i - (t_i -
/// t_{i-1}) i`), so integers give the same result.
#[inline]
fn from_table(reading: i16, table: &[u16; 14], none_above: Option<u8>) -> u8 {
    let reading = i32::from(reading);
    if reading > i32::from(table[0]) {
        return 0;
    }
    // Bit i set when the reading exceeds entry i (i = 1..13): the first
    // such entry is the lowest bit, found without a branch per entry.
    let mut above = 0u32;
    for (i, &t) in table.iter().enumerate().skip(1) {
        above |= u32::from(reading > i32::from(t)) << i;
    }
    let mut index = above.trailing_zeros() as usize;
    if above == 0 {
        match none_above {
            Some(d) => return d,
            None => index = 13,
        }
    }
    let (t, before) = (i32::from(table[index]), i32::from(table[index - 1]));
    let slope = 2 * (t - before);
    if slope == 0 {
        // kilolib divides by zero here; a flat segment carries no distance.
        return 255;
    }
    let b = (reading - (t - (t - before) * index as i32)) * 10;
    // |b| < 2^18 and 0 < |slope| <= 2046: a quotient that is not whole is
    // at least 1 / 2046 from the nearest integer, and `b * (1 / |slope|)`
    // is within 2^-32 of the quotient. Nudged 2^-20 away from zero (a whole
    // quotient computed just short of itself then truncates to itself), its
    // truncation is the integer quotient, without a division. A byte, as
    // kilolib's `uint8_t` keeps it.
    let b = if slope < 0 { -b } else { b };
    let q = f64::from(b) * RECIP[slope.unsigned_abs() as usize];
    (q + NUDGE.copysign(q)) as i32 as u8
}

/// See [`from_table`].
const NUDGE: f64 = 1.0 / (1u32 << 20) as f64;

/// `1 / s` for every slope magnitude `s` of a table of 10-bit readings
/// (0 for 0, never read).
static RECIP: [f64; 2048] = {
    let mut t = [0.0; 2048];
    let mut i = 1;
    while i < 2048 {
        t[i] = 1.0 / i as f64;
        i += 1;
    }
    t
};

/// kilolib's `estimate_distance`: millimetres from the high-gain reading
/// while it is below 900, the low-gain one while the high-gain is above 700,
/// a blend of both between, 33 mm added (the robots' diameter).
pub fn estimate_distance(calibration: &IrCalibration, m: &DistanceMeasurement) -> u8 {
    let hg = i32::from(m.high_gain);
    // kilolib blends in doubles: `33 + (h (900 - hg) + l (hg - 700)) / 200`
    // of whole, non-negative terms, whose fraction (a multiple of 1 / 200)
    // no rounding moves across an integer, so integers give its truncation.
    let mm = if hg >= 900 {
        33 + i32::from(from_table(m.low_gain, &calibration.low, Some(90)))
    } else if hg <= 700 {
        33 + i32::from(from_table(m.high_gain, &calibration.high, None))
    } else {
        let h = i32::from(from_table(m.high_gain, &calibration.high, None));
        let l = i32::from(from_table(m.low_gain, &calibration.low, Some(90)));
        33 + (h * (900 - hg) + l * (hg - 700)) / 200
    };
    // The C function returns a byte: the sum wraps.
    (mm as u32 & 0xff) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    /// kilolib's arithmetic in doubles, step by step, for the integer version.
    fn from_table_in_doubles(reading: i16, table: &[u16; 14], none_above: Option<u8>) -> u8 {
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
            return 255;
        }
        ((b as i32) / slope) as u8
    }

    /// kilolib's `estimate_distance` in doubles, over [`from_table_in_doubles`].
    fn estimate_in_doubles(calibration: &IrCalibration, m: &DistanceMeasurement) -> u8 {
        let high = (m.high_gain < 900).then(|| from_table_in_doubles(m.high_gain, &calibration.high, None));
        let low = (m.high_gain > 700).then(|| from_table_in_doubles(m.low_gain, &calibration.low, Some(90)));
        let mm = match (high, low) {
            (Some(h), Some(l)) => {
                33.0 + (f64::from(h) * (900.0 - f64::from(m.high_gain))
                    + f64::from(l) * (f64::from(m.high_gain) - 700.0))
                    / 200.0
            }
            (None, Some(l)) => 33.0 + f64::from(l),
            (Some(h), None) => 33.0 + f64::from(h),
            (None, None) => unreachable!("a reading is below 900 or above 700"),
        };
        (mm as i32 as u32 & 0xff) as u8
    }

    #[test]
    fn estimates_are_kilolibs_in_doubles_for_every_pair_of_readings() {
        let mut cals: Vec<IrCalibration> = [0.6, 1.0, 1.284, 2.0].iter().map(|&k| calibration(k)).collect();
        // Steep and flat segments: slopes up to 2046 of either sign.
        cals.push(IrCalibration {
            high: [1023, 0, 1023, 5, 1000, 1000, 3, 700, 699, 2, 1, 900, 0, 1023],
            low: [1023, 0, 512, 511, 300, 300, 1, 1023, 7, 3, 1000, 2, 1, 0],
        });
        for cal in &cals {
            for high_gain in -2..1027i16 {
                for low_gain in -2..1027i16 {
                    let m = DistanceMeasurement { high_gain, low_gain };
                    assert_eq!(estimate_distance(cal, &m), estimate_in_doubles(cal, &m), "{m:?} {cal:?}");
                }
            }
        }
    }

    #[test]
    fn every_quotient_of_a_table_is_the_integer_one() {
        // Every slope magnitude and every offset a reading can give.
        for slope in (-2046..=2046i32).filter(|s| s % 2 == 0 && *s != 0) {
            for b in (-(1 << 18)..(1 << 18)).step_by(13).chain([-262_143, 262_143, 0, slope, -slope, 10 * slope]) {
                let nudged = {
                    let n = if slope < 0 { -b } else { b };
                    let q = f64::from(n) * RECIP[slope.unsigned_abs() as usize];
                    (q + NUDGE.copysign(q)) as i32
                };
                assert_eq!(nudged, b / slope, "{b} / {slope}");
            }
        }
    }

    #[test]
    fn readings_round_as_f64_round_does() {
        // The definition, with libm's round, over signals from touching to
        // far beyond range, and every half-count boundary of both gains.
        let reference = |scale: f64, s: f64| (scale * (38.0 / s.max(1.0)).powi(2)).round().clamp(0.0, 1023.0) as i16;
        let mut signals: Vec<f64> = (0..200_000).map(|i| 0.5 + i as f64 * 0.001).collect();
        for scale in [1020.0f64, 300.0] {
            for c in 0..1024 {
                // s at which the reading is c + 0.5, and its neighbours.
                let s = 38.0 * (scale / (c as f64 + 0.5)).sqrt();
                signals.extend([s, s.next_up(), s.next_down()]);
            }
        }
        signals.extend([f64::INFINITY, 1e300, 0.0, -1.0, f64::NAN]);
        for &s in &signals {
            assert_eq!(high_gain(s), reference(1020.0, s), "s {s}");
            assert_eq!(low_gain(s), reference(300.0, s), "s {s}");
            assert_eq!(measurement(s), DistanceMeasurement { high_gain: high_gain(s), low_gain: low_gain(s) });
        }
    }

    #[test]
    fn integer_table_arithmetic_is_kilolibs_in_doubles_for_every_reading() {
        let mut tables: Vec<[u16; 14]> = Vec::new();
        for k in [0.6, 0.8, 1.0, 1.1, 1.284, 1.5, 2.0] {
            let c = calibration(k);
            tables.push(c.high);
            tables.push(c.low);
        }
        // Not monotone, with flat segments and rises: every branch.
        tables.push([900, 900, 800, 850, 600, 600, 400, 500, 200, 100, 100, 50, 60, 0]);
        tables.push([1023; 14]);
        for t in &tables {
            for reading in -3..1030i16 {
                for none in [None, Some(90)] {
                    assert_eq!(
                        from_table(reading, t, none),
                        from_table_in_doubles(reading, t, none),
                        "{reading} {t:?}"
                    );
                }
            }
        }
    }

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
