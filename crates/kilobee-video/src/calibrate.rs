//! Proposing colour thresholds from the blobs of a few frames.
//!
//! White blobs are separated first, at the widest gap in saturation below
//! 0.5 (kept as it was when there is no gap of 0.1 or more). The coloured
//! blobs' hues are then clustered by k-means on the circle, started at red
//! (0), green (120) and blue (240); the proposed boundaries lie halfway
//! between neighbouring cluster centres.

use std::fmt;

use crate::colour::{Class, Thresholds};
use crate::count::Led;
use crate::scale::{LedScale, ScaleSource};

/// One colour's blobs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cluster {
    /// The colour these blobs were assigned to.
    pub class: Class,
    /// Number of blobs in the cluster.
    pub blobs: usize,
    /// Circular mean of the blobs' hues, degrees in `[0, 360)`.
    pub hue: f64,
    /// Circular standard deviation of the blobs' hues, degrees.
    pub hue_sd: f64,
    /// Mean of the blobs' saturations, `[0, 1]` ([`ColourSum::saturation`](crate::colour::ColourSum::saturation)).
    pub saturation: f64,
    /// Mean of `max(r, g, b)` over the blobs' pixels, 0-255.
    pub value: f64,
}

/// What a calibration found and proposes.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// Red, green, blue, white (those with blobs).
    pub clusters: Vec<Cluster>,
    /// The thresholds to use: `current` with every boundary the blobs could
    /// place moved.
    pub proposed: Thresholds,
    /// Why a default was kept, if one was.
    pub notes: Vec<String>,
    /// The LED scale proposed from the blobs' sizes
    /// ([`crate::scale::estimate`]), when the caller estimated one; set it
    /// with [`Calibration::with_led_size`].
    pub led_size: Option<LedScale>,
}

impl Calibration {
    /// The calibration with `scale` proposed as `[detect] led_size`.
    pub fn with_led_size(self, scale: LedScale) -> Self {
        Calibration { led_size: Some(scale), ..self }
    }
}

