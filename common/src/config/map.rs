//! `[field]`, `[grid]`, `[map]` and `[task]`: the field model, its cached grid, the map with
//! its regions, and how navigation tasks are drawn on it.

use std::collections::BTreeMap;
use std::path::PathBuf;

use crate::field::{FieldModel, ModelKind, parse_date};
use crate::region::Bounds;

use super::ConfigError;
use serde::{Deserialize, Serialize};

/// `[field]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct FieldConfig {
    /// Main-field model: `"igrf14"`.
    pub model: ModelKind,
    /// Epoch of the field, `YYYY-MM-DD` (IGRF-14 here: 2020-01-01 to 2030-01-01).
    pub date: String,
    /// Altitude above the WGS-84 ellipsoid, km.
    pub altitude_km: f64,
}

impl Default for FieldConfig {
    fn default() -> Self {
        Self { model: ModelKind::Igrf14, date: "2025-01-01".into(), altitude_km: 0.0 }
    }
}

impl FieldConfig {
    /// The field model this section describes.
    pub fn model(&self) -> Result<FieldModel, ConfigError> {
        let date = parse_date(&self.date).map_err(|e| ConfigError::Invalid(format!("field.date: {e}")))?;
        FieldModel::new(self.model, date, self.altitude_km).map_err(|e| ConfigError::Invalid(format!("field: {e}")))
    }
}

/// `[grid]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct GridConfig {
    /// Cell size, degrees of longitude and latitude (0.01 degrees is about 1.1 km).
    pub cell_deg: f64,
    /// Directory of cached grids. Empty: `$GEONAV_CACHE_DIR`, else `$XDG_CACHE_HOME/geonav`,
    /// else `$HOME/.cache/geonav`.
    pub cache_dir: String,
}

impl Default for GridConfig {
    fn default() -> Self {
        Self { cell_deg: 0.01, cache_dir: String::new() }
    }
}

impl GridConfig {
    /// The directory grids are cached in.
    pub fn cache_dir(&self) -> PathBuf {
        if !self.cache_dir.is_empty() {
            return PathBuf::from(&self.cache_dir);
        }
        if let Some(dir) = std::env::var_os("GEONAV_CACHE_DIR").filter(|d| !d.is_empty()) {
            return PathBuf::from(dir);
        }
        if let Some(dir) = std::env::var_os("XDG_CACHE_HOME").filter(|d| !d.is_empty()) {
            return PathBuf::from(dir).join("geonav");
        }
        match std::env::var_os("HOME").filter(|d| !d.is_empty()) {
            Some(home) => PathBuf::from(home).join(".cache").join("geonav"),
            None => std::env::temp_dir().join("geonav-cache"),
        }
    }
}

/// `[map]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct MapConfig {
    /// The navigation map; leaving it ends an episode. The paper's figures: lon 90..135, lat -35..-10.
    pub bounds: Bounds,
    /// Training regions by name (the paper's A-D, 5x5 degrees each). The "unknown" suite is the
    /// map minus all of them.
    pub regions: BTreeMap<String, Bounds>,
    /// The paper's preliminary study region in the Atlantic (its own map): lon -43..-33, lat 10..20.
    pub atlantic: Bounds,
    /// The study's unknown area (its own map; the paper does not say which it used): by default
    /// the 10 x 10 degree square east of `atlantic`, lon -33..-23, lat 10..20.
    pub atlantic_unknown: Bounds,
}

impl Default for MapConfig {
    fn default() -> Self {
        let regions = [
            ("A", Bounds::new([90.0, 95.0], [-15.0, -10.0])),
            ("B", Bounds::new([130.0, 135.0], [-15.0, -10.0])),
            ("C", Bounds::new([90.0, 95.0], [-35.0, -30.0])),
            ("D", Bounds::new([130.0, 135.0], [-35.0, -30.0])),
        ];
        Self {
            bounds: Bounds::new([90.0, 135.0], [-35.0, -10.0]),
            regions: regions.into_iter().map(|(n, b)| (n.to_string(), b)).collect(),
            atlantic: Bounds::new([-43.0, -33.0], [10.0, 20.0]),
            atlantic_unknown: Bounds::new([-33.0, -23.0], [10.0, 20.0]),
        }
    }
}

/// `[task]`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct TaskConfig {
    /// Shortest start-goal great-circle distance, km (paper: 30).
    pub min_km: f64,
    /// Longest start-goal great-circle distance, km (paper: 50).
    pub max_km: f64,
    /// Steps before an episode is truncated (paper: 250).
    pub max_steps: u32,
    /// Tasks whose start-goal gap of some parameter is smaller than this fraction of what it would
    /// be along that parameter's gradient are redrawn: F divides by the gap, so a near-zero gap
    /// makes F (and the reward) explode. Not in the paper, which does not discuss it; 0 disables.
    pub min_gap_ratio: f64,
    /// Shortest distance of the `long` suite (beyond the paper: one step cannot reach), km.
    pub long_min_km: f64,
    /// Longest distance of the `long` suite, km.
    pub long_max_km: f64,
}

impl Default for TaskConfig {
    fn default() -> Self {
        Self { min_km: 30.0, max_km: 50.0, max_steps: 250, min_gap_ratio: 0.05, long_min_km: 200.0, long_max_km: 500.0 }
    }
}
