//! Finding LED blobs in a frame.
//!
//! 1. **Background.** The frame is cut into 32x32 blocks; each block's
//!    background is the 25th percentile of its brightness (`max(r, g, b)`),
//!    which ignores LEDs covering up to three quarters of a block and follows
//!    uneven light across the frame.
//! 2. **Lighting.** A dark room (median background below 50) shows LEDs as
//!    glowing blobs: a pixel belongs to one when it is `contrast` brighter
//!    than its block's background. With the lights on, LEDs are small
//!    saturated spots on dark robots over a bright floor, and brightness
//!    tells nothing: a pixel belongs to one when its chroma
//!    (`max - min` of r, g, b) is at least `chroma`.
//! 3. **Blobs.** 8-connected pixels form components. A component that holds
//!    several LEDs (touching robots whose glows merge) is split at its peaks:
//!    pixels are taken brightest first (3x3 mean), and one becomes a new peak
//!    when it is at least `separation` LED sizes from every peak and the
//!    brightness along the line to the nearest peak dips below `split` times
//!    its own and, in the dark, by at least `peak` (so a faint reflection
//!    on a glow's flank is not a second LED). Each pixel then joins its
//!    nearest peak.
//! 4. **Filters.** A blob counts when its area lies within
//!    `[min_area, max_area]` LED discs and, in the dark, its peak is `peak`
//!    above the brightest background of the 3x3 blocks around it: JPEG speckle, faint reflections of LEDs on the
//!    floor and small specular highlights fall out here.

use image::RgbImage;
use serde::{Deserialize, Serialize};

use crate::colour::ColourSum;
use crate::roi::Roi;

/// The light the frame was filmed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Lighting {
    /// Dark when the median background is below 50 of 255, lit otherwise.
    #[default]
    Auto,
    /// A dark room: LEDs are bright blobs.
    Dark,
    /// Lights on: LEDs are saturated spots.
    Lit,
}

impl Lighting {
    /// The name in config files and outputs: `auto`, `dark` or `lit`.
    pub fn name(self) -> &'static str {
        match self {
            Lighting::Auto => "auto",
            Lighting::Dark => "dark",
            Lighting::Lit => "lit",
        }
    }
}

/// How blobs are found. Sizes are in pixels or in LED discs (`led_size`
/// across), so one setting serves any resolution once `led_size` is right.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectParams {
    /// Diameter of one LED's blob, pixels. Default 10 (the study's footage:
    /// 8-12 px). Larger values merge close LEDs; smaller ones split glows.
    pub led_size: f64,
    /// A dark-room pixel belongs to a blob this far above the background
    /// (0-255). Default 18; lower finds dimmer LEDs and more noise.
    pub contrast: f64,
    /// A dark-room blob counts when its peak is this far above the
    /// background. Default 30: the study's LEDs peak at 85-255 over about 8,
    /// kilocounter's sample frames hold dim ones at 48-66.
    pub peak: f64,
    /// A lit-room pixel belongs to a blob at this chroma (0-255). Default 60.
    pub chroma: f64,
    /// Smallest blob, in LED discs. Default 0.2.
    pub min_area: f64,
    /// Largest blob, in LED discs. Default 16: larger bright regions
    /// (a lamp, a window) are not LEDs.
    pub max_area: f64,
    /// Least distance between two peaks, in LED sizes. Default 1.2 (LEDs of
    /// touching robots are about 2.2 LED sizes apart).
    pub separation: f64,
    /// A second peak counts when the brightness between it and a brighter
    /// one dips below this fraction of its own. Default 0.85.
    pub split: f64,
    /// Dark, lit or decided per frame. Default auto.
    pub lighting: Lighting,
}

impl Default for DetectParams {
    fn default() -> Self {
        DetectParams {
            led_size: 10.0,
            contrast: 18.0,
            peak: 30.0,
            chroma: 60.0,
            min_area: 0.2,
            max_area: 16.0,
            separation: 1.2,
            split: 0.85,
            lighting: Lighting::Auto,
        }
    }
}

