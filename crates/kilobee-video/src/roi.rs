//! The region of interest: the arena circle, or the whole frame.

use std::fmt;
use std::str::FromStr;

use image::RgbImage;
use serde::Serialize;

/// Where blobs are looked for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Roi {
    /// Every pixel.
    Full,
    /// The disc of centre `(cx, cy)` and radius `r`, pixels.
    Circle {
        /// Centre's column, pixels from the left edge (pixel centres at `i + 0.5`).
        cx: f64,
        /// Centre's row, pixels from the top edge.
        cy: f64,
        /// Radius, pixels.
        r: f64,
    },
}

impl Roi {
    /// The half-open pixel columns `[x0, x1)` of row `y` inside the region.
    #[inline]
    pub fn row_span(&self, y: u32, width: u32) -> (u32, u32) {
        match *self {
            Roi::Full => (0, width),
            Roi::Circle { cx, cy, r } => {
                let dy = y as f64 + 0.5 - cy;
                let h2 = r * r - dy * dy;
                if h2 <= 0.0 {
                    return (0, 0);
                }
                let h = h2.sqrt();
                let x0 = (cx - h - 0.5).ceil().max(0.0) as u32;
                let x1 = ((cx + h - 0.5).floor() + 1.0).clamp(0.0, width as f64) as u32;
                (x0.min(x1), x1)
            }
        }
    }

    /// Finds the arena in a frame: the largest bright region after Otsu's
    /// threshold on an 8x downsampled copy, taken as a circle when it is
    /// round (its bounding box nearly square and the region filling most of
    /// the inscribed disc) and covers at least 5% of the frame. Otherwise
    /// (a dark room where the floor does not show) the whole frame.
    ///
    /// # Complexity
    ///
    /// O(pixels), one pass over the frame.
    pub fn detect(img: &RgbImage) -> Roi {
        const S: u32 = 8;
        let (w, h) = ((img.width() / S).max(1), (img.height() / S).max(1));
        if img.width() < 4 * S || img.height() < 4 * S {
            return Roi::Full;
        }
        let mut small = vec![0u8; (w * h) as usize];
        let mut hist = [0u64; 256];
        for by in 0..h {
            for bx in 0..w {
                let mut s = 0u32;
                for y in by * S..(by + 1) * S {
                    for x in bx * S..(bx + 1) * S {
                        let p = img.get_pixel(x, y).0;
                        s += p[0].max(p[1]).max(p[2]) as u32;
                    }
                }
                let v = (s / (S * S)) as u8;
                small[(by * w + bx) as usize] = v;
                hist[v as usize] += 1;
            }
        }
        let t = otsu(&hist);
        // Largest 4-connected component above t.
        let mut seen = vec![false; small.len()];
        let mut best: Option<(usize, [u32; 4])> = None;
        let mut stack = Vec::new();
        for start in 0..small.len() {
            if seen[start] || small[start] <= t {
                continue;
            }
            seen[start] = true;
            stack.push(start);
            let (mut n, mut bb) = (0usize, [u32::MAX, u32::MAX, 0, 0]);
            while let Some(i) = stack.pop() {
                n += 1;
                let (x, y) = (i as u32 % w, i as u32 / w);
                bb = [bb[0].min(x), bb[1].min(y), bb[2].max(x), bb[3].max(y)];
                let mut visit = |j: usize| {
                    if !seen[j] && small[j] > t {
                        seen[j] = true;
                        stack.push(j);
                    }
                };
                if x > 0 {
                    visit(i - 1);
                }
                if x + 1 < w {
                    visit(i + 1);
                }
                if y > 0 {
                    visit(i - w as usize);
                }
                if y + 1 < h {
                    visit(i + w as usize);
                }
            }
            if best.is_none_or(|(m, _)| n > m) {
                best = Some((n, bb));
            }
        }
        let Some((n, [x0, y0, x1, y1])) = best else { return Roi::Full };
        let (bw, bh) = ((x1 - x0 + 1) as f64, (y1 - y0 + 1) as f64);
        let r = 0.25 * (bw + bh);
        let round = (bw / bh - 1.0).abs() < 0.15 && n as f64 > 0.6 * std::f64::consts::PI * r * r;
        let large = n as f64 >= 0.05 * (w * h) as f64;
        // A region touching the frame's edge is the room, not the arena.
        let inside = x0 > 0 && y0 > 0 && x1 + 1 < w && y1 + 1 < h;
        if round && large && inside {
            let s = S as f64;
            Roi::Circle { cx: s * (x0 as f64 + 0.5 * bw), cy: s * (y0 as f64 + 0.5 * bh), r: s * r }
        } else {
            Roi::Full
        }
    }
}

