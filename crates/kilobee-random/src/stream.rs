//! Seeded random streams.
//!
//! Every random number in kilobee comes from [`rng`]`(seed, task, stream)`: `task`
//! is the replicate (or sweep point and replicate), `stream` names the purpose
//! (dynamics, placement, ...). Streams depend on nothing else, so output is
//! identical whatever the thread count or the order tasks run in.
//!
//! The generator is xoshiro256++ (`rand_xoshiro`), seeded through SplitMix64
//! from a SplitMix64 hash of the three words. Both are portable and fixed: a
//! given triple gives the same numbers on every platform and every release, and
//! value-stability tests pin them.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The generator behind every stream.
pub type StreamRng = Xoshiro256PlusPlus;

/// Stream of the decision dynamics.
pub const DYNAMICS: u64 = 0;
/// Stream of random initial positions (spatial levels).
pub const PLACEMENT: u64 = 1;
/// Stream of bootstrap resampling in analyses.
pub const BOOTSTRAP: u64 = 2;
/// Stream of emulated robot bodies: initial headings, speed and turn factors.
pub const BODIES: u64 = 3;
/// Stream of the infrared medium: phases, receptions, distance noise.
pub const MEDIUM: u64 = 4;
/// Stream of the random assignment of initial states to emulated robots.
pub const STATES: u64 = 5;
/// Stream of synthetic camera frames: sensor noise, LED brightness.
pub const CAMERA: u64 = 6;
/// Stream of the robot channel model's per-robot draws: clock rates,
/// transmitter powers, receiver sensitivities, calibration errors.
pub const CHANNEL: u64 = 7;
/// Stream of `kilobee calibrate`: bootstrap resampling of logged pairs.
pub const CALIBRATE: u64 = 8;
/// Robot `i`'s own stream (its controller's random numbers) is `ROBOT + i`.
pub const ROBOT: u64 = 1 << 32;

/// SplitMix64's finaliser: a bijection on u64 with good avalanche.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of point `point` of a sweep with seed `seed`: its replicates then
/// use `rng(point_seed(seed, point), replicate, stream)`.
pub fn point_seed(seed: u64, point: u64) -> u64 {
    mix(mix(seed ^ 0x5EED_5EED_5EED_5EED) ^ point)
}

/// The random stream for `(seed, task, stream)`.
pub fn rng(seed: u64, task: u64, stream: u64) -> StreamRng {
    StreamRng::seed_from_u64(mix(mix(mix(seed) ^ task) ^ stream))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn value_stability() {
        // Pinned: changing these numbers changes every output of kilobee.
        let mut r = rng(7, 0, DYNAMICS);
        let got: Vec<u64> = (0..3).map(|_| r.next_u64()).collect();
        assert_eq!(got, PINNED);
    }

    const PINNED: [u64; 3] = [6030822687497266083, 17131925172692096641, 7087186122061582747];

    #[test]
    fn streams_differ() {
        let first = |s, t, st| rng(s, t, st).next_u64();
        let all = [first(7, 0, 0), first(7, 1, 0), first(7, 0, 1), first(8, 0, 0), first(0, 7, 0), first(0, 0, 7)];
        for i in 0..all.len() {
            for j in 0..i {
                assert_ne!(all[i], all[j]);
            }
        }
    }
}
