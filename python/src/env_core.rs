//! `EnvCore`: one navigation env, reset and stepped from Python with one call each. The Python
//! class `geonav.NavEnv` derives from it and from `gymnasium.Env`, so `step` and `reset` are
//! these methods themselves, with no Python frame in between.

use std::hash::BuildHasher;

use geonav_common::env::NavEnv;
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::actions::one_action;
use crate::settings::{load_world, value_error};
use crate::step_info::info_dict;

/// A seed for envs made without one (Gymnasium's convention: unseeded means unpredictable).
pub fn entropy_seed() -> u64 {
    std::hash::RandomState::new().hash_one(std::time::SystemTime::now())
}

/// Rejects reset options: geonav's tasks come from the env's seeded stream (evaluation
/// suites through `geonav.evaluate`).
pub fn check_options(options: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
    match options {
        Some(o) if !o.is_empty() => {
            let keys: Vec<String> = o.keys().iter().map(|k| k.to_string()).collect();
            Err(PyValueError::new_err(format!("reset takes no options; got {keys:?}")))
        }
        _ => Ok(()),
    }
}

/// One navigation env of a suite (a training region `A`..`D`, `unknown`, `long`,
/// `atlantic`), with geonav's config (a TOML path, the reward mode, dotted-key overrides).
#[pyclass(subclass, module = "geonav._geonav")]
pub struct EnvCore {
    env: NavEnv,
    suite: String,
}

#[pymethods]
impl EnvCore {
    #[new]
    #[pyo3(signature = (region="A", reward=None, config=None, overrides=None, render_mode=None))]
    fn new(
        region: &str,
        reward: Option<&str>,
        config: Option<crate::settings::ConfigArg>,
        overrides: Option<&Bound<'_, PyDict>>,
        render_mode: Option<&str>,
    ) -> PyResult<Self> {
        if let Some(mode) = render_mode {
            return Err(PyValueError::new_err(format!(
                "render_mode {mode:?}: geonav envs do not render; plot paths with `geonav plot` or from info['position']"
            )));
        }
        let world = load_world(config, reward, overrides)?;
        let env = world.env(region, entropy_seed()).map_err(value_error)?;
        Ok(Self { env, suite: region.to_string() })
    }

    /// Starts an episode on the next task of the env's stream; a seed restarts the stream, so
    /// the same seed gives the same tasks. Returns `(obs, info)`.
    #[pyo3(signature = (*, seed=None, options=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>, options: Option<&Bound<'py, PyDict>>) -> PyResult<Bound<'py, PyTuple>> {
        check_options(options)?;
        let obs = self.env.reset(seed).map_err(value_error)?;
        let obs = PyArray1::from_slice(py, obs.as_slice());
        (obs, info_dict(py, self.env.state())?).into_pyobject(py)
    }

    /// Applies `action` (`[turn, step]` in [-1, 1]); returns `(obs, reward, terminated,
    /// truncated, info)`.
    fn step<'py>(&mut self, py: Python<'py>, action: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyTuple>> {
        let step = self.env.step(one_action(action)?);
        let obs = PyArray1::from_slice(py, step.obs.as_slice());
        (obs, step.reward, step.terminated, step.truncated, info_dict(py, self.env.state())?).into_pyobject(py)
    }

    /// The action that turns by `yaw` radians and moves `step_km`, whatever the motion
    /// references (the oracle's way to act).
    fn action_for<'py>(&self, py: Python<'py>, yaw: f64, step_km: f64) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.env.action_for(yaw, step_km))
    }

    /// The observation's length.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }

    /// Each observation value's `(low, high)`; infinite where the value is unbounded.
    #[getter]
    fn obs_bounds(&self) -> Vec<(f32, f32)> {
        self.env.spec().encoder.bounds()
    }

    /// The suite the env draws tasks from.
    #[getter]
    fn suite(&self) -> &str {
        &self.suite
    }

    /// The largest turn per step, radians.
    #[getter]
    fn max_yaw(&self) -> f64 {
        self.env.spec().max_yaw
    }

    /// The longest step, km.
    #[getter]
    fn max_step_km(&self) -> f64 {
        self.env.spec().max_step_km
    }

    /// The episode's step limit.
    #[getter]
    fn max_steps(&self) -> u32 {
        self.env.spec().max_steps
    }
}