impl DetectParams {
    /// Checks every field against its range: `led_size` [1, 200], `contrast`
    /// [1, 254], `peak` [`contrast`, 255], `chroma` [1, 255], `min_area`
    /// [0, 100], `max_area` above `min_area`, `separation` [0, 10], `split` [0, 1].
    ///
    /// # Errors
    ///
    /// The first field outside its range, with the range.
    pub fn validate(&self) -> Result<(), String> {
        let p = self;
        let check = |name: &str, v: f64, ok: bool, range: &str| {
            if ok { Ok(()) } else { Err(format!("detect.{name} = {v}: allowed {range}")) }
        };
        check(
            "led_size",
            p.led_size,
            p.led_size.is_finite() && (1.0..=200.0).contains(&p.led_size),
            "[1, 200] pixels",
        )?;
        check("contrast", p.contrast, (1.0..=254.0).contains(&p.contrast), "[1, 254]")?;
        check(
            "peak",
            p.peak,
            (p.contrast..=255.0).contains(&p.peak),
            &format!("[detect.contrast = {}, 255]", p.contrast),
        )?;
        check("chroma", p.chroma, (1.0..=255.0).contains(&p.chroma), "[1, 255]")?;
        check("min_area", p.min_area, (0.0..=100.0).contains(&p.min_area), "[0, 100] LED discs")?;
        check(
            "max_area",
            p.max_area,
            p.max_area.is_finite() && p.max_area > p.min_area,
            &format!("(detect.min_area = {}, inf) LED discs", p.min_area),
        )?;
        check("separation", p.separation, (0.0..=10.0).contains(&p.separation), "[0, 10] LED sizes")?;
        check("split", p.split, (0.0..=1.0).contains(&p.split), "[0, 1]")?;
        Ok(())
    }

    fn disc(&self) -> f64 {
        std::f64::consts::FRAC_PI_4 * self.led_size * self.led_size
    }
}

/// One LED found in a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    /// Brightness-weighted centre's x, pixels from the left edge (pixel
    /// centres at `i + 0.5`).
    pub x: f64,
    /// Brightness-weighted centre's y, pixels from the top edge.
    pub y: f64,
    /// Number of pixels in the blob.
    pub area: u32,
    /// Brightest `max(r, g, b)`.
    pub peak: u8,
    /// Colour over the blob's pixels.
    pub colour: ColourSum,
}

/// The blobs of a frame and what the detector decided about it.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    /// The LED blobs that passed the filters.
    pub blobs: Vec<Blob>,
    /// Dark or lit (never auto).
    pub lighting: Lighting,
    /// Median block background inside the region.
    pub background: f64,
    /// Bright blobs left out for being larger than `max_area` LED discs:
    /// many of them mean `led_size` is too small for the footage.
    pub too_large: u32,
}

const BLOCK: u32 = 32;

/// A detector: its parameters and reusable buffers (one per thread).
#[derive(Debug, Clone, Default)]
pub struct Detector {
    /// How it finds blobs (checked by [`DetectParams::validate`] beforehand).
    pub params: DetectParams,
    mask: Vec<u8>,
    stack: Vec<u32>,
    comp: Vec<u32>,
    background: Vec<u8>,
}

#[inline]
fn value(px: &[u8], i: usize) -> u8 {
    px[3 * i].max(px[3 * i + 1]).max(px[3 * i + 2])
}

impl Detector {
    /// A detector with `params` and empty buffers (they grow with the first frame).
    pub fn new(params: DetectParams) -> Self {
        Detector { params, ..Default::default() }
    }

