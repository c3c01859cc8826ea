//! The LED scale of footage: one LED's blob diameter, estimated from the
//! frames when neither the command line nor the config gives it.
//!
//! A closer camera or a softer focus makes every LED larger than the
//! default `led_size` expects, and blobs over `max_area` LED discs are left
//! out as lamps, so a whole run can be rejected. The estimate:
//!
//! 1. Blobs are found at a generous provisional scale (40 px, so a large
//!    glow is not split at its flat core; no upper area limit, a floor of
//!    4 px), and their diameters `sqrt(4 A / pi)` kept for blobs that are
//!    isolated (no other blob within three diameters: touching robots'
//!    glows may have merged).
//! 2. The median diameter, times the ratio of `led_size` to the blob's
//!    diameter in the light judged (thresholded glows in the dark, chroma
//!    spots with the lights on), is a first scale; blobs are found again at
//!    it and the median taken once more.
//! 3. The result is rounded to half a pixel and clamped to `[1, 200]`. With
//!    fewer than [`MIN_BLOBS`] isolated blobs it is not trusted: the
//!    default is kept, with a note.
//!
//! Deterministic: the same frames give the same scale.
//!
//! ```
//! use kilobee_video::colour::Class;
//! use kilobee_video::detect::DetectParams;
//! use kilobee_video::render::{RenderParams, Robot, Scene, render};
//! use kilobee_video::roi::Roi;
//! use kilobee_video::scale::{ScaleSource, estimate};
//!
//! // Twelve robots 10 cm apart, filmed with LEDs of 30 px.
//! let robots: Vec<Robot> = (0..12)
//!     .map(|i| {
//!         let (x, y) = (-15.0 + 10.0 * (i % 4) as f64, -10.0 + 10.0 * (i / 4) as f64);
//!         Robot { id: i, x, y, heading: 0.0, led: Class::Green.led() }
//!     })
//!     .collect();
//! let scene = Scene { arena_radius: 20.0, bot_diameter: 3.3, robots: &robots };
//! let frame = render(&scene, &RenderParams { width: 960, height: 540, led_size: 30.0, ..Default::default() }, 7, 0);
//! let scale = estimate(&[frame], &Roi::Full, &DetectParams::default());
//! assert_eq!(scale.source, ScaleSource::Estimated);
//! assert!((scale.led_size - 30.0).abs() <= 6.0, "{scale:?}");
//! ```

use image::RgbImage;
use serde::Serialize;

use crate::detect::{Blob, DetectParams, Detector, Lighting};
use crate::roi::Roi;

/// Frames the estimate looks at, from the first.
pub const ESTIMATE_FRAMES: usize = 8;

/// Isolated blobs below which the estimate is not trusted.
pub const MIN_BLOBS: usize = 8;

/// The provisional scale of the first pass, pixels: large enough that no
/// glow is split, small enough that LEDs of neighbouring robots at the
/// default scale are not merged.
const PROVISIONAL: f64 = 40.0;

/// `led_size` over the median isolated blob's diameter, in the dark: a glow
/// crosses the contrast threshold somewhat outside its nominal size (1.2
/// times it for the renderer's glows of 10-40 px).
const DARK_RATIO: f64 = 0.85;

/// The same with the lights on, where the blob is the saturated spot, about
/// 0.7 of the glow's size.
const LIT_RATIO: f64 = 1.4;

/// Where the `led_size` counted with came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ScaleSource {
    /// `--led-size` on the command line.
    Given,
    /// The config file's `[detect] led_size`.
    Config,
    /// Estimated from the frames.
    Estimated,
    /// The default: too few blobs to estimate from.
    Default,
}

/// Blob diameters seen, pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Diameters {
    /// 10th percentile.
    pub p10: f64,
    /// Median.
    pub median: f64,
    /// 90th percentile.
    pub p90: f64,
}

impl Diameters {
    /// The percentiles of `d` (sorted here), `None` when empty.
    pub fn of(d: &mut [f64]) -> Option<Self> {
        if d.is_empty() {
            return None;
        }
        d.sort_by(f64::total_cmp);
        let at = |q: f64| d[((d.len() - 1) as f64 * q).round() as usize];
        Some(Diameters { p10: at(0.1), median: at(0.5), p90: at(0.9) })
    }
}

