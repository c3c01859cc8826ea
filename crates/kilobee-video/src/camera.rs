//! A camera over an arena: how frames of robots are drawn, stored (PNG or
//! JPEG) and read back, the same way for the batch renderer and the study.

use image::RgbImage;

use crate::frames;
use crate::options::{OptionsError, check};
use crate::render::{RenderParams, Robot, Scene, render};

/// The arena a camera films, cm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arena {
    /// Arena radius, cm (> 0).
    pub radius: f64,
    /// Robot diameter, cm (> 0).
    pub bot_diameter: f64,
}

/// The frames of one arena: what they show, how they are stored, and the
/// seed of their noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    arena: Arena,
    params: RenderParams,
    quality: u8,
    seed: u64,
}

impl Camera {
    /// A camera writing JPEG of `quality` (1-100), or PNG for 0, with the
    /// noise of stream `seed`.
    ///
    /// # Errors
    ///
    /// The first field out of range, in this order: those of
    /// [`RenderParams::validate`], `quality`, the arena's `radius` and
    /// `bot_diameter`.
    pub fn new(arena: Arena, params: RenderParams, quality: u8, seed: u64) -> Result<Self, OptionsError> {
        params.validate()?;
        check("quality", quality, quality <= 100, "[0, 100] (0 = PNG)")?;
        let length = |v: f64| v.is_finite() && v > 0.0;
        check("radius", arena.radius, length(arena.radius), "a length > 0 cm")?;
        check("bot_diameter", arena.bot_diameter, length(arena.bot_diameter), "a length > 0 cm")?;
        Ok(Camera { arena, params, quality, seed })
    }

    /// How its frames are drawn: size, scale and noise.
    pub fn params(&self) -> &RenderParams {
        &self.params
    }

    /// The file extension of its frames: `png` or `jpg`.
    pub fn ext(&self) -> &'static str {
        if self.quality == 0 { "png" } else { "jpg" }
    }

    /// `robots` in this camera's arena.
    pub fn scene<'a>(&self, robots: &'a [Robot]) -> Scene<'a> {
        Scene { arena_radius: self.arena.radius, bot_diameter: self.arena.bot_diameter, robots }
    }

    /// Frame number `frame` of `robots`, as stored: PNG or JPEG bytes.
    ///
    /// # Errors
    ///
    /// The encoder's error (it fails only on an invalid image).
    ///
    /// # Complexity
    ///
    /// That of [`render`], plus the encoding: O(pixels).
    pub fn encode(&self, robots: &[Robot], frame: u64) -> Result<Vec<u8>, image::ImageError> {
        let img = render(&self.scene(robots), &self.params, self.seed, frame);
        if self.quality == 0 { frames::png(&img) } else { frames::jpeg(&img, self.quality) }
    }

    /// Frame number `frame` as a counter reads it back from its file (with
    /// JPEG's losses).
    ///
    /// # Errors
    ///
    /// The encoder's or decoder's error.
    pub fn film(&self, robots: &[Robot], frame: u64) -> Result<RgbImage, image::ImageError> {
        frames::decode(&self.encode(robots, frame)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour::Class;

    const ARENA: Arena = Arena { radius: 20.0, bot_diameter: 3.3 };

    #[test]
    fn bad_fields_are_named_in_order() {
        let p = RenderParams { width: 320, height: 240, ..Default::default() };
        let e = Camera::new(ARENA, p, 101, 0).unwrap_err();
        assert_eq!(e.to_string(), "quality = 101: allowed [0, 100] (0 = PNG)");
        assert_eq!(e.field, "quality");
        // The render parameters come first.
        let e = Camera::new(ARENA, RenderParams { led_size: 0.5, ..p }, 101, 0).unwrap_err();
        assert_eq!(e.as_flag(), "--led-size = 0.5: allowed [1, 200] pixels");
        let e = Camera::new(Arena { radius: 0.0, ..ARENA }, p, 75, 0).unwrap_err();
        assert_eq!(e.to_string(), "radius = 0: allowed a length > 0 cm");
        let e = Camera::new(Arena { bot_diameter: f64::NAN, ..ARENA }, p, 75, 0).unwrap_err();
        assert_eq!(e.field, "bot_diameter");
    }

    #[test]
    fn png_keeps_the_rendered_pixels_and_jpeg_loses_some() {
        let robots = [Robot { id: 0, x: 0.0, y: 0.0, heading: 0.0, led: Class::Green.led() }];
        let p = RenderParams { width: 160, height: 120, ..Default::default() };
        let png = Camera::new(ARENA, p, 0, 3).unwrap();
        assert_eq!(png.ext(), "png");
        let drawn = render(&png.scene(&robots), &p, 3, 1);
        assert_eq!(png.film(&robots, 1).unwrap(), drawn);
        let jpeg = Camera::new(ARENA, p, 75, 3).unwrap();
        assert_eq!(jpeg.ext(), "jpg");
        assert_ne!(jpeg.film(&robots, 1).unwrap(), drawn);
    }
}
