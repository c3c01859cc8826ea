//! Synthetic top-view camera frames of robots: the ground truth for the
//! counter, and a way to check a camera set-up before an experiment.
//!
//! The arena is drawn to scale with each robot's body and LED. In the dark
//! (the study's footage) an LED is a Gaussian glow whose centre
//! overexposes to white, over a faint floor and fainter bodies, with a faint
//! reflection on the floor beside it. With the lights on, an LED is a small
//! saturated spot on a dark body over a bright floor, and some bodies carry
//! a white specular highlight. Blur is applied analytically (it widens every
//! edge and glow by a Gaussian of `blur` px), then the illumination gradient
//! and sensor noise, and the caller may compress the frame as JPEG.

use image::RgbImage;
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::colour::Class;
use crate::options::{OptionsError, check};

/// One robot in a frame: centre and heading in the arena's frame (cm from
/// its centre, y up, radians), and its LED: the trajectory file's robot.
pub use kilobee_format::trajectory::Robot;

/// What a frame shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scene<'a> {
    /// Arena radius, cm.
    pub arena_radius: f64,
    /// Robot diameter, cm.
    pub bot_diameter: f64,
    /// The robots drawn, in drawing order.
    pub robots: &'a [Robot],
}

impl Scene<'_> {
    /// LEDs per class (red, green, blue, white), as a perfect counter sees them.
    pub fn counts(&self) -> [u32; 4] {
        let mut c = [0u32; 4];
        self.robots.iter().filter_map(|r| Class::of_led(r.led)).for_each(|l| c[l.index()] += 1);
        c
    }
}

/// The camera and the room. Every field documents its default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderParams {
    /// Frame width, pixels, in [16, 16384]. Default 1920 (the study's camera:
    /// 1920 x 1080).
    pub width: u32,
    /// Frame height, pixels, in [16, 16384]. Default 1080.
    pub height: u32,
    /// Pixels per cm. Default (`None`): the arena fills 95% of the height.
    pub scale: Option<f64>,
    /// Diameter of an LED's glow, pixels. Default 10 (the study's footage).
    pub led_size: f64,
    /// Lights on (bright floor, small LED spots) instead of a dark room. Default false.
    pub lights: bool,
    /// Gaussian blur, pixels (standard deviation). Default 0.8.
    pub blur: f64,
    /// Sensor noise, grey levels (standard deviation per channel). Default 2.
    pub noise: f64,
    /// Illumination falling by this fraction from the left edge to the right. Default 0.3.
    pub gradient: f64,
    /// Floor reflections of LEDs (dark) or specular highlights on bodies (lit). Default true.
    pub reflections: bool,
}

impl Default for RenderParams {
    fn default() -> Self {
        RenderParams {
            width: 1920,
            height: 1080,
            scale: None,
            led_size: 10.0,
            lights: false,
            blur: 0.8,
            noise: 2.0,
            gradient: 0.3,
            reflections: true,
        }
    }
}

impl RenderParams {
    /// Checks every field against its range: `width` and `height` [16, 16384],
    /// `scale` (0, 1000], `led_size` [1, 200], `blur` [0, 20], `noise` [0, 50],
    /// `gradient` [0, 0.9].
    ///
    /// # Errors
    ///
    /// The first field out of range, with the range.
    pub fn validate(&self) -> Result<(), OptionsError> {
        let p = self;
        check("width", p.width, (16..=16384).contains(&p.width), "[16, 16384] pixels")?;
        check("height", p.height, (16..=16384).contains(&p.height), "[16, 16384] pixels")?;
        if let Some(s) = p.scale {
            check("scale", s, s.is_finite() && s > 0.0 && s <= 1000.0, "(0, 1000] pixels per cm")?;
        }
        check("led_size", p.led_size, (1.0..=200.0).contains(&p.led_size), "[1, 200] pixels")?;
        check("blur", p.blur, (0.0..=20.0).contains(&p.blur), "[0, 20] pixels")?;
        check("noise", p.noise, (0.0..=50.0).contains(&p.noise), "[0, 50] grey levels")?;
        check("gradient", p.gradient, (0.0..=0.9).contains(&p.gradient), "[0, 0.9]")
    }

    /// Pixels per cm for an arena of `radius` cm.
    pub fn px_per_cm(&self, radius: f64) -> f64 {
        self.scale.unwrap_or(0.95 * self.height as f64 / (2.0 * radius))
    }
}