    /// The LEDs in `img` within `roi`.
    ///
    /// # Complexity
    ///
    /// Two passes over the region's pixels, plus O(P log P) for the P pixels
    /// of the blobs.
    pub fn detect(&mut self, img: &RgbImage, roi: &Roi) -> Found {
        let (w, h) = img.dimensions();
        let px = img.as_raw();
        let p = self.params;
        let (bw, bh) = (w.div_ceil(BLOCK), h.div_ceil(BLOCK));
        self.block_backgrounds(img);
        let background = self.median_background(roi, w, h);
        let lighting = match p.lighting {
            Lighting::Auto if background >= 50.0 => Lighting::Lit,
            Lighting::Auto => Lighting::Dark,
            l => l,
        };

        // Candidate pixels.
        let mut candidates = std::mem::take(&mut self.comp);
        self.mark_candidates(img, roi, lighting, &mut candidates);

        // Components, split at their peaks.
        let (min_area, max_area) = (p.min_area * p.disc(), p.max_area * p.disc());
        let mut blobs = Vec::new();
        let mut too_large = 0u32;
        let mut comp = Vec::new();
        for &start in &candidates {
            if self.mask[start as usize] == 0 {
                continue;
            }
            self.component(start, w, h, &mut comp);
            if (comp.len() as f64) < min_area {
                continue;
            }
            for blob in split(&comp, px, w, h, &p, if lighting == Lighting::Dark { p.peak } else { 0.0 }) {
                // The brightest background of the 3x3 blocks around: at the
                // arena's edge a block half in the dark room reads too low.
                let (bx, by) = ((blob.x as u32 / BLOCK).min(bw - 1), (blob.y as u32 / BLOCK).min(bh - 1));
                let mut bg = 0u8;
                for yy in by.saturating_sub(1)..=(by + 1).min(bh - 1) {
                    for xx in bx.saturating_sub(1)..=(bx + 1).min(bw - 1) {
                        bg = bg.max(self.background[(yy * bw + xx) as usize]);
                    }
                }
                let bright = lighting == Lighting::Lit || blob.peak as f64 >= bg as f64 + p.peak;
                let area = blob.area as f64;
                if bright && area >= min_area && area <= max_area {
                    blobs.push(blob);
                } else if bright && area > max_area {
                    too_large += 1;
                }
            }
        }
        self.comp = candidates;
        Found { blobs, lighting, background, too_large }
    }

    /// Marks the pixels that may belong to an LED in the mask and lists
    /// them in `candidates`: `contrast` above the block's background in the
    /// dark, `chroma` with the lights on.
    fn mark_candidates(&mut self, img: &RgbImage, roi: &Roi, lighting: Lighting, candidates: &mut Vec<u32>) {
        let (w, h) = img.dimensions();
        let px = img.as_raw();
        let p = self.params;
        let bw = w.div_ceil(BLOCK);
        self.mask.clear();
        self.mask.resize((w * h) as usize, 0);
        candidates.clear();
        let chroma = p.chroma.ceil() as u8;
        let mut threshold = vec![0u16; bw as usize];
        for y in 0..h {
            let (x0, x1) = roi.row_span(y, w);
            let row = (y * w) as usize;
            match lighting {
                Lighting::Dark => {
                    let by = (y / BLOCK) as usize;
                    for (bx, t) in threshold.iter_mut().enumerate() {
                        *t = self.background[by * bw as usize + bx] as u16 + p.contrast.ceil() as u16;
                    }
                    for x in x0..x1 {
                        let i = row + x as usize;
                        if value(px, i) as u16 >= threshold[(x / BLOCK) as usize] {
                            self.mask[i] = 1;
                            candidates.push(i as u32);
                        }
                    }
                }
                _ => {
                    for x in x0..x1 {
                        let i = row + x as usize;
                        let (r, g, b) = (px[3 * i], px[3 * i + 1], px[3 * i + 2]);
                        if r.max(g).max(b) - r.min(g).min(b) >= chroma {
                            self.mask[i] = 1;
                            candidates.push(i as u32);
                        }
                    }
                }
            }
        }
    }

