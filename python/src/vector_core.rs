//! `VectorCore`: N navigation envs of one suite, stepped in one call from numpy actions to
//! numpy observations, rewards and flags. Behind `geonav.NavVectorEnv`.
//!
//! Autoreset is Gymnasium's `NEXT_STEP` mode: the step after an env's episode ends resets it
//! (its action is ignored; reward 0, not terminated, not truncated, the new episode's first
//! observation and info). Each env is reset with its own seed, so a vector equals N single envs
//! seeded alike.

use std::sync::Arc;

use geonav_common::env::{EnvSpec, NavEnv};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::actions::batch_actions;
use crate::env_core::{check_options, entropy_seed};
use crate::settings::{load_world, value_error};
use crate::step_info::VectorInfo;

#[pyclass(module = "geonav._geonav")]
pub struct VectorCore {
    spec: Arc<EnvSpec>,
    envs: Vec<NavEnv>,
    /// Envs whose episode ended at the last step: reset at the next.
    ended: Vec<bool>,
}

impl VectorCore {
    fn obs_array<'py>(&self, py: Python<'py>, obs: Vec<f32>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        Ok(PyArray1::from_vec(py, obs).reshape([self.envs.len(), self.spec.obs_dim()])?.cast_into::<PyArray2<f32>>()?)
    }
}

#[pymethods]
impl VectorCore {
    #[new]
    #[pyo3(signature = (num_envs, region="A", reward=None, config=None, overrides=None))]
    fn new(
        num_envs: usize,
        region: &str,
        reward: Option<&str>,
        config: Option<crate::settings::ConfigArg>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs must be at least 1"));
        }
        let world = load_world(config, reward, overrides)?;
        let spec = world.env_spec(region).map_err(value_error)?;
        let base = entropy_seed();
        let envs = (0..num_envs as u64)
            .map(|i| NavEnv::new(spec.clone(), base.wrapping_add(i)).map_err(value_error))
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Self { spec, ended: vec![false; num_envs], envs })
    }

    /// Resets every env, env `i` with `seeds[i]` when seeds are given (`geonav.NavVectorEnv`
    /// passes `seed + i` for an int seed); `(obs [N, obs_dim], info)`.
    #[pyo3(signature = (*, seeds=None, options=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Option<Vec<u64>>,
        options: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        check_options(options)?;
        let n = self.envs.len();
        if let Some(s) = &seeds
            && s.len() != n
        {
            return Err(PyValueError::new_err(format!("{} seeds for {n} envs: give one per env", s.len())));
        }
        let mut obs = Vec::with_capacity(n * self.spec.obs_dim());
        let mut info = VectorInfo::with_capacity(n);
        for (i, env) in self.envs.iter_mut().enumerate() {
            let o = env.reset(seeds.as_ref().map(|s| s[i])).map_err(value_error)?;
            obs.extend_from_slice(o.as_slice());
            info.push(env.state());
        }
        self.ended.fill(false);
        (self.obs_array(py, obs)?, info.into_dict(py)?).into_pyobject(py)
    }

    /// Steps every env with its row of `actions` (`[N, 2]`, float32 or float64); `(obs,
    /// rewards, terminated, truncated, info)`.
    fn step<'py>(&mut self, py: Python<'py>, actions: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.envs.len();
        let actions = batch_actions(actions, n)?;
        let mut obs = Vec::with_capacity(n * self.spec.obs_dim());
        let (mut rewards, mut terminated, mut truncated) = (vec![0.0f64; n], vec![false; n], vec![false; n]);
        let mut info = VectorInfo::with_capacity(n);
        for (i, env) in self.envs.iter_mut().enumerate() {
            if self.ended[i] {
                let o = env.reset(None).map_err(value_error)?;
                obs.extend_from_slice(o.as_slice());
                self.ended[i] = false;
            } else {
                let s = env.step(actions[i]);
                obs.extend_from_slice(s.obs.as_slice());
                (rewards[i], terminated[i], truncated[i]) = (s.reward, s.terminated, s.truncated);
                self.ended[i] = s.terminated || s.truncated;
            }
            info.push(env.state());
        }
        let obs = self.obs_array(py, obs)?;
        (obs, PyArray1::from_vec(py, rewards), PyArray1::from_vec(py, terminated), PyArray1::from_vec(py, truncated), info.into_dict(py)?)
            .into_pyobject(py)
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    #[getter]
    fn obs_dim(&self) -> usize {
        self.spec.obs_dim()
    }

    /// Each observation value's `(low, high)`; infinite where the value is unbounded.
    #[getter]
    fn obs_bounds(&self) -> Vec<(f32, f32)> {
        self.spec.encoder.bounds()
    }

    #[getter]
    fn suite(&self) -> &str {
        &self.spec.suite
    }
}