/// Where robot `r`'s LED is drawn, pixels: a little forward of its centre.
pub fn led_pixel(scene: &Scene, p: &RenderParams, r: &Robot) -> (f64, f64) {
    let s = p.px_per_cm(scene.arena_radius);
    let f = 0.12 * scene.bot_diameter;
    (0.5 * p.width as f64 + (r.x + f * r.heading.cos()) * s, 0.5 * p.height as f64 - (r.y + f * r.heading.sin()) * s)
}

/// Linear light of each LED colour per channel.
fn led_rgb(c: Class) -> [f32; 3] {
    match c {
        Class::Red => [1.0, 0.08, 0.06],
        Class::Green => [0.12, 1.0, 0.3],
        Class::Blue => [0.1, 0.3, 1.0],
        Class::White => [0.85, 0.9, 0.9],
    }
}

/// Peak brightness of robot `id`'s LED: LEDs differ, but each keeps its own
/// from frame to frame. In `[0.2, 1]`, times 2 in the dark (the core clips).
fn led_gain(seed: u64, id: u32) -> f32 {
    let mut rng =
        kilobee_random::stream::rng(seed, kilobee_random::stream::ROBOT + id as u64, kilobee_random::stream::CAMERA);
    0.2 + 0.8 * kilobee_random::uniform(&mut rng) as f32
}

/// A frame of `scene`. Noise comes from stream `(seed, frame, CAMERA)`, so
/// one seed gives the same pixels whatever the order frames are drawn in.
///
/// # Complexity
///
/// O(pixels + robots x (body + glow area)).
pub fn render(scene: &Scene, p: &RenderParams, seed: u64, frame: u64) -> RgbImage {
    let mut canvas = Canvas::new(scene, p);
    canvas.floor(scene.arena_radius, p.lights);
    canvas.bodies(scene, p);
    canvas.leds(scene, p, seed);
    canvas.expose(p, seed, frame)
}

/// Coverage of a disc of radius `r` at distance `d`, its edge blurred over `edge` pixels.
fn cover(d: f64, r: f64, edge: f64) -> f32 {
    (1.0 / (1.0 + (-1.7 * (r - d) / edge).exp())) as f32
}

/// Linear light, 3 channels a pixel, before the camera quantises it.
struct Canvas {
    w: usize,
    h: usize,
    buf: Vec<f32>,
    /// Pixels per cm.
    s: f64,
    /// The arena's centre, pixels.
    ox: f64,
    oy: f64,
    /// Width of a blurred edge, pixels.
    edge: f64,
}

impl Canvas {
    fn new(scene: &Scene, p: &RenderParams) -> Self {
        let (w, h) = (p.width as usize, p.height as usize);
        let s = p.px_per_cm(scene.arena_radius);
        Canvas { w, h, buf: vec![0f32; 3 * w * h], s, ox: 0.5 * w as f64, oy: 0.5 * h as f64, edge: p.blur.max(0.5) }
    }

    fn to_px(&self, x: f64, y: f64) -> (f64, f64) {
        (self.ox + x * self.s, self.oy - y * self.s)
    }

    /// Calls `f` with each pixel within `reach` of `(cx, cy)`: its offset
    /// from there and its channels.
    fn paint(&mut self, cx: f64, cy: f64, reach: f64, f: &mut dyn FnMut(f64, f64, &mut [f32])) {
        let (w, h) = (self.w, self.h);
        let (x0, x1) = ((cx - reach).floor().max(0.0) as usize, ((cx + reach).ceil().max(0.0) as usize).min(w));
        let (y0, y1) = ((cy - reach).floor().max(0.0) as usize, ((cy + reach).ceil().max(0.0) as usize).min(h));
        for y in y0..y1 {
            for x in x0..x1 {
                let i = 3 * (y * w + x);
                f(x as f64 + 0.5 - cx, y as f64 + 0.5 - cy, &mut self.buf[i..i + 3]);
            }
        }
    }

