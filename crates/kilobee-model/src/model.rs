use serde::{Deserialize, Serialize};

use crate::ParamError;

/// Most sites a model may have (site ids fit in a byte, with 0 = uncommitted).
pub const MAX_SITES: usize = 255;

/// Largest quality allowed with [`Dance::Fixed`]: engines keep one counter per
/// remaining dance step, so a dance of a million steps is the practical limit.
pub const MAX_FIXED_QUALITY: f64 = 1_000_000.0;

/// How long a dance lasts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Dance {
    /// List et al.: a dance for site j lasts exactly `q_j` steps (a whole number).
    Fixed,
    /// Galla: every step a dancer for site j stops with probability `1 / q_j`
    /// (`q_j >= 1`), so the mean duration is `q_j`.
    Geometric,
}

impl Dance {
    /// The variant's name in scenario files and outputs: `"fixed"` or
    /// `"geometric"` (the serde spelling).
    pub fn name(self) -> &'static str {
        match self {
            Dance::Fixed => "fixed",
            Dance::Geometric => "geometric",
        }
    }
}

/// A candidate nest site.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    /// Quality `q`: the (mean) dance duration in steps.
    pub quality: f64,
    /// Self-discovery probability `pi` per step for an uncommitted agent.
    pub discovery: f64,
}

impl Site {
    /// A site of quality `quality` (mean dance steps) and self-discovery
    /// probability `discovery` per step; unchecked until [`Model::new`].
    pub fn new(quality: f64, discovery: f64) -> Self {
        Site { quality, discovery }
    }
}

/// The validated decision rule: sites, interdependence lambda and dance variant.
///
/// An uncommitted agent commits to site j with probability
/// `p_j = (1 - lambda) * pi_j + lambda * f_j`, where `f_j` is the fraction of
/// agents dancing for j in its information set.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    sites: Vec<Site>,
    lambda: f64,
    dance: Dance,
}

impl Model {
    /// Validates and builds a model.
    ///
    /// # Errors
    ///
    /// A [`ParamError`] naming the first invalid field: between 1 and
    /// [`MAX_SITES`] sites; each discovery in [0, 1] and their sum <= 1; lambda
    /// in [0, 1]; quality > 0, and a whole number in [1, [`MAX_FIXED_QUALITY`]]
    /// for [`Dance::Fixed`] or >= 1 for [`Dance::Geometric`].
    pub fn new(sites: Vec<Site>, lambda: f64, dance: Dance) -> Result<Self, ParamError> {
        if sites.is_empty() || sites.len() > MAX_SITES {
            return Err(ParamError::new(
                "model.sites",
                format!("{} sites", sites.len()),
                format!("between 1 and {MAX_SITES} sites"),
            ));
        }
        for (i, site) in sites.iter().enumerate() {
            let field = |name: &str| format!("model.sites.{i}.{name}");
            let q = site.quality;
            if !(q.is_finite() && q > 0.0) {
                return Err(ParamError::new(field("quality"), q, "a finite number > 0"));
            }
            match dance {
                Dance::Fixed if !((1.0..=MAX_FIXED_QUALITY).contains(&q) && q.fract() == 0.0) => {
                    return Err(ParamError::new(
                        field("quality"),
                        q,
                        format!("a whole number in [1, {MAX_FIXED_QUALITY}] with dance = \"fixed\""),
                    ));
                }
                Dance::Geometric if q < 1.0 => {
                    return Err(ParamError::new(
                        field("quality"),
                        q,
                        "a number >= 1 with dance = \"geometric\" (the stop probability is 1/quality)",
                    ));
                }
                _ => {}
            }
            let pi = site.discovery;
            if !(0.0..=1.0).contains(&pi) {
                return Err(ParamError::new(field("discovery"), pi, "[0, 1]"));
            }
        }
        let total: f64 = sites.iter().map(|s| s.discovery).sum();
        // A tolerance of a few ulps lets 0.1 + 0.2 + 0.7 through.
        if total > 1.0 + 4.0 * f64::EPSILON {
            return Err(ParamError::new(
                "model.sites.*.discovery",
                format!("sum {total}"),
                "a sum of discovery probabilities <= 1",
            ));
        }
        if !(0.0..=1.0).contains(&lambda) {
            return Err(ParamError::new("model.lambda", lambda, "[0, 1]"));
        }
        Ok(Model { sites, lambda, dance })
    }

    /// The candidate sites; site j (1-based) is `sites()[j - 1]`.
    pub fn sites(&self) -> &[Site] {
        &self.sites
    }

    /// Number of sites `k`.
    pub fn k(&self) -> usize {
        self.sites.len()
    }

    /// Interdependence `lambda` in [0, 1]: the weight of recruitment by
    /// dancers against self-discovery.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// How long a dance lasts (fixed or geometric).
    pub fn dance(&self) -> Dance {
        self.dance
    }

    /// The same model with another lambda.
    ///
    /// # Errors
    ///
    /// When `lambda` is outside [0, 1].
    pub fn with_lambda(&self, lambda: f64) -> Result<Self, ParamError> {
        Model::new(self.sites.clone(), lambda, self.dance)
    }