/// The LED scale counted with, and what it rests on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LedScale {
    /// One LED's blob diameter, pixels.
    pub led_size: f64,
    /// Where it came from.
    pub source: ScaleSource,
    /// Frames looked at (0 when given).
    pub frames: usize,
    /// Isolated blobs the estimate rests on (0 when given).
    pub blobs: usize,
    /// Their diameters at the final scale, when there were any.
    pub diameters: Option<Diameters>,
    /// Why the estimate was not used, when it was not.
    pub note: Option<String>,
}

impl LedScale {
    /// A scale given by the user (`Given` or `Config`): nothing estimated.
    pub fn given(led_size: f64, source: ScaleSource) -> Self {
        LedScale { led_size, source, frames: 0, blobs: 0, diameters: None, note: None }
    }
}

/// The diameters of the isolated blobs of `frames` found with `params`
/// (every area allowed above 4 px), and the light most frames were judged in.
fn isolated_diameters(frames: &[RgbImage], roi: &Roi, params: &DetectParams) -> (Vec<f64>, Lighting) {
    let disc = std::f64::consts::FRAC_PI_4 * params.led_size * params.led_size;
    let p = DetectParams { min_area: (4.0 / disc).min(params.min_area), max_area: f64::MAX, ..*params };
    let mut detector = Detector::new(p);
    let (mut out, mut lit) = (Vec::new(), 0usize);
    for frame in frames {
        let found = detector.detect(frame, roi);
        lit += usize::from(found.lighting == Lighting::Lit);
        let d: Vec<f64> = found.blobs.iter().map(diameter).collect();
        for (i, b) in found.blobs.iter().enumerate() {
            let isolated = found
                .blobs
                .iter()
                .enumerate()
                .all(|(j, o)| j == i || (o.x - b.x).hypot(o.y - b.y) > 3.0 * d[i].max(d[j]));
            if isolated {
                out.push(d[i]);
            }
        }
    }
    (out, if 2 * lit > frames.len() { Lighting::Lit } else { Lighting::Dark })
}

fn diameter(b: &Blob) -> f64 {
    (4.0 * b.area as f64 / std::f64::consts::PI).sqrt()
}

/// One LED's blob diameter in `frames` (the first few of a run), with the
/// other settings of `params`; `params.led_size` is the fallback.
///
/// # Complexity
///
/// Two detections per frame ([`Detector::detect`]), plus O(B^2) per frame
/// for the B blobs' isolation.
pub fn estimate(frames: &[RgbImage], roi: &Roi, params: &DetectParams) -> LedScale {
    let fallback = |blobs: usize, diameters| LedScale {
        led_size: params.led_size,
        source: ScaleSource::Default,
        frames: frames.len(),
        blobs,
        diameters,
        note: Some(format!(
            "{blobs} isolated blobs in {} frame(s), fewer than {MIN_BLOBS}: led_size kept at {}",
            frames.len(),
            params.led_size
        )),
    };
    let scaled = |median: f64, lighting| {
        let ratio = if lighting == Lighting::Lit { LIT_RATIO } else { DARK_RATIO };
        ((2.0 * median * ratio).round() / 2.0).clamp(1.0, 200.0)
    };
    let (mut d, lighting) = isolated_diameters(frames, roi, &DetectParams { led_size: PROVISIONAL, ..*params });
    if d.len() < MIN_BLOBS {
        let n = d.len();
        return fallback(n, Diameters::of(&mut d));
    }
    let first = scaled(Diameters::of(&mut d).map_or(params.led_size, |s| s.median), lighting);
    let (mut d, lighting) = isolated_diameters(frames, roi, &DetectParams { led_size: first, ..*params });
    let n = d.len();
    let stats = match Diameters::of(&mut d) {
        Some(s) if n >= MIN_BLOBS => s,
        other => return fallback(n, other),
    };
    LedScale {
        led_size: scaled(stats.median, lighting),
        source: ScaleSource::Estimated,
        frames: frames.len(),
        blobs: n,
        diameters: Some(stats),
        note: None,
    }
}
