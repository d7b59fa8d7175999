//! The embedded font. plotters' `ab_glyph` backend draws text only with fonts
//! registered at run time; registering a bundled DejaVu Sans makes figures independent of
//! system fonts and fontconfig.

use std::sync::Once;

use plotters::style::FontStyle;

/// Family name to use in text styles.
pub(crate) const FAMILY: &str = "sans-serif";

static DEJAVU_SANS: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Register the font once per process (cheap after the first call).
pub(crate) fn ensure_registered() {
    REGISTER.call_once(|| {
        // The bytes are a known-good TrueType file compiled in, so failure is a build bug.
        if plotters::style::register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS).is_err() {
            panic!("embedded DejaVu Sans is not a valid font");
        }
    });
}
