#![doc = include_str!("../README.md")]

pub mod stream;

use rand::Rng;

/// `2^-53`: one step of a 53-bit uniform draw.
const U53: f64 = 1.0 / 9_007_199_254_740_992.0;

/// The top 53 bits of one `u64`: an integer uniform in `[0, 2^53)`. Compare it
/// with `(p * 2^53) as u64` to draw an event of probability `p` without a
/// conversion to floating point.
#[inline]
pub fn bits53<R: Rng + ?Sized>(rng: &mut R) -> u64 {
    rng.next_u64() >> 11
}

/// A uniform number in `[0, 1)` with 53 random bits (every value a multiple
/// of `2^-53`), from one `u64` of `rng`.
#[inline]
pub fn uniform<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    bits53(rng) as f64 * U53
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_is_the_top_53_bits() {
        let mut a = stream::rng(1, 2, 3);
        let mut b = stream::rng(1, 2, 3);
        for _ in 0..1000 {
            let bits = b.next_u64() >> 11;
            let u = uniform(&mut a);
            assert_eq!(u, bits as f64 / 9_007_199_254_740_992.0);
            assert!((0.0..1.0).contains(&u));
        }
    }

    #[test]
    fn uniform_mean_and_variance() {
        // 10^5 draws: mean 1/2 with standard error sqrt(1/12 / 10^5) = 9.1e-4;
        // accept 5 standard errors.
        let mut rng = stream::rng(11, 0, 0);
        let n = 100_000;
        let xs: Vec<f64> = (0..n).map(|_| uniform(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        assert!((mean - 0.5).abs() < 5.0 * (1.0f64 / 12.0 / n as f64).sqrt(), "{mean}");
        assert!((var - 1.0 / 12.0).abs() < 0.002, "{var}");
    }
}
