//! Loading a config in layers: a preset's TOML, then a file, then `--set key=value`
//! overrides, merged table by table before the typed [`Config`] is read and validated.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{Config, ConfigError, WorldLevel};

/// Where a command's config comes from: config files (`--config`, repeatable, each a layer
/// over the one before) and `--set` overrides, laid over base layers (a preset's) or the
/// defaults.
#[derive(Clone, Debug, Default)]
pub struct ConfigSource {
    /// TOML config files, in order: a key of a later file replaces an earlier one's.
    pub files: Vec<PathBuf>,
    /// `key=value` overrides, applied in order after the files.
    pub overrides: Vec<String>,
}

impl ConfigSource {
    /// The defaults, then the files, then the overrides.
    pub fn load(&self) -> Result<Config, ConfigError> {
        self.load_over(&[])
    }

    /// `bases` (a preset's layers: each a name and TOML text, each over the one before), then
    /// the files, then the overrides.
    pub fn load_over(&self, bases: &[(&str, &str)]) -> Result<Config, ConfigError> {
        let mut layers: Vec<Layer> =
            bases.iter().map(|(name, text)| Layer { origin: format!("preset {name}"), text: text.to_string() }).collect();
        for path in &self.files {
            let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read { path: path.clone(), source })?;
            layers.push(Layer { origin: path.display().to_string(), text });
        }
        load_layers(&layers, &self.overrides)
    }

    /// The same source with `more` overrides after its own.
    pub fn with_overrides(&self, more: impl IntoIterator<Item = String>) -> Self {
        let mut s = self.clone();
        s.overrides.extend(more);
        s
    }
}

/// One layer of a config: its TOML text, and where it came from (for errors).
struct Layer {
    origin: String,
    text: String,
}

impl Config {
    /// Reads `path` (if any), applies `key=value` overrides, and validates the result.
    pub fn load(path: Option<&Path>, overrides: &[String]) -> Result<Self, ConfigError> {
        Self::load_layered(&[], path, overrides)
    }

    /// Like [`Config::load`], over base layers (a preset's: each its name and TOML text, each
    /// over the one before): keys of the file replace the layers', and `--set` overrides
    /// replace all of them.
    pub fn load_layered(bases: &[(&str, &str)], path: Option<&Path>, overrides: &[String]) -> Result<Self, ConfigError> {
        ConfigSource { files: path.map(Path::to_path_buf).into_iter().collect(), overrides: overrides.to_vec() }.load_over(bases)
    }
}

/// Merges the layers in order, applies the overrides, then reads and validates the config.
/// An unknown key is named with the layer it came from (the last one when no layer names it).
fn load_layers(layers: &[Layer], overrides: &[String]) -> Result<Config, ConfigError> {
    let mut table = toml::Table::new();
    for layer in layers {
        let t = toml::from_str::<toml::Table>(&layer.text)
            .map_err(|e| ConfigError::Parse { path: layer.origin.clone(), message: e.to_string() })?;
        // Each layer is checked on its own, so that a typo is named with the file that has it.
        toml::Value::Table(t.clone())
            .try_into::<Config>()
            .map_err(|e| ConfigError::Parse { path: layer.origin.clone(), message: e.to_string() })?;
        if t.get("world").and_then(|w| w.get("level")).is_some() {
            forget_level_keys(&mut table);
        }
        merge(&mut table, t);
    }
    for item in overrides {
        if override_key(item) == "world.level" {
            forget_level_keys(&mut table);
        }
        // Each override is checked on its own too, so that an unknown key is named as the
        // override's, not as the last file's.
        let mut alone = toml::Table::new();
        apply_override(&mut alone, item)?;
        if let Err(e) = toml::Value::Table(alone).try_into::<Config>() {
            let key = override_key(item).to_string();
            return Err(ConfigError::OverridePath { key, message: e.to_string().split_whitespace().collect::<Vec<_>>().join(" ") });
        }
        apply_override(&mut table, item)?;
    }
    expand_world_level(&mut table)?;
    let origin = layers.last().map_or("(defaults)".to_string(), |l| l.origin.clone());
    let config: Config =
        toml::Value::Table(table).try_into().map_err(|e: toml::de::Error| ConfigError::Parse { path: origin, message: e.to_string() })?;
    config.validate()?;
    Ok(config)
}

/// A `--set` override, `key=value`, with `value` written as TOML by serde: a string quoted and
/// escaped, an enum by its name in the config, a list as an array. What a process hands on to
/// another is built here, never by formatting TOML by hand.
pub fn override_arg<T: Serialize + ?Sized>(key: &str, value: &T) -> String {
    match toml::Value::try_from(value) {
        Ok(v) => format!("{key}={v}"),
        // Only a value TOML has no form for (a unit, a map with non-string keys) lands here,
        // and then the override names the key with an empty value, which loading refuses.
        Err(_) => format!("{key}="),
    }
}

