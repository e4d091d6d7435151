//! Text in figures needs a TrueType font. geonav draws with plotters' pure-Rust `ab_glyph`
//! renderer (no fontconfig) in DejaVu Sans, embedded in the binary (`report/fonts/`, with its
//! license, the Bitstream Vera terms), so figures look the same on every machine and need no
//! system font. `$GEONAV_FONT` names another `.ttf` file to use instead.

use std::sync::OnceLock;

use plotters::style::FontStyle;

use crate::FigureError;

/// The family name figures use.
pub const FAMILY: &str = "sans-serif";

/// DejaVu Sans 2.37 (from Debian's fonts-dejavu-core).
const EMBEDDED: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

static REGISTERED: OnceLock<Result<String, FontError>> = OnceLock::new();

/// Why no font could be registered (kept for the life of the process, so it is `Clone`).
#[derive(Clone, Debug, thiserror::Error)]
pub enum FontError {
    #[error("GEONAV_FONT={path}: {message}")]
    Unreadable { path: String, message: String },
    #[error("{0} is not a TrueType font")]
    NotTrueType(String),
}

/// Registers the font once per process; returns where it came from.
pub fn ensure_font() -> Result<String, FigureError> {
    Ok(REGISTERED.get_or_init(register).clone()?)
}

fn register() -> Result<String, FontError> {
    let (bytes, origin): (&'static [u8], String) = match std::env::var("GEONAV_FONT").ok().filter(|p| !p.is_empty()) {
        Some(path) => {
            let bytes = std::fs::read(&path).map_err(|e| FontError::Unreadable { path: path.clone(), message: e.to_string() })?;
            // plotters keeps the font for the life of the process.
            (Box::leak(bytes.into_boxed_slice()), path)
        }
        None => (EMBEDDED, "embedded DejaVu Sans".to_string()),
    };
    for style in [FontStyle::Normal, FontStyle::Bold] {
        plotters::style::register_font(FAMILY, style, bytes).map_err(|_| FontError::NotTrueType(origin.clone()))?;
    }
    Ok(origin)
}