/// Otsu's threshold: the grey level that best separates two classes.
fn otsu(hist: &[u64; 256]) -> u8 {
    let total: u64 = hist.iter().sum();
    let sum: f64 = hist.iter().enumerate().map(|(i, &c)| i as f64 * c as f64).sum();
    let (mut w0, mut s0, mut best, mut t) = (0.0, 0.0, -1.0, 0u8);
    for (i, &c) in hist.iter().enumerate() {
        w0 += c as f64;
        s0 += i as f64 * c as f64;
        let w1 = total as f64 - w0;
        if w0 == 0.0 || w1 == 0.0 {
            continue;
        }
        let d = s0 / w0 - (sum - s0) / w1;
        let between = w0 * w1 * d * d;
        if between > best {
            best = between;
            t = i as u8;
        }
    }
    t
}

impl fmt::Display for Roi {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Roi::Full => f.write_str("full"),
            Roi::Circle { cx, cy, r } => write!(f, "{cx:.1},{cy:.1},{r:.1}"),
        }
    }
}

/// How the region is chosen on the command line: `auto`, `full` or `CX,CY,R`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RoiChoice {
    /// `auto`: the arena found in the first frame ([`Roi::detect`]).
    Auto,
    /// `full` or `CX,CY,R`: this region for every frame.
    Fixed(Roi),
}

impl FromStr for RoiChoice {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(RoiChoice::Auto),
            "full" => Ok(RoiChoice::Fixed(Roi::Full)),
            _ => {
                let v: Vec<f64> = s
                    .split(',')
                    .map(|x| x.trim().parse::<f64>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| format!("`{s}`: allowed auto, full or CX,CY,R (the arena circle in pixels)"))?;
                match v[..] {
                    [cx, cy, r] if cx.is_finite() && cy.is_finite() && r.is_finite() && r > 0.0 => {
                        Ok(RoiChoice::Fixed(Roi::Circle { cx, cy, r }))
                    }
                    _ => Err(format!("`{s}`: allowed auto, full or CX,CY,R with R > 0 (pixels)")),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn row_span_matches_pixel_centres() {
        let roi = Roi::Circle { cx: 50.0, cy: 40.0, r: 20.0 };
        for y in 0..100 {
            let (x0, x1) = roi.row_span(y, 100);
            for x in 0..100u32 {
                let (dx, dy) = (x as f64 + 0.5 - 50.0, y as f64 + 0.5 - 40.0);
                let inside = dx * dx + dy * dy < 400.0;
                assert_eq!(inside, (x0..x1).contains(&x), "({x}, {y})");
            }
        }
        assert_eq!(Roi::Full.row_span(3, 17), (0, 17));
    }

    #[test]
    fn finds_a_lit_arena() {
        // A bright disc (r = 300) with dark robots on it, in a grey room.
        let mut img = RgbImage::from_pixel(1280, 720, image::Rgb([40, 40, 40]));
        for (x, y, p) in img.enumerate_pixels_mut() {
            let (dx, dy) = (x as f64 - 600.0, y as f64 - 350.0);
            if dx * dx + dy * dy < 300.0 * 300.0 {
                *p = image::Rgb([210, 205, 200]);
                if (x / 40 + y / 40) % 5 == 0 && (x % 40) < 20 && (y % 40) < 20 {
                    *p = image::Rgb([30, 30, 30]);
                }
            }
        }
        let Roi::Circle { cx, cy, r } = Roi::detect(&img) else { panic!("no circle") };
        // Within one block (8 px).
        assert!((cx - 600.0).abs() <= 8.0 && (cy - 350.0).abs() <= 8.0 && (r - 300.0).abs() <= 8.0, "{cx} {cy} {r}");
        // A dark frame with a few bright spots: the whole frame.
        let mut dark = RgbImage::from_pixel(640, 360, image::Rgb([6, 6, 6]));
        for i in 0..10 {
            for d in 0..25 {
                dark.put_pixel(50 + 50 * i + d % 5, 100 + d / 5, image::Rgb([255, 0, 0]));
            }
        }
        assert_eq!(Roi::detect(&dark), Roi::Full);
    }

    #[test]
    fn parses_choices() {
        assert_eq!("auto".parse::<RoiChoice>(), Ok(RoiChoice::Auto));
        assert_eq!("full".parse::<RoiChoice>(), Ok(RoiChoice::Fixed(Roi::Full)));
        assert_eq!(
            "960, 540, 500".parse::<RoiChoice>(),
            Ok(RoiChoice::Fixed(Roi::Circle { cx: 960.0, cy: 540.0, r: 500.0 }))
        );
        assert!("1,2".parse::<RoiChoice>().unwrap_err().contains("CX,CY,R"));
        assert!("1,2,-3".parse::<RoiChoice>().unwrap_err().contains("R > 0"));
    }
}
