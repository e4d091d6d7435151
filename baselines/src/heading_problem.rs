//! One step's search problem: the turn `x` in [-1, 1] (times the yaw limit) that minimises F
//! at the position `step_km` ahead. Every call of [`HeadingProblem::evaluate`] within the
//! budget is one F evaluation from the field map; calls past the budget are refused (they
//! return infinity without looking at the map), so every method gets exactly the same number
//! of evaluations per step.

use std::cell::Cell;

use geonav_common::env::NavEnv;
use geonav_common::geo::wrap_angle;

use crate::method::SearchProblem;

/// F of a position off the map (worse than any on it).
pub const OFF_MAP: f64 = 1e12;

/// The search problem of the current step of `env`.
pub struct HeadingProblem<'e> {
    env: &'e NavEnv,
    pub step_km: f64,
    pub budget: u64,
    evaluations: Cell<u64>,
}

impl<'e> HeadingProblem<'e> {
    pub fn new(env: &'e NavEnv, step_km: f64, budget: u64) -> Self {
        Self { env, step_km, budget, evaluations: Cell::new(0) }
    }

    /// F after turning by `x` of the yaw limit and moving `step_km`; infinity once the budget
    /// is spent.
    pub fn evaluate(&self, x: f64) -> f64 {
        let n = self.evaluations.get();
        if n >= self.budget {
            return f64::INFINITY;
        }
        self.evaluations.set(n + 1);
        let spec = self.env.spec();
        let s = self.env.state();
        let heading = wrap_angle(s.heading + x.clamp(-1.0, 1.0) * spec.max_yaw);
        let p = s.fix.advance(heading.sin_cos(), self.step_km, spec.earth_radius_km).pos;
        self.env.objective_at(p).unwrap_or(OFF_MAP)
    }

    /// F evaluations made so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations.get()
    }

    pub fn exhausted(&self) -> bool {
        self.evaluations.get() >= self.budget
    }
}

impl SearchProblem for HeadingProblem<'_> {
    fn evaluate(&self, x: f64) -> f64 {
        HeadingProblem::evaluate(self, x)
    }
    fn done(&self) -> bool {
        self.exhausted()
    }
}
