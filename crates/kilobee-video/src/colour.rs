//! LED classes and the hue thresholds that separate them.
//!
//! A blob's colour is the sum over its pixels of the opponent vector
//! `(r - (g + b) / 2, sqrt(3) / 2 * (g - b))`, whose angle is the hue and
//! whose length is the chroma. Summing vectors weights each pixel by its
//! chroma, so an overexposed white core (chroma 0) leaves the hue to the
//! coloured halo around it, and no pixel needs a trigonometric function.

use kilobee_format::Led;
use serde::{Deserialize, Serialize};

/// What an LED shows. The decision study reads red as uncommitted, green as
/// site 1 and blue as site 2; the detection experiment also uses white.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Class {
    /// Hue from [`Thresholds::blue_red`] round to [`Thresholds::red_green`]
    /// (uncommitted in the study).
    Red,
    /// Hue between [`Thresholds::red_green`] and [`Thresholds::green_blue`]
    /// (site 1).
    Green,
    /// Hue between [`Thresholds::green_blue`] and [`Thresholds::blue_red`]
    /// (site 2).
    Blue,
    /// Saturation below [`Thresholds::white_saturation`], whatever the hue.
    White,
}

impl Class {
    /// Every class, in the column order of `counts.csv`.
    pub const ALL: [Class; 4] = [Class::Red, Class::Green, Class::Blue, Class::White];

    /// The LED colour of the class.
    pub fn led(self) -> Led {
        match self {
            Class::Red => Led::Red,
            Class::Green => Led::Green,
            Class::Blue => Led::Blue,
            Class::White => Led::White,
        }
    }

    /// The class an LED is counted in (`None`: off).
    pub fn of_led(led: Led) -> Option<Class> {
        Class::ALL.into_iter().find(|c| c.led() == led)
    }

    /// The LED's name ([`Led::name`]).
    pub fn name(self) -> &'static str {
        self.led().name()
    }

    /// Index into `[red, green, blue, white]`.
    pub fn index(self) -> usize {
        self as usize
    }

    /// A colour to draw the class in.
    pub fn rgb(self) -> [u8; 3] {
        match self {
            Class::Red => [255, 40, 40],
            Class::Green => [40, 255, 40],
            Class::Blue => [60, 120, 255],
            Class::White => [255, 255, 255],
        }
    }
}

/// The colour sums of a set of pixels.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ColourSum {
    /// Sum of `r - (g + b) / 2`.
    pub a: f64,
    /// Sum of `sqrt(3) / 2 * (g - b)`.
    pub b: f64,
    /// Sum of the value `max(r, g, b)`.
    pub value: f64,
}

const SQRT3_2: f64 = 0.866_025_403_784_438_6;

impl ColourSum {
    /// Adds one pixel's opponent vector and value.
    #[inline]
    pub fn add(&mut self, [r, g, b]: [u8; 3]) {
        let (r, g, b) = (r as f64, g as f64, b as f64);
        self.a += r - 0.5 * (g + b);
        self.b += SQRT3_2 * (g - b);
        self.value += r.max(g).max(b);
    }

    /// Hue in degrees, `[0, 360)`: 0 red, 120 green, 240 blue.
    pub fn hue(&self) -> f64 {
        let h = self.b.atan2(self.a).to_degrees();
        if h < 0.0 { h + 360.0 } else { h }
    }

    /// Chroma over value, `[0, 1]`: 0 for grey or white, 1 for a pure colour.
    pub fn saturation(&self) -> f64 {
        if self.value <= 0.0 { 0.0 } else { (self.a.hypot(self.b) / self.value).min(1.0) }
    }
}

/// Hue boundaries between the classes, and the saturation below which a blob
/// is white. Hues go round the circle red -> green -> blue -> red, so three
/// boundaries split it into the three colours.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Thresholds {
    /// Hue (degrees) where red ends and green begins. Default 75: yellow
    /// (60) is still red, as a red LED's halo often is on camera.
    pub red_green: f64,
    /// Hue where green ends and blue begins. Default 165: cyan (180) is blue.
    pub green_blue: f64,
    /// Hue where blue ends and red begins again. Default 290: violet is
    /// blue, magenta and pink are red.
    pub blue_red: f64,
    /// A blob whose saturation is below this is white. Default 0.2; an
    /// overexposed coloured LED keeps 0.3 or more from its halo.
    pub white_saturation: f64,
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds { red_green: 75.0, green_blue: 165.0, blue_red: 290.0, white_saturation: 0.2 }
    }
}