/// A layer or override that sets `world.level` starts the level's keys afresh: the sources'
/// tables that earlier layers set (a saved run's config holds them all, expanded) are dropped,
/// so that `--config run/config.toml --set world.level=L0` is the ideal world. The keys that are
/// not a level's business (`seed`, `goal`, `speed_kmh`, `start_dates`) stay.
fn forget_level_keys(table: &mut toml::Table) {
    if let Some(toml::Value::Table(world)) = table.get_mut("world") {
        for source in LEVEL_SOURCES {
            world.remove(source);
        }
    }
}

/// The `[world]` tables a level sets, which a later `world.level` starts afresh.
pub const LEVEL_SOURCES: [&str; 5] = ["lithosphere", "anomalies", "sq", "storm", "sensor"];

/// The first override of `overrides` (`key=value`, in order) that sets a level's key (under
/// [`LEVEL_SOURCES`]) and that a later `world.level` override then drops, with that override:
/// what a command line should refuse, since the key would have no effect.
pub fn dropped_by_a_later_level(overrides: &[String]) -> Option<(&str, &str)> {
    let mut earliest: Option<&str> = None;
    for o in overrides {
        let key = override_key(o);
        if key == "world.level" {
            if let Some(dropped) = earliest {
                return Some((dropped, o.as_str()));
            }
        } else if key.strip_prefix("world.").and_then(|rest| rest.split('.').next()).is_some_and(|table| LEVEL_SOURCES.contains(&table)) {
            earliest = earliest.or(Some(o.as_str()));
        }
    }
    None
}

/// The key of a `--set` override `key=value` (the whole item when it has no `=`), trimmed.
fn override_key(item: &str) -> &str {
    item.split_once('=').map_or(item, |(k, _)| k).trim()
}

/// Lays the `[world]` keys that are set over the section `world.level` names, so that a level
/// is a preset of the whole section and every key stays settable.
fn expand_world_level(table: &mut toml::Table) -> Result<(), ConfigError> {
    let Some(toml::Value::Table(world)) = table.get("world") else { return Ok(()) };
    let Some(level) = world.get("level") else { return Ok(()) };
    let level: WorldLevel = level
        .as_str()
        .ok_or_else(|| ConfigError::Invalid(format!("world.level must be a string such as \"L2\", got {level}")))?
        .parse()
        .map_err(|e: String| ConfigError::Invalid(format!("world.level: {e}")))?;
    let mut base = toml::Table::try_from(level.config()).map_err(|e| ConfigError::Invalid(format!("world.level {}: {e}", level.name())))?;
    merge(&mut base, world.clone());
    table.insert("world".to_string(), toml::Value::Table(base));
    Ok(())
}