    /// Quality of site `j` (1-based, as in the model's notation).
    pub fn quality(&self, j: usize) -> f64 {
        self.sites[j - 1].quality
    }

    /// Stop rate `r_j = 1 / q_j` of site `j` (1-based).
    pub fn stop_rate(&self, j: usize) -> f64 {
        1.0 / self.sites[j - 1].quality
    }

    /// The best site `b` (1-based): highest quality, the first one on ties.
    pub fn best_site(&self) -> usize {
        let mut best = 0;
        for (i, s) in self.sites.iter().enumerate() {
            if s.quality > self.sites[best].quality {
                best = i;
            }
        }
        best + 1
    }

    /// Commitment probabilities `p_j = (1 - lambda) pi_j + lambda f_j` for an
    /// uncommitted agent that sees dancing fractions `dancing = [f_1, .., f_k]`.
    ///
    /// # Panics
    ///
    /// When `dancing` or `out` does not have `k` entries.
    pub fn commit_probabilities(&self, dancing: &[f64], out: &mut [f64]) {
        assert_eq!(dancing.len(), self.k());
        assert_eq!(out.len(), self.k());
        let spont = 1.0 - self.lambda;
        for ((p, site), f) in out.iter_mut().zip(&self.sites).zip(dancing) {
            *p = spont * site.discovery + self.lambda * f;
        }
    }

    /// Stationary fractions of isolated agents (no neighbours, `f_j = 0` always):
    /// `f_0 = 1 / (1 + (1 - lambda) sum_m pi_m q_m)`, `f_j = (1 - lambda) pi_j q_j f_0`.
    /// Returns `[f_0, f_1, .., f_k]`.
    pub fn isolated_stationary(&self) -> Vec<f64> {
        let spont = 1.0 - self.lambda;
        let denom = 1.0 + spont * self.sites.iter().map(|s| s.discovery * s.quality).sum::<f64>();
        let f0 = 1.0 / denom;
        std::iter::once(f0).chain(self.sites.iter().map(|s| spont * s.discovery * s.quality * f0)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two(q1: f64, q2: f64, dance: Dance) -> Result<Model, ParamError> {
        Model::new(vec![Site::new(q1, 0.3), Site::new(q2, 0.3)], 0.5, dance)
    }

    #[test]
    fn study_model_is_valid() {
        let m = two(7.0, 10.0, Dance::Fixed).unwrap();
        assert_eq!(m.k(), 2);
        assert_eq!(m.best_site(), 2);
        assert_eq!(m.stop_rate(2), 0.1);
    }

    #[test]
    fn errors_name_field_value_and_range() {
        let e = two(7.5, 10.0, Dance::Fixed).unwrap_err();
        assert_eq!(e.field, "model.sites.0.quality");
        assert_eq!(e.value, "7.5");
        assert!(e.to_string().contains("whole number"), "{e}");

        let e = two(7.0, 0.5, Dance::Geometric).unwrap_err();
        assert_eq!(e.field, "model.sites.1.quality");

        let e = two(7.0, -1.0, Dance::Geometric).unwrap_err();
        assert!(e.allowed.contains("> 0"));

        let e = Model::new(vec![Site::new(7.0, 0.6), Site::new(10.0, 0.6)], 0.5, Dance::Fixed).unwrap_err();
        assert_eq!(e.field, "model.sites.*.discovery");

        let e = Model::new(vec![Site::new(7.0, 1.5)], 0.5, Dance::Fixed).unwrap_err();
        assert_eq!(e.field, "model.sites.0.discovery");

        let e = Model::new(vec![Site::new(7.0, 0.1)], 1.01, Dance::Fixed).unwrap_err();
        assert_eq!(e.to_string(), "model.lambda = 1.01: allowed [0, 1]");

        let e = Model::new(vec![Site::new(7.0, 0.1)], f64::NAN, Dance::Fixed).unwrap_err();
        assert_eq!(e.field, "model.lambda");

        assert!(Model::new(vec![], 0.5, Dance::Fixed).is_err());
        assert!(Model::new(vec![Site::new(2.0, 0.0); 256], 0.5, Dance::Fixed).is_err());
        assert!(Model::new(vec![Site::new(2.0, 0.0); 255], 0.5, Dance::Fixed).is_ok());
    }

    #[test]
    fn discovery_sum_tolerates_rounding() {
        let sites = vec![Site::new(2.0, 0.1), Site::new(2.0, 0.2), Site::new(2.0, 0.7)];
        assert!(Model::new(sites, 0.0, Dance::Fixed).is_ok());
    }

    #[test]
    fn isolated_closed_form() {
        let m = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Geometric).unwrap();
        let f = m.isolated_stationary();
        let f0 = 1.0 / (1.0 + 0.4 * (0.3 * 7.0 + 0.3 * 10.0));
        assert!((f[0] - f0).abs() < 1e-15);
        assert!((f.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    }
}
