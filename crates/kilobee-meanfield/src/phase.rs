//! Phase grids: stationary fractions and consensus over a (discovery, lambda)
//! plane, and the crossover `lambda*` against discovery for several qualities.
//!
//! A discovery *family* is a line through discovery space,
//! `pi_j(s) = offset_j + s * weight_j`: weights `[1, 1]` is the symmetric plane
//! (`s = pi_1 = pi_2`), weights `[2, 1]` the asymmetric one of the study
//! (`s = 0.2` gives `pi = [0.4, 0.2]`), and an offset holds some sites fixed.

use kilobee_model::{Model, ParamError, Site};

use crate::crossover::{Crossover, crossover};
use crate::stationary::{Stationary, stationary};

/// `pi_j(s) = offset_j + s * weight_j`.
#[derive(Debug, Clone, PartialEq)]
pub struct Family {
    /// `offset_j`: the discovery of site j at `s = 0`, one per site.
    pub offset: Vec<f64>,
    /// `weight_j`: how fast site j's discovery grows with `s`, one per site.
    pub weights: Vec<f64>,
}

impl Family {
    /// Every one of the `k` sites discovered equally: `pi_j = s`.
    pub fn symmetric(k: usize) -> Self {
        Family { offset: vec![0.0; k], weights: vec![1.0; k] }
    }

    /// The discoveries `pi_j(s)` of the family at scale `s`, one per site
    /// (unchecked; see [`Family::check`]).
    pub fn discovery(&self, s: f64) -> Vec<f64> {
        self.offset.iter().zip(&self.weights).map(|(o, w)| o + s * w).collect()
    }

    /// `model` with the discovery of the family at `s`.
    ///
    /// # Errors
    ///
    /// When the family has the wrong length or gives an invalid discovery at `s`.
    pub fn apply(&self, model: &Model, s: f64) -> Result<Model, ParamError> {
        if self.offset.len() != model.k() || self.weights.len() != model.k() {
            return Err(ParamError::new(
                "family",
                format!("offset {:?}, weights {:?}", self.offset, self.weights),
                format!("{} offsets and {} weights, one per site", model.k(), model.k()),
            ));
        }
        let sites = model.sites().iter().zip(self.discovery(s)).map(|(site, pi)| Site::new(site.quality, pi)).collect();
        Model::new(sites, model.lambda(), model.dance())
    }

    /// Checks that every `s` in `[s_min, s_max]` gives a valid discovery (the
    /// family is affine, so the end points suffice).
    ///
    /// # Errors
    ///
    /// The [`ParamError`] of the first invalid end point, with `s` in the message.
    pub fn check(&self, model: &Model, s_min: f64, s_max: f64) -> Result<(), ParamError> {
        for s in [s_min, s_max] {
            self.apply(model, s).map_err(|e| {
                let field = format!("{} at discovery scale s = {s}", e.field);
                e.with_field(field)
            })?;
        }
        Ok(())
    }
}

/// `n` evenly spaced values from `lo` to `hi` inclusive (`[lo]` when `n == 1`).
pub fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    match n {
        0 => vec![],
        1 => vec![lo],
        _ => (0..n).map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64).collect(),
    }
}

/// One point of a phase grid.
#[derive(Debug, Clone, PartialEq)]
pub struct PhasePoint {
    /// Discovery scale `s` of the family.
    pub s: f64,
    /// Interdependence lambda.
    pub lambda: f64,
    /// Discoveries `pi_j(s)`, one per site.
    pub discovery: Vec<f64>,
    /// The mean-field stationary state at this point.
    pub stationary: Stationary,
}

/// Stationary states over every (s, lambda) pair, `s` outer, lambda inner.
///
/// # Errors
///
/// When the family is invalid at some `s`, or some lambda is outside [0, 1].
///
/// # Complexity
///
/// One stationary solve per point.
pub fn grid(model: &Model, family: &Family, s: &[f64], lambdas: &[f64]) -> Result<Vec<PhasePoint>, ParamError> {
    let mut out = Vec::with_capacity(s.len() * lambdas.len());
    for &si in s {
        let base = family.apply(model, si)?;
        for &lambda in lambdas {
            let m = base.with_lambda(lambda)?;
            out.push(PhasePoint { s: si, lambda, discovery: family.discovery(si), stationary: stationary(&m) });
        }
    }
    Ok(out)
}

/// One point of a crossover curve.
#[derive(Debug, Clone, PartialEq)]
pub struct CurvePoint {
    /// Quality `q` (mean dance steps) given to the varied site.
    pub quality: f64,
    /// Discovery scale `s` of the family.
    pub s: f64,
    /// Discoveries `pi_j(s)`, one per site.
    pub discovery: Vec<f64>,
    /// Where the consensus changes sign along lambda at this point.
    pub crossover: Crossover,
}

/// `lambda*` against the discovery scale `s`, for each quality of site `site`
/// (1-based) in `qualities`; quality outer, `s` inner.
///
/// # Errors
///
/// When a quality or the family gives an invalid model.
///
/// # Complexity
///
/// One [`crossover`] (~560 stationary solves) per point.
pub fn crossover_curve(
    model: &Model,
    site: usize,
    qualities: &[f64],
    family: &Family,
    s: &[f64],
) -> Result<Vec<CurvePoint>, ParamError> {
    if site == 0 || site > model.k() {
        return Err(ParamError::new("site", site, format!("a site number in [1, {}]", model.k())));
    }
    let mut out = Vec::with_capacity(qualities.len() * s.len());
    for &q in qualities {
        let mut sites = model.sites().to_vec();
        sites[site - 1].quality = q;
        let with_q = Model::new(sites, model.lambda(), model.dance())?;
        for &si in s {
            let m = family.apply(&with_q, si)?;
            out.push(CurvePoint { quality: q, s: si, discovery: family.discovery(si), crossover: crossover(&m) });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobee_model::Dance;

    fn study() -> Model {
        Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Geometric).unwrap()
    }

    #[test]
    fn grid_points_match_single_solves() {
        let m = study();
        let fam = Family { offset: vec![0.0, 0.0], weights: vec![2.0, 1.0] };
        let pts = grid(&m, &fam, &linspace(0.0, 0.3, 4), &linspace(0.0, 0.9, 10)).unwrap();
        assert_eq!(pts.len(), 40);
        let p = &pts[2 * 10 + 6];
        assert!((p.discovery[0] - 0.4).abs() < 1e-15 && (p.discovery[1] - 0.2).abs() < 1e-15);
        assert!((p.lambda - 0.6).abs() < 1e-15);
        let sites = vec![Site::new(7.0, p.discovery[0]), Site::new(10.0, p.discovery[1])];
        let direct = stationary(&Model::new(sites, p.lambda, Dance::Geometric).unwrap());
        assert_eq!(p.stationary, direct);
    }

    #[test]
    fn invalid_family_range_is_reported() {
        let e = Family::symmetric(2).check(&study(), 0.0, 0.6).unwrap_err();
        assert!(e.field.contains("s = 0.6"), "{e}");
        let e = Family { offset: vec![0.0], weights: vec![1.0] }.check(&study(), 0.0, 0.1).unwrap_err();
        assert!(e.field.starts_with("family"), "{e}");
    }

    #[test]
    fn crossover_rises_as_the_rival_gets_better() {
        let curve = crossover_curve(&study(), 1, &[5.0, 7.0, 9.0], &Family::symmetric(2), &[0.3]).unwrap();
        let l: Vec<f64> = curve.iter().map(|c| c.crossover.lambda_star().unwrap()).collect();
        assert!(l[0] < l[1] && l[1] < l[2], "{l:?}");
    }
}
