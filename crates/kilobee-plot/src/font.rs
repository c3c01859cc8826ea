//! The bundled font (DejaVu Sans), registered once with plotters' `ab_glyph`
//! backend so that figures need no system fonts.

use std::sync::Once;

use plotters::style::FontStyle;

/// The bundled font (DejaVu Sans), for anything else kilobee writes text on.
pub const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The family name figures ask for; it resolves to [`FONT`].
pub(crate) const FAMILY: &str = "sans-serif";

/// Registers [`FONT`] under [`FAMILY`] (once per process).
pub(crate) fn register() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is compiled in and known to be valid.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
    });
}
