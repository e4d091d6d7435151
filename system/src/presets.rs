//! The presets of `geonav run` and `geonav up`, compiled in (configs/presets/*.toml) so that
//! they work from any directory. Each is a layer over the defaults; `--config` and `--set` go
//! on top of it.

use std::str::FromStr;

/// geonav's tuned training setting, the layer under every preset but `paper`.
pub const TUNED: &str = include_str!("../../configs/tuned.toml");

/// A built-in preset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// About a minute: every part runs, nothing is expected to be learned (CI).
    Smoke,
    /// The default: four tuned teachers, 40k env steps each.
    Quick,
    /// The quick preset plus sparse and extrinsic ablation teachers per region.
    Full,
    /// The paper's setting: 600k env steps per teacher.
    Paper,
    /// The quick budget, each policy a TD3 residual on the map-free parallel-approach controller.
    Residual,
    /// The quick preset trained under disturbance (world levels L0-L3), validated at L2.
    Robust,
}

impl Preset {
    /// Every preset, in the order `--help` lists them.
    pub const ALL: [Preset; 6] = [Preset::Smoke, Preset::Quick, Preset::Full, Preset::Paper, Preset::Residual, Preset::Robust];

    /// The preset's name (its file's stem).
    pub fn name(self) -> &'static str {
        match self {
            Preset::Smoke => "smoke",
            Preset::Quick => "quick",
            Preset::Full => "full",
            Preset::Paper => "paper",
            Preset::Residual => "residual",
            Preset::Robust => "robust",
        }
    }

    /// The preset's TOML layer.
    pub fn text(self) -> &'static str {
        match self {
            Preset::Smoke => include_str!("../../configs/presets/smoke.toml"),
            Preset::Quick => include_str!("../../configs/presets/quick.toml"),
            Preset::Full => include_str!("../../configs/presets/full.toml"),
            Preset::Paper => include_str!("../../configs/presets/paper.toml"),
            Preset::Residual => include_str!("../../configs/presets/residual.toml"),
            Preset::Robust => include_str!("../../configs/presets/robust.toml"),
        }
    }

    /// The layers the preset's config is made of, each `(name, TOML text)` over the one before:
    /// the tuned setting (configs/tuned.toml) under every preset but `paper`, `quick` under
    /// `full` and `robust`, then the preset's own file.
    pub fn layers(self) -> Vec<(&'static str, &'static str)> {
        let tuned = ("tuned", TUNED);
        match self {
            Preset::Paper => vec![self.own()],
            Preset::Full | Preset::Robust => vec![tuned, Preset::Quick.own(), self.own()],
            _ => vec![tuned, self.own()],
        }
    }

    fn own(self) -> (&'static str, &'static str) {
        (self.name(), self.text())
    }
}

impl FromStr for Preset {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Preset::ALL.into_iter().find(|p| p.name() == s).ok_or_else(|| {
            let names: Vec<&str> = Preset::ALL.iter().map(|p| p.name()).collect();
            format!("unknown preset {s:?}: expected one of {}", names.join(", "))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_parses_by_its_name_and_loads() {
        for p in Preset::ALL {
            assert_eq!(p.name().parse::<Preset>(), Ok(p));
            geonav_common::config::ConfigSource::default().load_over(&p.layers()).unwrap_or_else(|e| panic!("{}: {e}", p.name()));
        }
        assert!("quik".parse::<Preset>().unwrap_err().contains("quick"));
    }
}
