//! The config of a Python-made env: a TOML file, or a list of them (layers, each over the one
//! before; or the defaults, the paper's setting) plus overrides given as a dict of dotted
//! keys, with geonav's errors as Python exceptions.

use std::path::PathBuf;

use geonav_common::config::{Config, ConfigError, ConfigSource};
use geonav_common::world::World;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// The `config` argument: one TOML path, or a list of them, each a layer over the ones before
/// (`[".../configs/tuned.toml", ".../configs/presets/residual.toml"]`), as `--config` repeated.
#[derive(FromPyObject)]
pub enum ConfigArg {
    One(PathBuf),
    Layers(Vec<PathBuf>),
}

impl ConfigArg {
    fn files(self) -> Vec<PathBuf> {
        match self {
            ConfigArg::One(p) => vec![p],
            ConfigArg::Layers(ps) => ps,
        }
    }
}

/// A Python value as a TOML value: bool, int, float, str, and lists or tuples of them.
fn toml_value(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: PyResult<Vec<toml::Value>> = v.try_iter()?.map(|item| toml_value(key, &item?)).collect();
        return Ok(toml::Value::Array(items?));
    }
    Err(PyTypeError::new_err(format!(
        "override {key:?}: a {} is not a config value (bool, int, float, str, or a list of them)",
        v.get_type().name()?
    )))
}

/// `key=value` strings, as `--set` takes them, from a dict of dotted keys.
fn override_strings(overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    let Some(overrides) = overrides else { return Ok(Vec::new()) };
    let mut out = Vec::with_capacity(overrides.len());
    for (k, v) in overrides.iter() {
        let key: String = k.extract().map_err(|_| PyTypeError::new_err("override keys are dotted config keys, as strings"))?;
        out.push(format!("{key}={}", toml_value(&key, &v)?));
    }
    Ok(out)
}

/// The validated config: `config` (TOML paths, or the defaults), then `reward` (the reward
/// mode, if given), then `overrides`.
pub fn load_config(config: Option<ConfigArg>, reward: Option<&str>, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Config> {
    let mut sets = Vec::new();
    if let Some(mode) = reward {
        sets.push(geonav_common::config::override_arg("reward.mode", mode));
    }
    sets.extend(override_strings(overrides)?);
    ConfigSource { files: config.map(ConfigArg::files).unwrap_or_default(), overrides: sets }.load().map_err(config_error)
}

/// The validated config: `config`, then `overrides`, then `last` (`key=value` strings of
/// explicit arguments, which win, as `geonav train --steps` wins over `--set`).
pub fn load_config_then(config: Option<ConfigArg>, overrides: Option<&Bound<'_, PyDict>>, last: Vec<String>) -> PyResult<Config> {
    let mut sets = override_strings(overrides)?;
    sets.extend(last);
    ConfigSource { files: config.map(ConfigArg::files).unwrap_or_default(), overrides: sets }.load().map_err(config_error)
}

/// The world of [`load_config`]'s config.
pub fn load_world(config: Option<ConfigArg>, reward: Option<&str>, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<World> {
    World::new(load_config(config, reward, overrides)?).map_err(value_error)
}

/// A config error as `FileNotFoundError` (a missing file), `OSError` (another read error) or
/// `ValueError` (everything else), with geonav's message.
pub fn config_error(e: ConfigError) -> PyErr {
    match &e {
        ConfigError::Read { source, .. } if source.kind() == std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(e.to_string()),
        ConfigError::Read { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Any other geonav error as a `ValueError` with its whole chain of causes.
pub fn value_error(e: impl std::error::Error) -> PyErr {
    PyValueError::new_err(chain(&e))
}

/// An error and its causes, each after a colon, as `geonav` prints them.
pub fn chain(e: &dyn std::error::Error) -> String {
    let mut message = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        message.push_str(": ");
        message.push_str(&s.to_string());
        source = s.source();
    }
    message
}

/// The suite names of a config: the training regions, `unknown`, `long`, `atlantic`.
#[pyfunction]
#[pyo3(signature = (config=None, overrides=None))]
pub fn suite_names(config: Option<ConfigArg>, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    Ok(load_world(config, None, overrides)?.suite_names())
}

/// The validated config of `config` and `overrides` as TOML text (every key, with the
/// defaults filled in): how a front end checks keys before it uses them.
#[pyfunction]
#[pyo3(signature = (config=None, overrides=None))]
pub fn config_toml(config: Option<ConfigArg>, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<String> {
    Ok(load_config(config, None, overrides)?.to_toml())
}