    /// Flood fill from `start` over the mask (clearing it), into `comp`.
    fn component(&mut self, start: u32, w: u32, h: u32, comp: &mut Vec<u32>) {
        comp.clear();
        self.stack.clear();
        self.stack.push(start);
        self.mask[start as usize] = 0;
        while let Some(i) = self.stack.pop() {
            comp.push(i);
            let (x, y) = (i % w, i / w);
            for dy in -1i32..=1 {
                let yy = y as i32 + dy;
                if yy < 0 || yy >= h as i32 {
                    continue;
                }
                for dx in -1i32..=1 {
                    let xx = x as i32 + dx;
                    if xx < 0 || xx >= w as i32 {
                        continue;
                    }
                    let j = (yy as u32 * w + xx as u32) as usize;
                    if self.mask[j] != 0 {
                        self.mask[j] = 0;
                        self.stack.push(j as u32);
                    }
                }
            }
        }
    }

    /// Each block's 25th-percentile brightness, from every other pixel of
    /// every other row.
    fn block_backgrounds(&mut self, img: &RgbImage) {
        let (w, h) = img.dimensions();
        let px = img.as_raw();
        let (bw, bh) = (w.div_ceil(BLOCK), h.div_ceil(BLOCK));
        self.background.clear();
        self.background.resize((bw * bh) as usize, 0);
        let mut hist = vec![[0u16; 64]; bw as usize];
        for by in 0..bh {
            hist.iter_mut().for_each(|hh| *hh = [0; 64]);
            for y in (by * BLOCK..((by + 1) * BLOCK).min(h)).step_by(2) {
                let row = (y * w) as usize;
                for x in (0..w).step_by(2) {
                    hist[(x / BLOCK) as usize][(value(px, row + x as usize) >> 2) as usize] += 1;
                }
            }
            for (bx, hh) in hist.iter().enumerate() {
                let n: u32 = hh.iter().map(|&c| c as u32).sum();
                let (mut acc, mut level) = (0u32, 0usize);
                for (k, &c) in hh.iter().enumerate() {
                    acc += c as u32;
                    if 4 * acc >= n {
                        level = k;
                        break;
                    }
                }
                self.background[(by * bw) as usize + bx] = (4 * level + 2).min(255) as u8;
            }
        }
    }

    /// The median block background over the blocks whose centre is in `roi`.
    fn median_background(&self, roi: &Roi, w: u32, h: u32) -> f64 {
        let bw = w.div_ceil(BLOCK);
        let mut v: Vec<u8> = self
            .background
            .iter()
            .enumerate()
            .filter(|&(i, _)| {
                let (bx, by) = (i as u32 % bw, i as u32 / bw);
                let (cx, cy) = ((bx * BLOCK + BLOCK / 2).min(w - 1), (by * BLOCK + BLOCK / 2).min(h - 1));
                let (x0, x1) = roi.row_span(cy, w);
                (x0..x1).contains(&cx)
            })
            .map(|(_, &b)| b)
            .collect();
        if v.is_empty() {
            v = self.background.clone();
        }
        v.sort_unstable();
        v[v.len() / 2] as f64
    }
}

/// Mean brightness of the 3x3 neighbourhood of pixel `(x, y)` (clamped at the edges).
#[inline]
fn smooth(px: &[u8], w: u32, h: u32, x: u32, y: u32) -> f64 {
    let mut s = 0u32;
    let mut n = 0u32;
    for yy in y.saturating_sub(1)..=(y + 1).min(h - 1) {
        for xx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
            s += value(px, (yy * w + xx) as usize) as u32;
            n += 1;
        }
    }
    s as f64 / n as f64
}