impl Thresholds {
    /// Checks the boundaries are in order on `[0, 360)` and the saturation in `[0, 1]`.
    ///
    /// # Errors
    ///
    /// The field, its value and the allowed range.
    pub fn validate(&self) -> Result<(), String> {
        let Thresholds { red_green, green_blue, blue_red, white_saturation } = *self;
        if !(0.0..360.0).contains(&red_green) {
            return Err(format!("colour.red_green = {red_green}: allowed [0, 360)"));
        }
        if !(red_green < green_blue && green_blue < 360.0) {
            return Err(format!("colour.green_blue = {green_blue}: allowed (colour.red_green = {red_green}, 360)"));
        }
        if !(green_blue < blue_red && blue_red <= 360.0) {
            return Err(format!("colour.blue_red = {blue_red}: allowed (colour.green_blue = {green_blue}, 360]"));
        }
        if !(0.0..=1.0).contains(&white_saturation) {
            return Err(format!("colour.white_saturation = {white_saturation}: allowed [0, 1]"));
        }
        Ok(())
    }

    /// The class of a hue (degrees) and saturation.
    pub fn classify(&self, hue: f64, saturation: f64) -> Class {
        if saturation < self.white_saturation {
            Class::White
        } else if hue < self.red_green || hue >= self.blue_red {
            Class::Red
        } else if hue < self.green_blue {
            Class::Green
        } else {
            Class::Blue
        }
    }

    /// The class of a blob's colour sum.
    pub fn class_of(&self, sum: &ColourSum) -> Class {
        self.classify(sum.hue(), sum.saturation())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sum(px: &[[u8; 3]]) -> ColourSum {
        let mut s = ColourSum::default();
        px.iter().for_each(|&p| s.add(p));
        s
    }

    #[test]
    fn primaries_have_their_hsv_hue() {
        // The opponent angle equals the HSV hue at the primaries and secondaries.
        for (px, hue) in [
            ([255, 0, 0], 0.0),
            ([255, 255, 0], 60.0),
            ([0, 255, 0], 120.0),
            ([0, 255, 255], 180.0),
            ([0, 0, 255], 240.0),
            ([255, 0, 255], 300.0),
        ] {
            let s = sum(&[px]);
            assert!((s.hue() - hue).abs() < 1e-9, "{px:?}: {}", s.hue());
            assert!((s.saturation() - 1.0).abs() < 1e-9);
        }
        assert_eq!(sum(&[[200, 200, 200]]).saturation(), 0.0);
    }

    #[test]
    fn white_core_leaves_the_hue_to_the_halo() {
        // 30 overexposed pixels and 70 of a blue halo: blue, and well above white.
        let mut px = vec![[255, 255, 255]; 30];
        px.extend(vec![[30, 60, 200]; 70]);
        let s = sum(&px);
        let t = Thresholds::default();
        assert_eq!(t.class_of(&s), Class::Blue);
        assert!(s.saturation() > 0.3, "{}", s.saturation());
        assert_eq!(t.class_of(&sum(&[[250, 245, 255]; 50])), Class::White);
    }

    #[test]
    fn classes_are_the_lit_leds() {
        assert_eq!(Class::of_led(Led::Off), None);
        for c in Class::ALL {
            assert_eq!(Class::of_led(c.led()), Some(c));
        }
        let names: Vec<&str> = Class::ALL.iter().map(|c| c.name()).collect();
        assert_eq!(names, ["red", "green", "blue", "white"]);
    }

    #[test]
    fn boundaries_split_the_circle() {
        let t = Thresholds::default();
        let at = |h: f64| t.classify(h, 1.0);
        assert_eq!(at(0.0), Class::Red);
        assert_eq!(at(74.9), Class::Red);
        assert_eq!(at(75.0), Class::Green);
        assert_eq!(at(164.9), Class::Green);
        assert_eq!(at(165.0), Class::Blue);
        assert_eq!(at(289.9), Class::Blue);
        assert_eq!(at(290.0), Class::Red);
        assert_eq!(at(359.9), Class::Red);
        assert!(t.validate().is_ok());
        let bad = Thresholds { green_blue: 60.0, ..t };
        assert_eq!(bad.validate().unwrap_err(), "colour.green_blue = 60: allowed (colour.red_green = 75, 360)");
    }
}