    /// The floor inside the arena's circle, the room outside it.
    fn floor(&mut self, arena_radius: f64, lights: bool) {
        let (floor, room) = if lights {
            ([205.0f32, 203.0, 198.0], [90.0f32, 88.0, 85.0])
        } else {
            ([9.0, 9.0, 10.0], [3.0, 3.0, 3.0])
        };
        let ar = arena_radius * self.s;
        // The edge's blur matters only within a few pixels of the circle.
        let (inner2, outer2) = ((ar - 6.0 * self.edge).max(0.0).powi(2), (ar + 6.0 * self.edge).powi(2));
        for y in 0..self.h {
            for x in 0..self.w {
                let d2 = (x as f64 + 0.5 - self.ox).powi(2) + (y as f64 + 0.5 - self.oy).powi(2);
                let c = if d2 <= inner2 {
                    1.0
                } else if d2 >= outer2 {
                    0.0
                } else {
                    cover(d2.sqrt(), ar, self.edge)
                };
                let i = 3 * (y * self.w + x);
                for k in 0..3 {
                    self.buf[i + k] = room[k] + c * (floor[k] - room[k]);
                }
            }
        }
    }

    /// Robot bodies, and with the lights on the specular highlights of some.
    fn bodies(&mut self, scene: &Scene, p: &RenderParams) {
        let body = if p.lights { [38.0f32, 38.0, 40.0] } else { [16.0, 16.0, 17.0] };
        let br = 0.5 * scene.bot_diameter * self.s;
        for r in scene.robots {
            let (cx, cy) = self.to_px(r.x, r.y);
            let edge = self.edge;
            self.paint(cx, cy, br + 3.0 * edge, &mut |dx, dy, px| {
                let c = cover((dx * dx + dy * dy).sqrt(), br, edge);
                for k in 0..3 {
                    px[k] += c * (body[k] - px[k]);
                }
            });
            if p.lights && p.reflections && r.id % 3 == 0 {
                // A specular highlight up-left on the body's shell.
                let (hx, hy) = (cx - 0.35 * br, cy - 0.35 * br);
                self.paint(hx, hy, 4.0, &mut |dx, dy, px| {
                    let g = (-(dx * dx + dy * dy) / (2.0 * (0.8f64.powi(2) + p.blur * p.blur))).exp() as f32;
                    px.iter_mut().for_each(|v| *v += 170.0 * g);
                });
            }
        }
    }

    /// LEDs, a little forward of the centre: saturated spots with the lights
    /// on, glows (and their faint floor reflections) in the dark.
    fn leds(&mut self, scene: &Scene, p: &RenderParams, seed: u64) {
        for r in scene.robots {
            let Some(class) = Class::of_led(r.led) else { continue };
            let (cx, cy) = self.to_px(
                r.x + 0.12 * scene.bot_diameter * r.heading.cos(),
                r.y + 0.12 * scene.bot_diameter * r.heading.sin(),
            );
            let rgb = led_rgb(class);
            let gain = led_gain(seed, r.id);
            if p.lights {
                let rad = p.led_size / 3.0;
                let edge = self.edge;
                self.paint(cx, cy, rad + 3.0 * edge, &mut |dx, dy, px| {
                    let c = cover((dx * dx + dy * dy).sqrt(), rad, edge) * (0.6 + 0.4 * gain);
                    for k in 0..3 {
                        px[k] += c * (255.0 * rgb[k] - px[k]);
                    }
                });
            } else {
                let sigma2 = (p.led_size / 4.0).powi(2) + p.blur * p.blur;
                let peak = 2.0 * gain;
                self.glow(cx, cy, sigma2, peak, rgb);
                if p.reflections {
                    // About 13 grey levels at most, as the faint reflections in
                    // kilocounter's sample frames (10-15 above the floor).
                    self.glow(cx + 1.3 * p.led_size, cy + 0.8 * p.led_size, 2.0 * sigma2, 0.025 * peak, rgb);
                }
            }
        }
    }

    /// A Gaussian glow of variance `sigma2` and height `peak`, blooming to white above 0.8.
    fn glow(&mut self, cx: f64, cy: f64, sigma2: f64, peak: f32, rgb: [f32; 3]) {
        self.paint(cx, cy, 3.5 * sigma2.sqrt(), &mut |dx, dy, px| {
            let i = peak * (-(dx * dx + dy * dy) / (2.0 * sigma2)).exp() as f32;
            let bloom = 0.6 * (i - 0.8).max(0.0);
            for k in 0..3 {
                px[k] += 255.0 * (i * rgb[k] + bloom);
            }
        });
    }

