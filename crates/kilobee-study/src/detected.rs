//! Section 7: distinct robots an uncommitted robot detects per window, from
//! the emulated runs over N of section 6.

use kilobee_model::stats::Moments;
use kilobee_plot::{Series, Style, lighten, state_colour};

use super::{Drawn, Out, ReproduceError, Rows, Sim, figure, level_colour, shade};

/// What the uncommitted robots of one run detected after the transient.
struct Detected {
    n: u64,
    /// Detections by the number of distinct robots detected.
    counts: Vec<u64>,
    /// Detections counted, and the mean and standard deviation of the robots detected.
    total: u64,
    mean: f64,
    std: f64,
    /// Of the robots detected, the fractions dancing for site 1 and site 2.
    frac: [f64; 2],
    /// The swarm's stationary f_1 and f_2.
    f: [f64; 2],
}

impl Detected {
    fn of(n: u64, sim: &Sim) -> Result<Self, ReproduceError> {
        let found = sim.detections.as_deref().ok_or(ReproduceError::Missing("detections"))?;
        let transient = sim.analysis.transient as u64;
        let mut counts: Vec<u64> = Vec::new();
        let (mut moments, mut heard, mut per_site) = (Moments::default(), 0u64, [0u64; 2]);
        for (_, _, d) in found.iter().filter(|(_, _, d)| d.window >= transient) {
            let k = d.detected as usize;
            if counts.len() <= k {
                counts.resize(k + 1, 0);
            }
            counts[k] += 1;
            moments.push(d.detected as f64);
            heard += u64::from(d.detected);
            per_site[0] += u64::from(d.per_site[0]);
            per_site[1] += u64::from(d.per_site[1]);
        }
        let heard = (heard as f64).max(1.0);
        let fm = &sim.analysis.stationary.mean;
        Ok(Detected {
            n,
            counts,
            total: moments.count,
            mean: moments.mean,
            std: moments.std(),
            frac: [per_site[0] as f64 / heard, per_site[1] as f64 / heard],
            f: [fm[1], fm[2]],
        })
    }

    /// `(detected, count, probability)` for each number of robots detected.
    fn distribution(&self) -> impl Iterator<Item = (usize, u64, f64)> + '_ {
        self.counts.iter().enumerate().map(|(d, &c)| (d, c, c as f64 / self.total.max(1) as f64))
    }
}

/// Section 7 from the emulated runs over N at lambda = 0.6.
pub(crate) fn detections(out: &mut Out, runs: &[(u64, Sim)]) -> Result<(), ReproduceError> {
    let detected: Vec<Detected> = runs.iter().map(|(n, sim)| Detected::of(*n, sim)).collect::<Result<_, _>>()?;
    let (dist, summary) = detected_rows(&detected);
    let s7 = runs.first().map(|(_, sim)| &sim.scenario);
    let (big_r, lambda) = s7.map_or((f64::NAN, f64::NAN), |s| {
        (s.arena().radius(), s.model().expect("the study's scenarios have a model").lambda())
    });
    out.csv("7_detected_distribution", &format!("distinct robots detected per window by uncommitted robots (after the transient), emulated robots at R = {big_r} cm, lambda = {lambda}"), &dist)?;
    out.csv("7_detected_vs_n", "per N: detections counted, mean and standard deviation of distinct robots detected, the fraction of them dancing for each site, and the stationary f_j of the swarm", &summary)?;
    out.figures(&detected_figures(&detected, big_r, lambda))
}

/// The distributions of robots detected, and the summary per N.
fn detected_rows(detected: &[Detected]) -> (Rows, Rows) {
    let mut dist = Rows::new(&["n", "detected", "count", "p"]);
    let mut summary =
        Rows::new(&["n", "count", "mean", "std", "site_1_fraction", "site_2_fraction", "f_1_mean", "f_2_mean"]);
    for d in detected {
        summary.push(vec![
            d.n.into(),
            d.total.into(),
            d.mean.into(),
            d.std.into(),
            d.frac[0].into(),
            d.frac[1].into(),
            d.f[0].into(),
            d.f[1].into(),
        ]);
        for (k, c, p) in d.distribution() {
            dist.push(vec![d.n.into(), k.into(), c.into(), p.into()]);
        }
    }
    (dist, summary)
}

/// The distributions, their mean against N, and the fractions per site against N.
fn detected_figures(detected: &[Detected], big_r: f64, lambda: f64) -> Vec<Drawn> {
    let len = detected.len();
    let distributions = detected
        .iter()
        .enumerate()
        .map(|(i, d)| {
            let pts = d.distribution().map(|(k, _, p)| (k as f64, p, 0.0)).collect();
            Series::new(format!("N = {}", d.n), lighten(level_colour("kilobots"), shade(len - 1 - i, len)), pts)
        })
        .collect();
    let mean = detected.iter().map(|d| (d.n as f64, d.mean, d.std)).collect();
    let mut fractions = Vec::new();
    for j in 0..2 {
        let frac = detected.iter().map(|d| (d.n as f64, d.frac[j], 0.0)).collect();
        fractions.push(Series::new(format!("detected dancing for site {}", j + 1), state_colour(j + 1), frac));
        let f = detected.iter().map(|d| (d.n as f64, d.f[j], 0.0)).collect();
        fractions
            .push(Series::new(format!("f_{} of the swarm", j + 1), state_colour(j + 1), f).with_style(Style::Dashed));
    }
    let x_label = format!("robots N (R = {big_r} cm)");
    vec![
        Drawn::new(
            "7_detected_distribution",
            format!(
                "distribution of the distinct robots an uncommitted robot detects in one window, N = {} in R = {big_r} cm (darker: larger N), lambda = {lambda}",
                super::list(&detected.iter().map(|d| d.n).collect::<Vec<_>>())
            ),
            figure("Robots detected per window", "distinct robots detected", "probability", distributions),
        ),
        Drawn::new(
            "7_detected_vs_n",
            "mean distinct robots detected per window against N (bars one standard deviation)",
            figure(
                "Robots detected against N",
                &x_label,
                "distinct robots detected per window",
                vec![Series::new("emulated robots", level_colour("kilobots"), mean)],
            ),
        ),
        Drawn::new(
            "7_detected_fraction_vs_n",
            "fraction of the robots detected that danced for site 1 (green) and site 2 (blue) against N, with the swarm's stationary f_j (dashed)",
            figure("Detected fraction per site", &x_label, "fraction", fractions),
        ),
    ]
}
