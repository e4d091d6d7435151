//! The presets of `geonav run`, compiled in (configs/presets/*.toml) so they work from any
//! directory.

use crate::cli::Preset;

/// The preset's name and TOML text.
pub fn preset(p: Preset) -> (&'static str, &'static str) {
    match p {
        Preset::Smoke => ("smoke", include_str!("../../configs/presets/smoke.toml")),
        Preset::Quick => ("quick", include_str!("../../configs/presets/quick.toml")),
        Preset::Full => ("full", include_str!("../../configs/presets/full.toml")),
        Preset::Paper => ("paper", include_str!("../../configs/presets/paper.toml")),
        Preset::Residual => ("residual", include_str!("../../configs/presets/residual.toml")),
    }
}