    /// The camera's image: the illumination gradient (on the room's light,
    /// not the LEDs' own), sensor noise and quantisation.
    fn expose(&self, p: &RenderParams, seed: u64, frame: u64) -> RgbImage {
        let (w, h, buf) = (self.w, self.h, &self.buf);
        let mut rng = kilobee_random::stream::rng(seed, frame, kilobee_random::stream::CAMERA);
        // Irwin-Hall: the sum of four uniform bytes, scaled to unit variance.
        let unit = (p.noise / (4.0f64 * (256.0 * 256.0 - 1.0) / 12.0).sqrt()) as f32;
        let mut img = RgbImage::new(p.width, p.height);
        let out: &mut [u8] = &mut img;
        for y in 0..h {
            for x in 0..w {
                let m = 1.0 - p.gradient as f32 * (x as f32 + 0.5) / w as f32;
                let bits = (rng.next_u64() as u128) << 64 | rng.next_u64() as u128;
                let i = 3 * (y * w + x);
                for k in 0..3 {
                    let q = (bits >> (32 * k)) as u32;
                    let n = ((q & 0xff) + ((q >> 8) & 0xff) + ((q >> 16) & 0xff) + (q >> 24)) as f32 - 510.0;
                    let v = buf[i + k];
                    // The room's light follows the gradient; in the dark the LEDs' own light does not.
                    let lit = if p.lights { v * m } else { v.min(30.0) * m + (v - 30.0).max(0.0) };
                    out[i + k] = (lit + unit * n).round().clamp(0.0, 255.0) as u8;
                }
            }
        }
        img
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robots() -> Vec<Robot> {
        [
            (0.0, 0.0, Some(Class::Red)),
            (3.3, 0.0, Some(Class::Blue)),
            (-10.0, 5.0, None),
            (5.0, -8.0, Some(Class::Green)),
        ]
        .iter()
        .enumerate()
        .map(|(i, &(x, y, led))| Robot {
            id: i as u32,
            x,
            y,
            heading: 0.3 * i as f64,
            led: led.map_or(kilobee_format::Led::Off, Class::led),
        })
        .collect()
    }

    #[test]
    fn leds_glow_in_their_colour_where_the_robots_are() {
        let robots = robots();
        let scene = Scene { arena_radius: 20.0, bot_diameter: 3.3, robots: &robots };
        let p = RenderParams { width: 640, height: 480, noise: 0.0, reflections: false, ..Default::default() };
        let img = render(&scene, &p, 1, 0);
        let s = p.px_per_cm(20.0);
        let at = |x: f64, y: f64| img.get_pixel((320.0 + x * s) as u32, (240.0 - y * s) as u32).0;
        // Green robot: green glow beside the centre, brighter than the other channels.
        let g = at(5.0 + 0.12 * 3.3 * (0.9f64).cos(), -8.0 + 0.12 * 3.3 * (0.9f64).sin());
        assert!(g[1] > 200 && g[1] >= g[0] && g[1] >= g[2], "{g:?}");
        // The LED-less robot shows only its faint body; the floor is darker still.
        let off = at(-10.0, 5.0);
        let floor = at(15.0, 10.0);
        assert!(off[0] > floor[0] && off[0] < 30, "{off:?} {floor:?}");
        assert_eq!(scene.counts(), [1, 1, 1, 0]);
    }

    #[test]
    fn one_seed_one_frame() {
        let robots = robots();
        let scene = Scene { arena_radius: 20.0, bot_diameter: 3.3, robots: &robots };
        let p = RenderParams { width: 320, height: 240, ..Default::default() };
        assert_eq!(render(&scene, &p, 5, 3), render(&scene, &p, 5, 3));
        assert_ne!(render(&scene, &p, 5, 3), render(&scene, &p, 5, 4));
    }

    #[test]
    fn noise_has_the_requested_spread() {
        // An empty room: each channel's noise SD within 3% of the request
        // (76,800 values per channel, standard error of the SD about 0.3%).
        let p = RenderParams {
            width: 320,
            height: 240,
            scale: Some(1.0),
            noise: 6.0,
            gradient: 0.0,
            lights: true,
            ..Default::default()
        };
        let img = render(&Scene { arena_radius: 1000.0, bot_diameter: 3.3, robots: &[] }, &p, 2, 0);
        for k in 0..3 {
            let v: Vec<f64> = img.pixels().map(|px| px.0[k] as f64).collect();
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
            // Quantisation adds 1/12 to the variance.
            let want = (36.0f64 + 1.0 / 12.0).sqrt();
            assert!((sd - want).abs() < 0.03 * want, "channel {k}: {sd} against {want}");
        }
    }
}
