//! A Python policy scored on geonav's seeded suites: the same tasks (`World::tasks` of the
//! suite and seed), the same episode loop and the same metrics as `geonav eval`, so a Python
//! agent's numbers sit in geonav's tables.

use geonav_common::env::NavEnv;
use geonav_common::evaluate::run_episode_with;
use geonav_common::metrics::SuiteSummary;
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::actions::one_action;
use crate::settings::{load_world, value_error};
use crate::step_info::info_dict;

/// Runs `act(obs, info) -> action` on `tasks` tasks of `suite` drawn with `seed`, calling
/// `reset()` (if given) before each; returns `geonav eval --json`'s summary as JSON text.
#[pyfunction]
#[pyo3(signature = (act, suite="unknown", tasks=1000, seed=0, config=None, overrides=None, name="python", reset=None))]
#[allow(clippy::too_many_arguments)]
pub fn evaluate(
    py: Python<'_>,
    act: &Bound<'_, PyAny>,
    suite: &str,
    tasks: usize,
    seed: u64,
    config: Option<crate::settings::ConfigArg>,
    overrides: Option<&Bound<'_, PyDict>>,
    name: &str,
    reset: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    if tasks == 0 {
        return Err(PyValueError::new_err("tasks must be at least 1"));
    }
    let world = load_world(config, None, overrides)?;
    let spec = world.env_spec(suite).map_err(value_error)?;
    let suite_tasks = world.tasks(&spec, seed, tasks).map_err(value_error)?;
    let mut env = NavEnv::new(spec, 0).map_err(value_error)?;
    let mut episodes = Vec::with_capacity(tasks);
    for task in suite_tasks {
        if let Some(reset) = reset {
            reset.call0()?;
        }
        let (episode, _) = run_episode_with(&mut env, task, false, |obs, env| {
            let action = act.call1((PyArray1::from_slice(py, obs.as_slice()), info_dict(py, env.state())?))?;
            one_action(&action)
        })?;
        episodes.push(episode);
    }
    serde_json::to_string(&SuiteSummary::new(suite, name, &episodes)).map_err(value_error)
}
