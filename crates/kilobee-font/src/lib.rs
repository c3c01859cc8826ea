#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

/// DejaVu Sans (TrueType), compiled in. A static, not a const, so that every
/// user shares the one copy in a binary.
pub static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn is_the_bundled_truetype_font() {
        // A TrueType file starts with version 1.0 (0x00010000).
        assert_eq!(FONT[..4], [0, 1, 0, 0]);
        assert_eq!(FONT.len(), 759_720);
    }
}