fn circ_dist(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// Circular mean and standard deviation (degrees) of hues.
fn circ_stats(h: &[f64]) -> (f64, f64) {
    let (s, c) = h.iter().fold((0.0, 0.0), |(s, c), x| (s + x.to_radians().sin(), c + x.to_radians().cos()));
    let n = h.len().max(1) as f64;
    let r = (s * s + c * c).sqrt() / n;
    let mean = s.atan2(c).to_degrees().rem_euclid(360.0);
    (mean, (-2.0 * r.max(1e-12).ln()).sqrt().to_degrees())
}

/// Clusters the LEDs of some frames and proposes thresholds, starting from `current`.
///
/// # Complexity
///
/// O(blobs) per k-means round, 50 rounds at most.
pub fn calibrate(leds: &[Led], current: &Thresholds) -> Calibration {
    let mut notes = Vec::new();
    let mut proposed = *current;
    let mut sats: Vec<f64> = leds.iter().map(|l| l.blob.colour.saturation()).collect();
    sats.sort_by(f64::total_cmp);
    let gap = sats
        .windows(2)
        .filter(|w| w[0] < 0.5)
        .map(|w| (w[1] - w[0], 0.5 * (w[0] + w[1])))
        .max_by(|a, b| a.0.total_cmp(&b.0));
    match gap {
        Some((g, mid)) if g >= 0.1 => proposed.white_saturation = mid,
        _ => notes.push(format!("no gap in saturation: white_saturation kept at {}", current.white_saturation)),
    }
    let (white, coloured): (Vec<&Led>, Vec<&Led>) =
        leds.iter().partition(|l| l.blob.colour.saturation() < proposed.white_saturation);
    let hues: Vec<f64> = coloured.iter().map(|l| l.blob.colour.hue()).collect();
    let mut centres = [0.0, 120.0, 240.0];
    let mut assign = vec![0usize; hues.len()];
    for _ in 0..50 {
        for (a, &h) in assign.iter_mut().zip(&hues) {
            *a = (0..3).min_by(|&i, &j| circ_dist(h, centres[i]).total_cmp(&circ_dist(h, centres[j]))).unwrap_or(0);
        }
        let mut next = centres;
        for (k, c) in next.iter_mut().enumerate() {
            let members: Vec<f64> = hues.iter().zip(&assign).filter(|&(_, &a)| a == k).map(|(&h, _)| h).collect();
            if !members.is_empty() {
                *c = circ_stats(&members).0;
            }
        }
        if next == centres {
            break;
        }
        centres = next;
    }
    let mut clusters = Vec::new();
    let mut present = [false; 3];
    for (k, class) in [Class::Red, Class::Green, Class::Blue].into_iter().enumerate() {
        let members: Vec<&Led> = coloured.iter().zip(&assign).filter(|&(_, &a)| a == k).map(|(l, _)| *l).collect();
        if members.is_empty() {
            continue;
        }
        present[k] = true;
        clusters.push(summarise(class, &members));
    }
    if !white.is_empty() {
        clusters.push(summarise(Class::White, &white));
    }
    // Boundaries halfway between neighbouring centres, where both colours were seen.
    let mid = |a: f64, b: f64| (a + 0.5 * (b - a).rem_euclid(360.0)).rem_euclid(360.0);
    let (r, g, b) = (centres[0], centres[1], centres[2]);
    let mut candidate = proposed;
    if present[0] && present[1] {
        candidate.red_green = mid(r, g);
    }
    if present[1] && present[2] {
        candidate.green_blue = mid(g, b);
    }
    if present[2] && present[0] {
        candidate.blue_red = mid(b, r);
    }
    if candidate.blue_red == 0.0 {
        candidate.blue_red = 360.0;
    }
    match candidate.validate() {
        Ok(()) => proposed = candidate,
        Err(e) => notes.push(format!("hue clusters out of order ({e}): hue boundaries kept")),
    }
    for (k, class) in [Class::Red, Class::Green, Class::Blue].into_iter().enumerate() {
        if !present[k] {
            let name = class.name();
            notes.push(format!("no {name} blobs: the boundaries next to {name} kept"));
        }
    }
    Calibration { clusters, proposed, notes, led_size: None }
}

fn summarise(class: Class, members: &[&Led]) -> Cluster {
    let hues: Vec<f64> = members.iter().map(|l| l.blob.colour.hue()).collect();
    let (hue, hue_sd) = circ_stats(&hues);
    let n = members.len() as f64;
    Cluster {
        class,
        blobs: members.len(),
        hue,
        hue_sd,
        saturation: members.iter().map(|l| l.blob.colour.saturation()).sum::<f64>() / n,
        value: members.iter().map(|l| l.blob.colour.value / l.blob.area as f64).sum::<f64>() / n,
    }
}

impl fmt::Display for Calibration {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "cluster  blobs  hue (deg)      saturation  value")?;
        for c in &self.clusters {
            writeln!(
                f,
                "{:<8} {:>5}  {:>5.1} +- {:<5.1}  {:>10.2}  {:>5.0}",
                c.class.name(),
                c.blobs,
                c.hue,
                c.hue_sd,
                c.saturation,
                c.value
            )?;
        }
        if let Some(s) = &self.led_size {
            match &s.diameters {
                Some(d) => writeln!(
                    f,
                    "blob diameters: median {:.1} px, p10-p90 {:.1}-{:.1} px over {} isolated blobs in {} frame(s)",
                    d.median, d.p10, d.p90, s.blobs, s.frames
                )?,
                None => writeln!(f, "blob diameters: no isolated blobs in {} frame(s)", s.frames)?,
            }
        }
        for n in self.notes.iter().chain(self.led_size.iter().filter_map(|s| s.note.as_ref())) {
            writeln!(f, "note: {n}")?;
        }
        let p = &self.proposed;
        writeln!(f, "\n# proposed thresholds (put in a file and pass --config FILE)")?;
        if let Some(s) = &self.led_size {
            let from = match s.source {
                ScaleSource::Estimated => "estimated from the blobs",
                ScaleSource::Default => "the default: too few blobs",
                ScaleSource::Given => "as given by --led-size",
                ScaleSource::Config => "as given by the config",
            };
            writeln!(f, "[detect]\nled_size = {:.1}  # {from}", s.led_size)?;
        }
        writeln!(f, "[colour]")?;
        writeln!(f, "red_green = {:.1}", p.red_green)?;
        writeln!(f, "green_blue = {:.1}", p.green_blue)?;
        writeln!(f, "blue_red = {:.1}", p.blue_red)?;
        write!(f, "white_saturation = {:.2}", p.white_saturation)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour::ColourSum;
    use crate::detect::Blob;

    fn led(rgb: [u8; 3]) -> Led {
        let mut colour = ColourSum::default();
        (0..50).for_each(|_| colour.add(rgb));
        Led { blob: Blob { x: 0.0, y: 0.0, area: 50, peak: 255, colour }, class: Class::Red }
    }

    #[test]
    fn proposes_boundaries_between_clusters() {
        // Red near 10, green near 140 (a cyan-ish green), blue near 250, and whites.
        let mut leds = Vec::new();
        for d in 0..10u8 {
            leds.push(led([250, 40 + d, 20]));
            leds.push(led([20, 230, 120 + d]));
            leds.push(led([60 + d, 40, 250]));
        }
        leds.extend((0..5).map(|_| led([240, 240, 235])));
        let c = calibrate(&leds, &Thresholds::default());
        assert_eq!(c.clusters.iter().map(|c| c.blobs).collect::<Vec<_>>(), vec![10, 10, 10, 5]);
        let (r, g, b) = (c.clusters[0].hue, c.clusters[1].hue, c.clusters[2].hue);
        assert!((c.proposed.red_green - 0.5 * (r + g)).abs() < 1e-9);
        assert!((c.proposed.green_blue - 0.5 * (g + b)).abs() < 1e-9);
        assert!((c.proposed.blue_red - (0.5 * (b + r + 360.0)).rem_euclid(360.0)).abs() < 1e-9);
        assert!(c.proposed.white_saturation > 0.05 && c.proposed.white_saturation < 0.7);
        // Every LED classifies into its own cluster with the proposal.
        for (i, l) in leds.iter().enumerate() {
            let want = if i >= 30 { Class::White } else { [Class::Red, Class::Green, Class::Blue][i % 3] };
            assert_eq!(c.proposed.class_of(&l.blob.colour), want, "{i}");
        }
        assert!(c.to_string().contains("[colour]") && !c.to_string().contains("[detect]"));
        // With a scale, the proposal holds it and reads back as a config.
        let scale = LedScale {
            led_size: 21.5,
            source: ScaleSource::Estimated,
            frames: 4,
            blobs: 120,
            diameters: Some(crate::scale::Diameters { p10: 20.0, median: 25.3, p90: 27.0 }),
            note: None,
        };
        let text = c.with_led_size(scale).to_string();
        assert!(text.contains("median 25.3 px, p10-p90 20.0-27.0 px over 120 isolated blobs in 4 frame(s)"), "{text}");
        let toml = &text[text.find("[detect]").unwrap()..];
        let read = crate::count::Config::from_toml(toml).unwrap();
        assert_eq!(read.detect.led_size, 21.5);
    }

    #[test]
    fn missing_colours_keep_their_boundaries() {
        let leds: Vec<Led> = (0..5).map(|_| led([250, 30, 30])).collect();
        let c = calibrate(&leds, &Thresholds::default());
        assert_eq!(c.proposed, Thresholds::default());
        assert!(c.notes.iter().any(|n| n.contains("no green")));
    }
}