/// Deep-merges `top` into `base`: tables merge key by key, anything else is replaced.
fn merge(base: &mut toml::Table, top: toml::Table) {
    for (k, v) in top {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(t)) => merge(b, t),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// `raw` read as one TOML value (`0.03`, `true`, `"map_free"`, `[1, 2]`), if it is one.
pub(super) fn toml_value(raw: &str) -> Option<toml::Value> {
    toml::from_str::<toml::Table>(&format!("v = {raw}")).ok().and_then(|mut t| t.remove("v"))
}

/// Sets `a.b.c = value` in a TOML table. The value is parsed as TOML (numbers, booleans, arrays,
/// quoted strings) and taken as a bare string when it does not parse.
fn apply_override(table: &mut toml::Table, item: &str) -> Result<(), ConfigError> {
    let (key, raw) = item.split_once('=').ok_or_else(|| ConfigError::BadOverride(item.to_string()))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(ConfigError::BadOverride(item.to_string()));
    }
    let raw = raw.trim();
    let value = toml_value(raw).unwrap_or_else(|| toml::Value::String(raw.to_string()));
    let parts: Vec<&str> = key.split('.').collect();
    let mut node = table;
    for part in &parts[..parts.len() - 1] {
        let entry = node.entry(part.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        node = entry
            .as_table_mut()
            .ok_or_else(|| ConfigError::OverridePath { key: key.to_string(), message: format!("{part} is not a table") })?;
    }
    node.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    #[test]
    fn a_source_key_before_a_later_world_level_is_named_and_one_after_it_is_not() {
        let o = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let before = o(&["world.seed=3", "world.sq.enabled=false", "world.level=\"L2\""]);
        assert_eq!(dropped_by_a_later_level(&before), Some(("world.sq.enabled=false", "world.level=\"L2\"")));
        assert_eq!(dropped_by_a_later_level(&o(&["world.level=L2", "world.sensor.noise_nt=3"])), None);
        // Keys that are not a level's, or that only share a prefix, stay.
        assert_eq!(dropped_by_a_later_level(&o(&["world.seed=4", "world.sqx=1", "world.level=L2"])), None);
        assert_eq!(dropped_by_a_later_level(&o(&["world.storm.enabled=true"])), None);
    }

    #[test]
    fn a_later_world_level_starts_the_sources_afresh_and_later_keys_still_win() {
        let saved = Config::load(None, &["world.level=\"L2\"".into(), "world.seed=4".into()]).unwrap().to_toml();
        let bases = [("saved run", saved.as_str())];
        let ideal = Config::load_layered(&bases, None, &["world.level=\"L0\"".into()]).unwrap();
        assert!(!ideal.world.disturbed(), "a saved L2 config with --set world.level=L0 is the ideal world");
        assert_eq!(ideal.world.seed, 4, "keys that are not the level's stay");
        let tweaked = Config::load_layered(&bases, None, &["world.level=\"L1\"".into(), "world.sensor.noise_nt=7".into()]).unwrap();
        assert_eq!((tweaked.world.sensor.noise_nt, tweaked.world.storm.enabled), (7.0, false));
        let kept = Config::load_layered(&bases, None, &["world.sensor.noise_nt=7".into()]).unwrap();
        assert!(kept.world.storm.enabled && kept.world.sensor.noise_nt == 7.0, "without a new level the saved keys stay");
    }
    use crate::config::{RewardMode, ZenohMode};

    #[test]
    fn typed_overrides_load_back_to_their_values() {
        let sets = [
            override_arg("transport.zenoh.mode", &ZenohMode::Router),
            override_arg("transport.zenoh.connect", &["tcp/10.0.0.1:7451"]),
            override_arg("reward.mode", &RewardMode::Sparse),
            override_arg("system.regions", &["A", "B"]),
            override_arg("train.seed", &7u64),
            override_arg("grid.cache_dir", "a \"quoted\" dir"),
        ];
        assert_eq!(sets[0], "transport.zenoh.mode=\"router\"");
        let c = Config::load(None, &sets).unwrap();
        assert_eq!(c.transport.zenoh.mode, ZenohMode::Router);
        assert_eq!(c.transport.zenoh.connect, ["tcp/10.0.0.1:7451"]);
        assert_eq!(c.reward.mode, RewardMode::Sparse);
        assert_eq!(c.system.regions, ["A", "B"]);
        assert_eq!(c.train.seed, 7);
        assert_eq!(c.grid.cache_dir, "a \"quoted\" dir");
    }

    #[test]
    fn defaults_are_valid_and_round_trip() {
        let c = Config::default();
        c.validate().unwrap();
        let back: Config = toml::from_str(&c.to_toml()).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn overrides_set_nested_keys() {
        let c = Config::load(None, &["reward.alpha=7.5".into(), "reward.mode=sparse".into()]).unwrap();
        assert_eq!(c.reward.alpha, 7.5);
        assert_eq!(c.reward.mode, RewardMode::Sparse);
    }

    #[test]
    fn unknown_keys_are_errors_that_name_the_key() {
        let err = Config::load(None, &["reward.alpah=7".into()]).unwrap_err().to_string();
        assert!(err.contains("alpah"), "{err}");
        let err = Config::load(None, &["rewards.alpha=7".into()]).unwrap_err().to_string();
        assert!(err.contains("rewards"), "{err}");
        // Over a file, an override's unknown key is the override's, not the file's.
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("base.toml");
        std::fs::write(&file, "[td3]\ntau = 0.01\n").unwrap();
        let err = Config::load(Some(&file), &["td3.taux=1".into()]).unwrap_err().to_string();
        assert!(err.starts_with("override td3.taux: unknown field `taux`") && !err.contains("base.toml"), "{err}");
    }

    #[test]
    fn layers_merge_preset_then_file_then_overrides() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("c.toml");
        std::fs::write(&file, "[td3]\nbatch_size = 64\n[system]\nactors_per_region = 3\n").unwrap();
        let preset = "[td3]\nbatch_size = 32\nlearning_starts = 7\n[train]\nseed = 9\n";
        let c = Config::load_layered(&[("p", preset)], Some(&file), &["train.seed=11".into()]).unwrap();
        assert_eq!((c.td3.batch_size, c.td3.learning_starts, c.train.seed, c.system.actors_per_region), (64, 7, 11, 3));
        let err = Config::load_layered(&[("p", "[td3]\nbatch_sise = 1\n")], None, &[]).unwrap_err().to_string();
        assert!(err.contains("batch_sise") && err.contains("preset p"), "{err}");
        let err = Config::load(None, &["system.regions=[\"Z\"]".into()]).unwrap_err().to_string();
        assert!(err.contains("system.regions"), "{err}");
        let err = Config::load(None, &["train.eval_regions=[\"A\", \"unknown\"]".into()]).unwrap_err().to_string();
        assert!(err.contains("train.eval_regions") && err.contains("unknown"), "{err}");
        let err = Config::load(None, &["train.task_regions=[\"B\", \"Q\"]".into()]).unwrap_err().to_string();
        assert!(err.contains("train.task_regions") && err.contains("\"Q\""), "{err}");
        let err = Config::load(None, &["train.selection_margin=-1".into()]).unwrap_err().to_string();
        assert!(err.contains("train.selection_margin"), "{err}");
        let err = Config::load(None, &["transport.backend=shm".into()]).unwrap_err().to_string();
        assert!(err.contains("shm"), "{err}");
    }

    #[test]
    fn a_missing_file_is_named() {
        let err = Config::load(Some(Path::new("/nonexistent/geonav.toml")), &[]).unwrap_err().to_string();
        assert!(err.contains("/nonexistent/geonav.toml"), "{err}");
    }
}
