//! Navigation tasks and seeded task suites.
//!
//! A task is a start, a goal and an initial heading. The start is uniform (in degrees) over the
//! suite's area; the goal lies at a distance uniform in `[min_km, max_km]` and a uniform bearing,
//! redrawn until it lies in the area too. Task `k` of a suite with seed `s` depends only on
//! `(s, k)`, so the first 100 tasks of a 1000-task suite are the 100-task suite, and every method
//! scored on `(suite, seed)` sees the same tasks.

use std::f64::consts::PI;

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::geo::{LonLat, destination, distance_km};
use crate::grid::Grid;
use crate::objective::Objective;
use crate::region::Area;

/// One navigation task.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Task {
    pub start: LonLat,
    pub goal: LonLat,
    /// Initial heading, radians from east counter-clockwise.
    pub heading: f64,
}

/// What a task generator needs to know.
#[derive(Clone, Debug)]
pub struct TaskSampler {
    pub area: Area,
    pub min_km: f64,
    pub max_km: f64,
    pub min_gap_ratio: f64,
    pub earth_radius_km: f64,
}

/// A sampler that could not find a task.
#[derive(Debug, thiserror::Error)]
#[error("no valid task found in {attempts} attempts: is the area large enough for {min_km}-{max_km} km tasks?")]
pub struct TaskError {
    pub attempts: u32,
    pub min_km: f64,
    pub max_km: f64,
}

const MAX_ATTEMPTS: u32 = 100_000;

/// Mixes a seed and an index into an independent stream seed (SplitMix64's finaliser).
pub fn derive_seed(seed: u64, index: u64) -> u64 {
    let mut z = seed ^ index.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl TaskSampler {
    /// Draws one task with `rng`.
    pub fn sample<R: RngExt>(&self, grid: &Grid, rng: &mut R) -> Result<Task, TaskError> {
        let env = self.area.envelope();
        for _ in 0..MAX_ATTEMPTS {
            let start = LonLat::new(rng.random_range(env.lon[0]..=env.lon[1]), rng.random_range(env.lat[0]..=env.lat[1]));
            if !self.area.contains(start) {
                continue;
            }
            let distance = rng.random_range(self.min_km..=self.max_km);
            let bearing = rng.random_range(-PI..PI);
            let goal = destination(start, bearing, distance, self.earth_radius_km);
            let heading = rng.random_range(-PI..PI);
            if self.area.contains(goal) && self.well_posed(grid, start, goal) {
                return Ok(Task { start, goal, heading });
            }
        }
        Err(TaskError { attempts: MAX_ATTEMPTS, min_km: self.min_km, max_km: self.max_km })
    }

    /// Task `index` of the suite with `seed`.
    pub fn task(&self, grid: &Grid, seed: u64, index: u64) -> Result<Task, TaskError> {
        self.sample(grid, &mut Pcg64Mcg::seed_from_u64(derive_seed(seed, index)))
    }

    /// The first `n` tasks of the suite with `seed`.
    pub fn suite(&self, grid: &Grid, seed: u64, n: usize) -> Result<Vec<Task>, TaskError> {
        (0..n as u64).map(|k| self.task(grid, seed, k)).collect()
    }

    /// Both ends on the grid, every gap non-zero, and no gap much smaller than the gradient
    /// would give along the way (see `task.min_gap_ratio`).
    fn well_posed(&self, grid: &Grid, start: LonLat, goal: LonLat) -> bool {
        let (Some(cs), Some(cg)) = (grid.locate(start), grid.locate(goal)) else {
            return false;
        };
        let (vs, vg) = (grid.cell(cs).params(), grid.cell(cg).params());
        if Objective::new(vs, vg).is_none() {
            return false;
        }
        let grad = grid.gradient(cs);
        let dist = distance_km(start, goal, self.earth_radius_km);
        (0..3).all(|i| {
            let along = grad[i][0].hypot(grad[i][1]) * dist;
            (vg[i] - vs[i]).abs() >= self.min_gap_ratio * along
        })
    }
}
