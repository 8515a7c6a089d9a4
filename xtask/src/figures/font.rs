//! The one font of every figure, compiled in: the PNG backend draws its glyphs, so no system
//! font or font library is needed (`assets/README.md` says where it comes from).

use std::sync::OnceLock;

use plotters::style::{FontStyle, register_font};

/// DejaVu Sans 2.37; its license is `assets/DejaVuSans-LICENSE.txt`.
pub const TTF: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// The family every text is set in. SVG writes it as `font-family`, where it reads as a CSS
/// fallback list; the PNG backend finds the embedded font under it.
pub const FAMILY: &str = "DejaVu Sans, sans-serif";

/// Registers the embedded font with plotters (once); drawing text needs it.
pub fn register() -> Result<(), String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    if *REGISTERED.get_or_init(|| register_font(FAMILY, FontStyle::Normal, TTF).is_ok()) {
        Ok(())
    } else {
        Err("xtask/assets/DejaVuSans.ttf (embedded): not a font plotters can read".to_string())
    }
}
