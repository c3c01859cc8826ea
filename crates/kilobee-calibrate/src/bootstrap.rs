//! Standard errors of a data set's quantities by a two-stage bootstrap
//! over pairs: each resample draws the receivers with replacement, then,
//! for each receiver drawn, its pairs (receiver and sender) with
//! replacement, from the `CALIBRATE` stream (`kilobee_random::stream`).
//!
//! A pair is the unit of messages and estimates, because they share the
//! pair's gains and the receiver's calibration: resampling messages would
//! treat thousands of correlated estimates as independent and understate
//! the error. The receivers are drawn first because a receiver's pairs share
//! its sensitivity and calibration too (in the 5-robot log one receiver
//! hears everyone twice as often as the others do): a plain resample of
//! pairs would understate the error of the mean rate and of the estimates'
//! quantiles. With one receiver it is a plain resample of its pairs. The
//! loop duration and the bytes a loop printed are the drawn receivers'. A
//! quantity's standard error is the standard deviation (n - 1) of its values
//! over the resamples in which it exists (the receivers' CV needs two
//! receivers drawn).

use std::collections::BTreeMap;

use rand::{Rng, RngExt};

use crate::quantities::{Observed, Quantity};

/// Resamples of a calibration's bootstrap.
pub const RESAMPLES: usize = 200;

/// The bootstrap standard error of every quantity of `obs`, from
/// `resamples` resamples drawn with `rng`.
pub fn standard_errors<R: Rng + ?Sized>(obs: &Observed, resamples: usize, rng: &mut R) -> BTreeMap<Quantity, f64> {
    let nr = obs.receivers.len();
    let mut of: Vec<Vec<usize>> = vec![Vec::new(); nr];
    for (p, pair) in obs.pairs.iter().enumerate() {
        of[pair.receiver].push(p);
    }
    let mut values: BTreeMap<Quantity, Vec<f64>> = BTreeMap::new();
    let mut receivers = vec![0; nr];
    let mut pairs: Vec<(usize, usize)> = Vec::with_capacity(obs.pairs.len());
    for _ in 0..resamples {
        receivers.iter_mut().for_each(|r| *r = rng.random_range(0..nr));
        pairs.clear();
        for (draw, &r) in receivers.iter().enumerate() {
            let own = &of[r];
            for _ in 0..own.len() {
                pairs.push((own[rng.random_range(0..own.len())], draw));
            }
        }
        for (q, v) in obs.measure(&pairs, &receivers) {
            values.entry(q).or_default().push(v);
        }
    }
    values
        .into_iter()
        .filter(|(_, v)| v.len() >= 2)
        .map(|(q, v)| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
            (q, var.sqrt())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::LogFormat;
    use crate::logs::parse_text;
    use kilobee_random::stream;

    #[test]
    fn the_standard_error_of_a_mean_rate_is_the_spread_over_pairs_by_root_n() {
        // One receiver hearing 40 senders at rates 1, 2, 1, 2, ... in a
        // per-message log of 30.52 s: the rates' SD is 0.5064 (n - 1), so the
        // bootstrap SE of their mean is about 0.5 / sqrt(40) = 0.079. With
        // 2000 resamples its own relative error is about 1/sqrt(2 * 2000) =
        // 1.6%: within 5% of the exact plug-in value 0.5 / sqrt(40).
        let f = LogFormat::built_in("distance").unwrap();
        let mut text = String::new();
        for s in 1..=40 {
            let n = if s % 2 == 0 { 2 } else { 1 };
            for k in 0..n {
                text.push_str(&format!("0,0,{s},{},60,0,0\n", s * 10 + k));
            }
        }
        text.push_str("0,0,1,916,60,0,0\n");
        let log = parse_text("d.csv", &text, &f, 0).unwrap();
        let obs = Observed::from_logs(&[log], &f, &[vec![]], 0.0);
        assert_eq!(obs.pairs.len(), 40);
        let se = standard_errors(&obs, 2000, &mut stream::rng(1, 0, stream::CALIBRATE));
        let rates: Vec<f64> = (0..40).map(|p| obs.rate(p)).collect();
        let m = rates.iter().sum::<f64>() / 40.0;
        let plug_in = (rates.iter().map(|r| (r - m).powi(2)).sum::<f64>() / 40.0).sqrt() / 40f64.sqrt();
        let got = se[&Quantity::RateMean];
        assert!((got / plug_in - 1.0).abs() < 0.05, "bootstrap {got}, plug-in {plug_in}");
        // One receiver: its loop and CV have no spread to resample.
        assert!(!se.contains_key(&Quantity::ReceiverCv));
    }

    #[test]
    fn receivers_are_drawn_before_their_pairs() {
        // Two receivers of 10 pairs each, every pair of the first at rate a,
        // of the second at 3a: no spread within a receiver. Drawing the two
        // receivers gives both first (mean a, 1/4), both second (3a, 1/4) or
        // one of each (2a, 1/2): SE = a / sqrt(2). A plain resample of the 20
        // pairs would give a / sqrt(20) instead. The SD of 2000 resamples of
        // this three-point law has a relative error of about
        // sqrt((kurtosis - 1) / (4 * 2000)) = 1.1% (kurtosis 2): within 5%.
        let f = LogFormat::built_in("distance").unwrap();
        let first: String = (0..10).map(|k| format!("0,0,{},{},60,0,0\n", 10 + k, 6 * k)).collect();
        let second: String = (0..30).map(|i| format!("1,0,{},{},60,0,0\n", 10 + i % 10, (i * 54 + 14) / 29)).collect();
        let a = parse_text("a.csv", &first, &f, 0).unwrap();
        let b = parse_text("b.csv", &second, &f, 0).unwrap();
        let obs = Observed::from_logs(&[a, b], &f, &[vec![], vec![]], 0.0);
        assert_eq!(obs.pairs.len(), 20);
        let rate = 30.52 / 54.0;
        let r: Vec<f64> = (0..20).map(|p| obs.rate(p) / rate).collect();
        assert!(r[..10].iter().all(|&x| (x - 1.0).abs() < 1e-12), "{r:?}");
        assert!(r[10..].iter().all(|&x| (x - 3.0).abs() < 1e-12), "{r:?}");
        let se = standard_errors(&obs, 2000, &mut stream::rng(2, 0, stream::CALIBRATE));
        let want = rate / 2f64.sqrt();
        let got = se[&Quantity::RateMean];
        assert!((got / want - 1.0).abs() < 0.05, "bootstrap {got}, two-stage {want}");
    }
}
