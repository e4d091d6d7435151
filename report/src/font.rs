//! Text in figures needs a TrueType font. geonav draws with plotters' pure-Rust `ab_glyph`
//! renderer (no fontconfig), so it loads one font file at run time: `$GEONAV_FONT` if set, else
//! DejaVu Sans or Liberation Sans from their Debian locations (`fonts-dejavu-core`, which the
//! README's install step and `.ci/run` install).

use std::sync::OnceLock;

use plotters::style::FontStyle;

use crate::FigureError;

/// The family name figures use.
pub const FAMILY: &str = "sans-serif";

const CANDIDATES: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

static REGISTERED: OnceLock<Result<String, String>> = OnceLock::new();

/// Registers the font once per process; returns the path used.
pub fn ensure_font() -> Result<String, FigureError> {
    REGISTERED.get_or_init(register).clone().map_err(FigureError::Font)
}

fn register() -> Result<String, String> {
    let mut tried = Vec::new();
    let from_env = std::env::var("GEONAV_FONT").ok().filter(|p| !p.is_empty());
    for path in from_env.iter().map(String::as_str).chain(CANDIDATES) {
        match std::fs::read(path) {
            Ok(bytes) => {
                // plotters keeps the font for the life of the process.
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                for style in [FontStyle::Normal, FontStyle::Bold] {
                    plotters::style::register_font(FAMILY, style, bytes).map_err(|_| format!("{path} is not a TrueType font"))?;
                }
                return Ok(path.to_string());
            }
            Err(e) => tried.push(format!("{path}: {e}")),
        }
    }
    Err(format!("set GEONAV_FONT to a .ttf file or install fonts-dejavu-core (tried {})", tried.join("; ")))
}
