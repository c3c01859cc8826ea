//! The LED colours of a Kilobot: one name and one code each, and the colour
//! a decision state shows.
//!
//! Names are what `trajectory.csv` holds; codes (0 off, 1 red, 2 green,
//! 3 blue, 4 white) are what the replay viewer stores per robot and frame.
//! A camera tells eight colour classes apart ([`COLOURS`], [`colour_class`]):
//! the five LEDs and the three two-channel mixes.

use std::str::FromStr;

use thiserror::Error;

/// LED colour.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum Led {
    /// Dark (code 0, the default): a robot that shows nothing.
    #[default]
    Off,
    /// Code 1: what an uncommitted robot shows ([`Led::of_state`]).
    Red,
    /// Code 2: what a robot dancing for site 1 shows.
    Green,
    /// Code 3: what a robot dancing for site 2 shows.
    Blue,
    /// Code 4: what a robot dancing for site 3 or above shows.
    White,
}

/// A name that is not an LED colour.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("led `{name}`: allowed {}", Led::NAMES.join(", "))]
pub struct UnknownLed {
    /// The name as given.
    pub name: String,
}

impl Led {
    /// Every colour, in code order.
    pub const ALL: [Led; 5] = [Led::Off, Led::Red, Led::Green, Led::Blue, Led::White];
    /// Every colour's name, in code order.
    pub const NAMES: [&'static str; 5] = ["off", "red", "green", "blue", "white"];

    /// The name written in `trajectory.csv`.
    #[inline]
    pub const fn name(self) -> &'static str {
        Led::NAMES[self as usize]
    }

    /// 0 off, 1 red, 2 green, 3 blue, 4 white.
    #[inline]
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// The colour of a code, if it is one.
    pub fn from_code(code: u8) -> Option<Led> {
        Led::ALL.get(code as usize).copied()
    }

    /// The colour a robot in decision state `state` shows, as the study films
    /// it: uncommitted (0) red, site 1 green, site 2 blue, 3 and above white.
    #[inline]
    pub fn of_state(state: u8) -> Led {
        // A table, not a branch: neighbouring robots' states are random.
        const BY_STATE: [Led; 4] = [Led::Red, Led::Green, Led::Blue, Led::White];
        BY_STATE[(state as usize).min(3)]
    }
}

/// The colour classes a camera tells apart on a Kilobot's RGB LED, by class:
/// the first five have the codes of [`Led`].
pub const COLOURS: [&str; 8] = ["off", "red", "green", "blue", "white", "yellow", "magenta", "cyan"];

/// The camera's colour class ([`COLOURS`]) of kilolib's `RGB(r, g, b)` byte
/// (r in bits 0-1, g in 2-3, b in 4-5): which channels are on, whatever their
/// intensity. The two top bits are ignored.
#[inline]
pub const fn colour_class(rgb: u8) -> u8 {
    // Index: r on (bit 0), g on (bit 1), b on (bit 2).
    const BY_CHANNELS: [u8; 8] = [0, 1, 2, 5, 3, 6, 7, 4];
    let (r, g, b) = (rgb & 3 != 0, rgb & 12 != 0, rgb & 48 != 0);
    BY_CHANNELS[r as usize + 2 * g as usize + 4 * b as usize]
}

impl FromStr for Led {
    type Err = UnknownLed;

    /// The colour of a name as [`Led::name`] writes it (exact, lower case).
    fn from_str(name: &str) -> Result<Led, UnknownLed> {
        Led::ALL.into_iter().find(|l| l.name() == name).ok_or_else(|| UnknownLed { name: name.into() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_codes_round_trip() {
        for (code, led) in Led::ALL.into_iter().enumerate() {
            assert_eq!(led.code() as usize, code);
            assert_eq!(Led::from_code(led.code()), Some(led));
            assert_eq!(led.name().parse::<Led>(), Ok(led));
        }
        assert_eq!(Led::from_code(5), None);
        // The names and codes files and pages hold: a change here breaks them.
        assert_eq!(Led::NAMES, ["off", "red", "green", "blue", "white"]);
        assert_eq!((Led::Off.code(), Led::White.code()), (0, 4));
        assert_eq!(Led::default(), Led::Off);
    }

    #[test]
    fn unknown_names_are_errors() {
        let e = "purple".parse::<Led>().unwrap_err();
        assert_eq!(e.to_string(), "led `purple`: allowed off, red, green, blue, white");
        assert!("Red".parse::<Led>().is_err());
        assert!(" red".parse::<Led>().is_err());
    }

    /// kilolib's `RGB(r, g, b)`.
    fn rgb(r: u8, g: u8, b: u8) -> u8 {
        (r & 3) | ((g & 3) << 2) | ((b & 3) << 4)
    }

    #[test]
    fn colour_classes_are_the_channels_that_are_on() {
        let name = |r, g, b| COLOURS[colour_class(rgb(r, g, b)) as usize];
        assert_eq!(name(0, 0, 0), "off");
        assert_eq!(name(1, 0, 0), "red");
        assert_eq!(name(0, 3, 0), "green");
        assert_eq!(name(0, 0, 2), "blue");
        assert_eq!(name(1, 3, 2), "white");
        assert_eq!(name(3, 1, 0), "yellow");
        assert_eq!(name(2, 0, 1), "magenta");
        assert_eq!(name(0, 1, 3), "cyan");
        // Every byte, against the rule written out: intensity and the top bits ignored.
        for byte in 0..=u8::MAX {
            let on = [byte & 3 != 0, byte & 12 != 0, byte & 48 != 0];
            let expected = match on {
                [false, false, false] => "off",
                [true, false, false] => "red",
                [false, true, false] => "green",
                [false, false, true] => "blue",
                [true, true, true] => "white",
                [true, true, false] => "yellow",
                [true, false, true] => "magenta",
                [false, true, true] => "cyan",
            };
            assert_eq!(COLOURS[colour_class(byte) as usize], expected, "byte {byte:#04x}");
        }
        // The first five classes are the LEDs' codes.
        assert_eq!(COLOURS[..5], Led::NAMES);
    }

    #[test]
    fn states_show_red_green_blue_then_white() {
        let shown: Vec<Led> = (0..=5).map(Led::of_state).collect();
        assert_eq!(shown, [Led::Red, Led::Green, Led::Blue, Led::White, Led::White, Led::White]);
        assert_eq!(Led::of_state(u8::MAX), Led::White);
    }
}
