//! Overlays for checking a count by eye: each LED circled in its class
//! colour with its class written beside it, the region of interest dashed,
//! and the frame's counts across the top.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use image::RgbImage;

use crate::count::FrameCount;
use crate::roi::Roi;

/// Draws `count` on a copy of `img`. `title` goes top left with the counts.
pub fn overlay(img: &RgbImage, count: &FrameCount, roi: &Roi, led_size: f64, title: &str) -> RgbImage {
    let mut out = img.clone();
    let size = (img.height() as f32 / 60.0).max(12.0);
    if let Roi::Circle { cx, cy, r } = *roi {
        let steps = (r * 0.5).max(32.0) as usize;
        for k in 0..steps {
            if k % 2 == 0 {
                let t0 = k as f64 / steps as f64 * std::f64::consts::TAU;
                for s in 0..8 {
                    let t = t0 + s as f64 / 8.0 * std::f64::consts::TAU / steps as f64;
                    dot(&mut out, cx + r * t.cos(), cy + r * t.sin(), [200, 200, 0]);
                }
            }
        }
    }
    for led in &count.leds {
        let colour = led.class.rgb();
        let radius = ((led.blob.area as f64 / std::f64::consts::PI).sqrt() + 4.0).max(0.6 * led_size);
        ring(&mut out, led.blob.x, led.blob.y, radius, colour);
        text(
            &mut out,
            (led.blob.x + radius + 2.0) as f32,
            (led.blob.y - 0.5 * radius) as f32,
            0.6 * size,
            colour,
            led.class.name(),
        );
    }
    let [r, g, b, w] = count.counts;
    let head = format!("{title}  red {r}  green {g}  blue {b}  white {w}  total {}", count.total());
    text(&mut out, 10.0, 8.0, size, [255, 255, 255], &head);
    out
}

fn dot(img: &mut RgbImage, x: f64, y: f64, c: [u8; 3]) {
    let (xi, yi) = (x.floor() as i64, y.floor() as i64);
    if xi >= 0 && yi >= 0 && (xi as u32) < img.width() && (yi as u32) < img.height() {
        img.put_pixel(xi as u32, yi as u32, image::Rgb(c));
    }
}

/// A 2-pixel ring.
fn ring(img: &mut RgbImage, x: f64, y: f64, r: f64, c: [u8; 3]) {
    let steps = (8.0 * r).max(16.0) as usize;
    for k in 0..steps {
        let t = k as f64 / steps as f64 * std::f64::consts::TAU;
        for dr in [0.0, 1.0] {
            dot(img, x + (r + dr) * t.cos(), y + (r + dr) * t.sin(), c);
        }
    }
}

/// Text in the bundled font, top-left corner at `(x, y)`, blended over the image.
fn text(img: &mut RgbImage, x: f32, y: f32, size: f32, c: [u8; 3], s: &str) {
    let Ok(font) = FontRef::try_from_slice(kilobee_font::FONT) else { return };
    let scale = PxScale::from(size);
    let scaled = font.as_scaled(scale);
    let mut caret = x;
    for ch in s.chars() {
        let id = font.glyph_id(ch);
        let glyph = id.with_scale_and_position(scale, point(caret, y + scaled.ascent()));
        caret += scaled.h_advance(id);
        let Some(outline) = font.outline_glyph(glyph) else { continue };
        let bounds = outline.px_bounds();
        outline.draw(|gx, gy, cov| {
            let (px, py) = (bounds.min.x as i64 + gx as i64, bounds.min.y as i64 + gy as i64);
            if px < 0 || py < 0 || px as u32 >= img.width() || py as u32 >= img.height() {
                return;
            }
            let p = img.get_pixel_mut(px as u32, py as u32);
            for (v, &ck) in p.0.iter_mut().zip(&c) {
                *v = (*v as f32 * (1.0 - cov) + ck as f32 * cov).round() as u8;
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour::{Class, ColourSum};
    use crate::count::Led;
    use crate::detect::{Blob, Lighting};

    #[test]
    fn circles_each_led_in_its_colour() {
        let img = RgbImage::from_pixel(200, 120, image::Rgb([0, 0, 0]));
        let blob = Blob { x: 100.0, y: 60.0, area: 50, peak: 255, colour: ColourSum::default() };
        let count = FrameCount {
            leds: vec![Led { blob, class: Class::Green }],
            counts: [0, 1, 0, 0],
            lighting: Lighting::Dark,
            too_large: 0,
            unreadable: None,
        };
        let out = overlay(&img, &count, &Roi::Full, 10.0, "frame 0");
        let r = (50.0f64 / std::f64::consts::PI).sqrt() + 4.0;
        // A pixel on the ring is the class colour; the centre is untouched.
        assert_eq!(out.get_pixel((100.0 + r) as u32, 60).0, Class::Green.rgb());
        assert_eq!(out.get_pixel(100, 60).0, [0, 0, 0]);
        // The header is written (white pixels in the top band).
        assert!((0..200).any(|x| (0..30).any(|y| out.get_pixel(x, y).0.iter().all(|&c| c > 200))));
    }
}
