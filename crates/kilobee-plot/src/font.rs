//! The bundled font ([`kilobee_font::FONT`], DejaVu Sans), registered once
//! with plotters' `ab_glyph` backend so that figures need no system fonts.

use std::sync::Once;

use plotters::style::FontStyle;

/// The family name figures ask for; it resolves to the bundled font.
pub(crate) const FAMILY: &str = "sans-serif";

/// Registers the bundled font under [`FAMILY`] (once per process).
pub(crate) fn register() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is compiled in and known to be valid.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, kilobee_font::FONT);
    });
}