/// Splits one component at its peaks into blobs.
fn split(comp: &[u32], px: &[u8], w: u32, h: u32, p: &DetectParams, prominence: f64) -> Vec<Blob> {
    let level: Vec<f64> = comp.iter().map(|&i| smooth(px, w, h, i % w, i / w)).collect();
    let mut order: Vec<usize> = (0..comp.len()).collect();
    // Brightest first; ties by pixel index, so the result is deterministic.
    order.sort_by(|&a, &b| level[b].total_cmp(&level[a]).then(comp[a].cmp(&comp[b])));
    let sep2 = (p.separation * p.led_size).powi(2);
    let xy = |i: u32| ((i % w) as f64, (i / w) as f64);
    let mut peaks: Vec<(f64, f64)> = Vec::new();
    for &k in &order {
        let (x, y) = xy(comp[k]);
        let Some((qx, qy, d2)) = peaks
            .iter()
            .map(|&(qx, qy)| (qx, qy, (qx - x).powi(2) + (qy - y).powi(2)))
            .min_by(|a, b| a.2.total_cmp(&b.2))
        else {
            peaks.push((x, y));
            continue;
        };
        if d2 < sep2 {
            continue;
        }
        // The dimmest point strictly between this pixel and the nearest peak.
        let steps = d2.sqrt().ceil() as usize;
        let dip = (1..steps)
            .map(|s| {
                let t = s as f64 / steps as f64;
                smooth(px, w, h, (x + t * (qx - x)).round() as u32, (y + t * (qy - y)).round() as u32)
            })
            .fold(f64::INFINITY, f64::min);
        if dip < p.split * level[k] && level[k] - dip >= prominence {
            peaks.push((x, y));
        }
    }
    let mut acc = vec![(0.0f64, 0.0f64, 0.0f64, 0u32, 0u8, ColourSum::default()); peaks.len()];
    for &i in comp {
        let (x, y) = xy(i);
        let nearest = if peaks.len() == 1 {
            0
        } else {
            (0..peaks.len())
                .min_by(|&a, &b| {
                    let da = (peaks[a].0 - x).powi(2) + (peaks[a].1 - y).powi(2);
                    let db = (peaks[b].0 - x).powi(2) + (peaks[b].1 - y).powi(2);
                    da.total_cmp(&db)
                })
                .unwrap_or(0)
        };
        let a = &mut acc[nearest];
        let v = value(px, i as usize);
        let wgt = v as f64;
        a.0 += wgt * (x + 0.5);
        a.1 += wgt * (y + 0.5);
        a.2 += wgt;
        a.3 += 1;
        a.4 = a.4.max(v);
        a.5.add([px[3 * i as usize], px[3 * i as usize + 1], px[3 * i as usize + 2]]);
    }
    acc.into_iter()
        .filter(|a| a.3 > 0 && a.2 > 0.0)
        .map(|(sx, sy, sw, area, peak, colour)| Blob { x: sx / sw, y: sy / sw, area, peak, colour })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    /// A dark frame with Gaussian LED blobs of the given colour at the given centres.
    fn frame(w: u32, h: u32, leds: &[(f64, f64, [f64; 3])], sigma: f64) -> RgbImage {
        let mut img = RgbImage::from_pixel(w, h, Rgb([8, 8, 8]));
        for (x, y, p) in img.enumerate_pixels_mut() {
            let mut c = [8.0f64; 3];
            for &(lx, ly, col) in leds {
                let d2 = (x as f64 + 0.5 - lx).powi(2) + (y as f64 + 0.5 - ly).powi(2);
                let g = (-d2 / (2.0 * sigma * sigma)).exp();
                for ch in 0..3 {
                    // Overexposed core: the other channels bloom near the centre.
                    c[ch] += 400.0 * g * col[ch] + 300.0 * (g - 0.6).max(0.0);
                }
            }
            *p = Rgb(c.map(|v| v.min(255.0) as u8));
        }
        img
    }

    #[test]
    fn separates_touching_leds() {
        // Two LEDs 22 px apart (touching robots in the study's footage), sigma 2.5 px.
        let img = frame(120, 80, &[(40.0, 40.0, [1.0, 0.1, 0.1]), (62.0, 40.0, [0.1, 0.3, 1.0])], 2.5);
        let found = Detector::new(DetectParams::default()).detect(&img, &Roi::Full);
        assert_eq!(found.lighting, Lighting::Dark);
        assert_eq!(found.blobs.len(), 2, "{:?}", found.blobs);
        let mut xs: Vec<f64> = found.blobs.iter().map(|b| b.x).collect();
        xs.sort_by(f64::total_cmp);
        assert!((xs[0] - 40.0).abs() < 1.0 && (xs[1] - 62.0).abs() < 1.0, "{xs:?}");
    }

    #[test]
    fn merged_glows_split_at_the_dip() {
        // Wide glows (sigma 4 px) 14 px apart merge into one component above
        // the contrast threshold; the dip between the peaks splits them.
        let img = frame(100, 60, &[(40.0, 30.0, [1.0, 0.1, 0.1]), (54.0, 30.0, [1.0, 0.1, 0.1])], 4.0);
        let mut d = Detector::new(DetectParams::default());
        let found = d.detect(&img, &Roi::Full);
        assert_eq!(found.blobs.len(), 2, "{:?}", found.blobs);
        // One glow is one blob, however overexposed its core.
        let one = frame(100, 60, &[(50.0, 30.0, [0.2, 1.0, 0.2])], 4.0);
        assert_eq!(d.detect(&one, &Roi::Full).blobs.len(), 1);
    }

    #[test]
    fn faint_and_tiny_spots_are_not_leds() {
        let mut img = frame(100, 60, &[(30.0, 30.0, [1.0, 0.1, 0.1])], 2.5);
        // A faint reflection (peak about 25 over the floor) and a 2-pixel speck.
        for (x, y, p) in img.enumerate_pixels_mut() {
            let d2 = (x as f64 - 70.0).powi(2) + (y as f64 - 30.0).powi(2);
            p.0[0] = p.0[0].saturating_add((25.0 * (-d2 / 18.0).exp()) as u8);
        }
        img.put_pixel(50, 10, Rgb([255, 255, 255]));
        img.put_pixel(51, 10, Rgb([255, 255, 255]));
        let found = Detector::new(DetectParams::default()).detect(&img, &Roi::Full);
        assert_eq!(found.blobs.len(), 1, "{:?}", found.blobs);
        assert!((found.blobs[0].x - 30.0).abs() < 0.5);
    }

    #[test]
    fn roi_leaves_out_what_is_outside() {
        let img = frame(100, 60, &[(20.0, 30.0, [1.0, 0.1, 0.1]), (80.0, 30.0, [1.0, 0.1, 0.1])], 2.5);
        let roi = Roi::Circle { cx: 25.0, cy: 30.0, r: 20.0 };
        assert_eq!(Detector::new(DetectParams::default()).detect(&img, &roi).blobs.len(), 1);
    }

    #[test]
    fn lit_scenes_use_chroma() {
        // White floor, dark robot discs, small saturated LED spots, one specular highlight.
        let mut img = RgbImage::from_pixel(120, 80, Rgb([215, 215, 210]));
        for (x, y, p) in img.enumerate_pixels_mut() {
            for (cx, col) in [(30.0, [255u8, 20, 20]), (75.0, [20, 230, 60])] {
                let d2 = (x as f64 - cx).powi(2) + (y as f64 - 40.0).powi(2);
                if d2 < 15.0f64.powi(2) {
                    *p = Rgb([35, 35, 35]);
                }
                if d2 < 3.5f64.powi(2) {
                    *p = Rgb(col);
                }
            }
        }
        for d in 0..4 {
            img.put_pixel(20 + d % 2, 30 + d / 2, Rgb([250, 250, 250]));
        }
        let found = Detector::new(DetectParams::default()).detect(&img, &Roi::Full);
        assert_eq!(found.lighting, Lighting::Lit);
        assert_eq!(found.blobs.len(), 2, "{:?}", found.blobs);
    }

    #[test]
    fn validation_names_the_field() {
        let p = DetectParams { led_size: 0.5, ..Default::default() };
        assert_eq!(p.validate().unwrap_err(), "detect.led_size = 0.5: allowed [1, 200] pixels");
        let p = DetectParams { peak: 10.0, ..Default::default() };
        assert_eq!(p.validate().unwrap_err(), "detect.peak = 10: allowed [detect.contrast = 18, 255]");
        assert!(DetectParams::default().validate().is_ok());
    }
}
