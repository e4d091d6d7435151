//! The `info` of a reset or step: what a Python user reads besides the observation. For one
//! env a dict of Python values; for N envs a dict of arrays, each with Gymnasium's `_key` mask.
//! Every value is the state *after* the step (or at the reset).

use geonav_common::env::{NavState, Outcome};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Outcome names, indexed by the vector env's `outcome` codes.
pub const OUTCOMES: [&str; 4] = ["running", "success", "out_of_map", "time_limit"];

pub fn outcome_code(o: Outcome) -> u8 {
    match o {
        Outcome::Running => 0,
        Outcome::Success => 1,
        Outcome::OutOfMap => 2,
        Outcome::TimeLimit => 3,
    }
}

/// One env's info: `position` and `goal` (lon, lat degrees), `heading` and `bearing_to_goal`
/// (radians from east, counter-clockwise), `distance_km`, `f` (the objective F), `steps`,
/// `success`, `outcome`.
pub fn info_dict<'py>(py: Python<'py>, s: &NavState) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "position"), (s.position.lon, s.position.lat))?;
    d.set_item(intern!(py, "goal"), (s.task.goal.lon, s.task.goal.lat))?;
    d.set_item(intern!(py, "heading"), s.heading)?;
    d.set_item(intern!(py, "bearing_to_goal"), s.bearing_to_goal)?;
    d.set_item(intern!(py, "distance_km"), s.distance_km)?;
    d.set_item(intern!(py, "f"), s.f)?;
    d.set_item(intern!(py, "steps"), s.steps)?;
    d.set_item(intern!(py, "success"), s.outcome == Outcome::Success)?;
    d.set_item(intern!(py, "outcome"), OUTCOMES[outcome_code(s.outcome) as usize])?;
    Ok(d)
}

/// N envs' info, filled env by env and turned into arrays at the end.
#[derive(Default)]
pub struct VectorInfo {
    position: Vec<f64>,
    distance_km: Vec<f64>,
    f: Vec<f64>,
    steps: Vec<u32>,
    success: Vec<bool>,
    outcome: Vec<u8>,
}

impl VectorInfo {
    pub fn with_capacity(n: usize) -> Self {
        Self {
            position: Vec::with_capacity(2 * n),
            distance_km: Vec::with_capacity(n),
            f: Vec::with_capacity(n),
            steps: Vec::with_capacity(n),
            success: Vec::with_capacity(n),
            outcome: Vec::with_capacity(n),
        }
    }

    pub fn push(&mut self, s: &NavState) {
        self.position.extend([s.position.lon, s.position.lat]);
        self.distance_km.push(s.distance_km);
        self.f.push(s.f);
        self.steps.push(s.steps);
        self.success.push(s.outcome == Outcome::Success);
        self.outcome.push(outcome_code(s.outcome));
    }

    /// `position` `[N, 2]`, `distance_km`, `f`, `steps`, `success`, `outcome` (codes into
    /// `geonav.OUTCOMES`), each with an all-true `_<key>` mask (every env reports every key).
    pub fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let n = self.distance_km.len();
        let d = PyDict::new(py);
        let mask = PyArray1::from_vec(py, vec![true; n]);
        d.set_item(intern!(py, "position"), PyArray1::from_vec(py, self.position).reshape([n, 2])?.cast_into::<PyArray2<f64>>()?)?;
        d.set_item(intern!(py, "_position"), &mask)?;
        d.set_item(intern!(py, "distance_km"), PyArray1::from_vec(py, self.distance_km))?;
        d.set_item(intern!(py, "_distance_km"), &mask)?;
        d.set_item(intern!(py, "f"), PyArray1::from_vec(py, self.f))?;
        d.set_item(intern!(py, "_f"), &mask)?;
        d.set_item(intern!(py, "steps"), PyArray1::from_vec(py, self.steps))?;
        d.set_item(intern!(py, "_steps"), &mask)?;
        d.set_item(intern!(py, "success"), PyArray1::from_vec(py, self.success))?;
        d.set_item(intern!(py, "_success"), &mask)?;
        d.set_item(intern!(py, "outcome"), PyArray1::from_vec(py, self.outcome))?;
        d.set_item(intern!(py, "_outcome"), &mask)?;
        Ok(d)
    }
}
