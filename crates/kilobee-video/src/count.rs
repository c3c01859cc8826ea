//! Counting LEDs by colour in a frame, and whether the count is believable.

use image::RgbImage;
use serde::{Deserialize, Serialize};

use crate::colour::{Class, Thresholds};
use crate::detect::{Blob, DetectParams, Detector, Lighting};
use crate::roi::Roi;

/// Everything `kilobee count` can be told in a config file (TOML):
///
/// ```toml
/// [detect]
/// led_size = 10.0        # px across one LED's blob
/// [colour]
/// red_green = 75.0       # hue boundaries, degrees
/// ```
///
/// Every key is optional; the defaults are those of [`DetectParams`] and
/// [`Thresholds`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// How blobs are found (`[detect]`).
    pub detect: DetectParams,
    /// How blobs are classed by colour (`[colour]`).
    pub colour: Thresholds,
}

impl Config {
    /// Reads and checks a config file's text.
    ///
    /// # Errors
    ///
    /// A TOML error (with the key) or the first value out of range.
    pub fn from_toml(text: &str) -> Result<Config, String> {
        let c: Config = toml::from_str(text).map_err(|e| e.message().replace('\n', " "))?;
        c.validate()?;
        Ok(c)
    }

    /// Checks every value against its range.
    ///
    /// # Errors
    ///
    /// The first value out of range, naming its key.
    pub fn validate(&self) -> Result<(), String> {
        self.detect.validate()?;
        self.colour.validate()
    }

    /// Whether a config file's text sets `[detect] led_size` itself (rather
    /// than leaving it to the default or to an estimate from the frames).
    /// Text that is not TOML sets nothing.
    pub fn sets_led_size(text: &str) -> bool {
        text.parse::<toml::Table>().ok().and_then(|t| t.get("detect")?.get("led_size").cloned()).is_some()
    }

    /// The config as TOML, every key written out.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }
}

/// An LED found and classified.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Led {
    /// Where the LED is, how big and its colour sum.
    pub blob: Blob,
    /// Its colour class under the [`Thresholds`].
    pub class: Class,
}

/// The LEDs of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameCount {
    /// Every LED found, in detection order.
    pub leds: Vec<Led>,
    /// LEDs per class: red, green, blue, white.
    pub counts: [u32; 4],
    /// Dark room or lights on, as the detector judged the frame.
    pub lighting: Lighting,
    /// Bright blobs left out as larger than `max_area` ([`crate::detect::Found::too_large`]).
    pub too_large: u32,
    /// Why the frame could not be read (a truncated or corrupt image), if it
    /// could not: it then holds no LEDs and is never accepted.
    pub unreadable: Option<String>,
}

impl FrameCount {
    /// A frame that could not be read, with the reason: no LEDs.
    pub fn unreadable(reason: String) -> Self {
        FrameCount {
            leds: Vec::new(),
            counts: [0; 4],
            lighting: Lighting::Dark,
            too_large: 0,
            unreadable: Some(reason),
        }
    }

    /// LEDs of every class.
    pub fn total(&self) -> u32 {
        self.counts.iter().sum()
    }

    /// Whether the frame was read and its total is `n` within `tolerance`.
    pub fn accepted(&self, n: u32, tolerance: u32) -> bool {
        self.unreadable.is_none() && self.total().abs_diff(n) <= tolerance
    }
}

/// A [`Detector`] and the colour thresholds: one per thread.
#[derive(Debug, Clone)]
pub struct Counter {
    detector: Detector,
    colour: Thresholds,
}

impl Counter {
    /// A counter with `config`'s detection parameters and thresholds
    /// (validated beforehand, e.g. by [`Config::from_toml`]).
    pub fn new(config: &Config) -> Self {
        Counter { detector: Detector::new(config.detect), colour: config.colour }
    }

    /// The LEDs of `img` in `roi`, by class.
    ///
    /// # Complexity
    ///
    /// That of [`Detector::detect`].
    pub fn count(&mut self, img: &RgbImage, roi: &Roi) -> FrameCount {
        let found = self.detector.detect(img, roi);
        let mut counts = [0u32; 4];
        let leds: Vec<Led> = found
            .blobs
            .into_iter()
            .map(|blob| {
                let class = self.colour.class_of(&blob.colour);
                counts[class.index()] += 1;
                Led { blob, class }
            })
            .collect();
        FrameCount { leds, counts, lighting: found.lighting, too_large: found.too_large, unreadable: None }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_reads_partial_files_and_names_bad_keys() {
        let c = Config::from_toml("[detect]\nled_size = 14.0\n[colour]\nwhite_saturation = 0.3\n").unwrap();
        assert_eq!(c.detect.led_size, 14.0);
        assert_eq!(c.detect.contrast, DetectParams::default().contrast);
        assert_eq!(c.colour.white_saturation, 0.3);
        assert!(Config::from_toml("[detect]\nled_sise = 1.0\n").unwrap_err().contains("led_sise"));
        assert_eq!(
            Config::from_toml("[colour]\nred_green = 400.0\n").unwrap_err(),
            "colour.red_green = 400: allowed [0, 360)"
        );
        assert!(Config::sets_led_size("[detect]\nled_size = 14.0\n"));
        assert!(!Config::sets_led_size("[detect]\ncontrast = 20.0\n[colour]\nled_size = 3\n"));
        assert!(!Config::sets_led_size("not toml ["));
        // What to_toml writes reads back the same.
        assert_eq!(Config::from_toml(&c.to_toml()).unwrap(), c);
    }
}
