//! The loss a calibration minimises: over every data set and every quantity
//! that enters it ([`Quantity::in_loss`]), the squared difference between
//! the simulated and the measured value, standardised by the measured
//! value's bootstrap standard error (floored at [`Quantity::se_floor`]):
//!
//! ```text
//! loss = sum over data sets d, quantities q of ((sim_dq - measured_dq) / se_dq)^2
//! ```
//!
//! so each term is a squared z-score, about 1 for a model that agrees with
//! the robots within their error. A quantity the simulation does not
//! produce (no pair heard at all, say) adds [`MISSING`].

use std::collections::BTreeMap;

use crate::quantities::Quantity;

/// The term of a quantity measured but not produced by the simulation.
pub const MISSING: f64 = 1e4;

/// One measured quantity the loss compares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// The quantity.
    pub quantity: Quantity,
    /// Its measured value.
    pub measured: f64,
    /// Its standard error, floored.
    pub se: f64,
}

/// The targets of a data set: its measured quantities that enter the loss,
/// with their standard errors (floored; a quantity without one gets the floor).
pub fn targets(measured: &BTreeMap<Quantity, f64>, se: &BTreeMap<Quantity, f64>) -> Vec<Target> {
    measured
        .iter()
        .filter(|(q, v)| q.in_loss() && v.is_finite())
        .map(|(&quantity, &measured)| {
            let se = se.get(&quantity).copied().unwrap_or(0.0).max(quantity.se_floor());
            Target { quantity, measured, se }
        })
        .collect()
}

/// The z-score `(simulated - measured) / SE` of each target against
/// `simulated` (0 for a quantity the simulation does not produce: its
/// penalty is in [`terms`] only).
pub fn residuals(targets: &[Target], simulated: &BTreeMap<Quantity, f64>) -> Vec<f64> {
    targets
        .iter()
        .map(|t| match simulated.get(&t.quantity) {
            Some(s) if s.is_finite() => (s - t.measured) / t.se,
            _ => 0.0,
        })
        .collect()
}

/// The squared z-score of each target against `simulated`.
pub fn terms(targets: &[Target], simulated: &BTreeMap<Quantity, f64>) -> Vec<f64> {
    targets
        .iter()
        .map(|t| match simulated.get(&t.quantity) {
            Some(s) if s.is_finite() => ((s - t.measured) / t.se).powi(2),
            _ => MISSING,
        })
        .collect()
}

/// The loss of `simulated` against `targets`.
pub fn loss(targets: &[Target], simulated: &BTreeMap<Quantity, f64>) -> f64 {
    terms(targets, simulated).iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn squared_z_scores_with_floors_and_a_missing_quantity() {
        let measured = BTreeMap::from([
            (Quantity::RateMean, 1.4),
            (Quantity::LoopMs, 18.9),
            (Quantity::RateMax, 2.0),
            (Quantity::DistanceMedian, 88.0),
        ]);
        let se = BTreeMap::from([(Quantity::RateMean, 0.1), (Quantity::LoopMs, 0.001)]);
        let t = targets(&measured, &se);
        // RateMax is reported only; LoopMs's 0.001 ms is floored at 0.01; the
        // median has no SE: its floor, 0.5 mm.
        let got: Vec<(Quantity, f64)> = t.iter().map(|t| (t.quantity, t.se)).collect();
        assert_eq!(got, [(Quantity::RateMean, 0.1), (Quantity::LoopMs, 0.01), (Quantity::DistanceMedian, 0.5)]);
        let sim = BTreeMap::from([(Quantity::RateMean, 1.2), (Quantity::LoopMs, 18.92)]);
        let l = loss(&t, &sim);
        let want = (0.2f64 / 0.1).powi(2) + (0.02f64 / 0.01).powi(2) + MISSING;
        assert!((l - want).abs() < 1e-9, "{l} {want}");
    }
}
