//! The navigation MDP, with a gymnasium-like API: [`NavEnv::reset`] and [`NavEnv::step`].
//!
//! Each step the action `a in [-1, 1]^2` turns the vehicle by `psi = a0 * max_yaw` and moves it
//! `L = (a1 + 1) / 2 * max_step_km` along the great circle of the new heading. Then, in order:
//! - **terminated, failure** (`Outcome::OutOfMap`): the new position is off the map;
//! - **terminated, success** (`Outcome::Success`): F at the new cell is below `zeta`;
//! - **truncated, failure** (`Outcome::TimeLimit`): `max_steps` steps have been taken.
//!
//! Termination masks the TD3 bootstrap; truncation does not. Stepping allocates nothing.

use std::sync::Arc;

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

use crate::config::{Config, RewardConfig, RewardMode};
use crate::geo::{Fix, LonLat, wrap_angle};
use crate::grid::{CellIndex, Grid};
use crate::objective::Objective;
use crate::observation::{Observation, ObservationEncoder};
use crate::region::Bounds;
use crate::reward::{Transition, reward};
use crate::task::{Task, TaskError, TaskSampler, derive_seed};

/// Everything about an env that does not change between episodes; shared by `Arc`.
#[derive(Clone)]
pub struct EnvSpec {
    /// The suite's name (`A`..`D`, `unknown`, `long`, `atlantic`).
    pub suite: String,
    pub grid: Arc<Grid>,
    /// Leaving these bounds ends the episode.
    pub map: Bounds,
    pub sampler: TaskSampler,
    pub reward: RewardConfig,
    pub encoder: ObservationEncoder,
    pub max_steps: u32,
    pub max_step_km: f64,
    /// Largest yaw change per step, radians.
    pub max_yaw: f64,
    pub earth_radius_km: f64,
}

impl EnvSpec {
    /// The spec of `suite` from `config`, over `grid` (which must cover `map`).
    pub fn new(config: &Config, suite: &str, grid: Arc<Grid>, map: Bounds, sampler: TaskSampler) -> Self {
        Self {
            suite: suite.to_string(),
            grid,
            map,
            sampler,
            reward: config.reward.clone(),
            encoder: ObservationEncoder::new(&config.observation),
            max_steps: config.task.max_steps,
            max_step_km: config.motion.max_step_km,
            max_yaw: config.motion.max_yaw_deg.to_radians(),
            earth_radius_km: config.motion.earth_radius_km,
        }
    }

    /// The observation length.
    pub fn obs_dim(&self) -> usize {
        self.encoder.dim()
    }
}

/// Why an episode ended, or that it has not.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Running,
    Success,
    OutOfMap,
    TimeLimit,
}

/// What metrics and logs need from one step.
#[derive(Clone, Copy, Debug)]
pub struct StepInfo {
    /// Position after the step.
    pub position: LonLat,
    /// The heading taken (lambda), radians from east counter-clockwise.
    pub heading: f64,
    /// Length of the step, km.
    pub step_km: f64,
    /// Heading from the position before the step to the goal, radians.
    pub bearing_to_goal: f64,
    /// Great-circle distance to the goal after the step, km.
    pub distance_km: f64,
    /// F after the step.
    pub objective: f64,
    /// lambda' before the step, radians, if defined.
    pub lambda_prime: Option<f64>,
    /// Steps taken in this episode, this one included.
    pub steps: u32,
    pub outcome: Outcome,
}

impl StepInfo {
    pub fn success(&self) -> bool {
        self.outcome == Outcome::Success
    }
}

/// The result of one step.
#[derive(Clone, Copy, Debug)]
pub struct Step {
    pub obs: Observation,
    pub reward: f64,
    /// The episode ended in a way that masks the bootstrap (success or out of map).
    pub terminated: bool,
    /// The episode was cut at `max_steps` (the bootstrap is kept).
    pub truncated: bool,
    pub info: StepInfo,
}

/// The state of the current episode; read by privileged policies (oracle, baselines).
#[derive(Clone, Copy, Debug)]
pub struct NavState {
    pub task: Task,
    pub position: LonLat,
    /// The position with its latitude's trigonometry (shared between steps).
    pub fix: Fix,
    /// The goal likewise.
    pub goal: Fix,
    /// lambda' at the current position, kept when the reward needs it (shaped mode).
    pub lambda_prime: Option<f64>,
    /// Current heading, radians from east counter-clockwise.
    pub heading: f64,
    pub cell: CellIndex,
    /// [D, I, B_H] at the current cell.
    pub values: [f64; 3],
    pub objective: Objective,
    /// F at the current cell.
    pub f: f64,
    pub distance_km: f64,
    /// Heading from the current position to the goal, radians.
    pub bearing_to_goal: f64,
    pub steps: u32,
    pub outcome: Outcome,
}

/// What the vehicle itself measures, and nothing else: the field where it is, its heading, the
/// step count, and the task's objective (built from the field values it read at the start and
/// the goal's values it was given). No position: map-free methods act on this alone.
#[derive(Clone, Copy, Debug)]
pub struct Measurement {
    /// [D, I, B_H] at the current cell.
    pub values: [f64; 3],
    pub objective: Objective,
    /// Current heading, radians from east counter-clockwise.
    pub heading: f64,
    /// Steps taken in this episode.
    pub steps: u32,
}

/// One navigation environment. Cheap to create: the grid is shared.
pub struct NavEnv {
    spec: Arc<EnvSpec>,
    rng: Pcg64Mcg,
    state: NavState,
}

impl NavEnv {
    /// An env of `spec` whose training tasks are drawn from a stream seeded by `seed`. The first
    /// episode starts at `reset`.
    pub fn new(spec: Arc<EnvSpec>, seed: u64) -> Result<Self, TaskError> {
        let mut rng = Pcg64Mcg::seed_from_u64(derive_seed(seed, u64::MAX));
        let task = spec.sampler.sample(&spec.grid, &mut rng)?;
        let state = Self::initial_state(&spec, task);
        Ok(Self { spec, rng, state })
    }

    pub fn spec(&self) -> &Arc<EnvSpec> {
        &self.spec
    }

    pub fn state(&self) -> &NavState {
        &self.state
    }

    pub fn grid(&self) -> &Grid {
        &self.spec.grid
    }

    pub fn obs_dim(&self) -> usize {
        self.spec.obs_dim()
    }

    /// Starts an episode on a task drawn from the env's stream; `Some(seed)` restarts the stream.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<Observation, TaskError> {
        if let Some(seed) = seed {
            self.rng = Pcg64Mcg::seed_from_u64(derive_seed(seed, u64::MAX));
        }
        let task = self.spec.sampler.sample(&self.spec.grid, &mut self.rng)?;
        Ok(self.reset_to(task))
    }

    /// Starts an episode on a given task (evaluation suites). The task must come from this
    /// env's sampler (both ends on the grid, non-zero gaps); others are clamped onto the grid.
    pub fn reset_to(&mut self, task: Task) -> Observation {
        self.state = Self::initial_state(&self.spec, task);
        self.observe()
    }

    fn initial_state(spec: &EnvSpec, task: Task) -> NavState {
        let grid = &spec.grid;
        let cell = grid.locate_clamped(task.start);
        let values = grid.cell(cell).params();
        let target = grid.cell(grid.locate_clamped(task.goal)).params();
        // Sampled tasks always have non-zero gaps; a hand-made task without one gets unit gaps.
        let objective = Objective::new(values, target).unwrap_or(Objective { target, inv_gap: [1.0; 3] });
        let (fix, goal) = (Fix::new(task.start), Fix::new(task.goal));
        let (distance_km, bearing_to_goal) = fix.range_and_heading(&goal, spec.earth_radius_km);
        let lambda_prime = match spec.reward.mode {
            RewardMode::Shaped => objective.parallel_approach_heading(values, &grid.gradient(cell)),
            _ => None,
        };
        NavState {
            task,
            position: task.start,
            fix,
            goal,
            lambda_prime,
            heading: wrap_angle(task.heading),
            cell,
            values,
            objective,
            f: objective.value(values),
            distance_km,
            bearing_to_goal,
            steps: 0,
            outcome: Outcome::Running,
        }
    }

    /// What the vehicle measures now (no position).
    #[inline]
    pub fn measurement(&self) -> Measurement {
        let s = &self.state;
        Measurement { values: s.values, objective: s.objective, heading: s.heading, steps: s.steps }
    }

    /// The step length, km, that `action` moves (as [`NavEnv::step`] decodes it).
    #[inline]
    pub fn step_km_of(&self, action: [f32; 2]) -> f64 {
        let a1 = if action[1].is_finite() { action[1].clamp(-1.0, 1.0) as f64 } else { 0.0 };
        (a1 + 1.0) * 0.5 * self.spec.max_step_km
    }

    /// The current observation.
    #[inline]
    pub fn observe(&self) -> Observation {
        self.spec.encoder.encode(self.state.values, self.state.objective.target, self.state.heading)
    }

    /// lambda' at the current position.
    #[inline]
    pub fn lambda_prime(&self) -> Option<f64> {
        let s = &self.state;
        match self.spec.reward.mode {
            RewardMode::Shaped => s.lambda_prime,
            _ => s.objective.parallel_approach_heading(s.values, &self.spec.grid.gradient(s.cell)),
        }
    }

    /// F at an arbitrary point (baselines' fitness), `None` off the map.
    #[inline]
    pub fn objective_at(&self, p: LonLat) -> Option<f64> {
        if !self.spec.map.contains(p) {
            return None;
        }
        let grid = &self.spec.grid;
        grid.locate(p).map(|c| self.state.objective.value(grid.cell(c).params()))
    }

    /// The action that turns by `yaw` radians and moves `step_km` (both clamped to the limits).
    pub fn action_for(&self, yaw: f64, step_km: f64) -> [f32; 2] {
        let a0 = (yaw / self.spec.max_yaw).clamp(-1.0, 1.0);
        let a1 = (2.0 * step_km / self.spec.max_step_km - 1.0).clamp(-1.0, 1.0);
        [a0 as f32, a1 as f32]
    }

    /// Applies one action. Components outside [-1, 1] are clamped, non-finite ones read as 0.
    /// Stepping an episode that has ended returns its last state again with zero reward.
    pub fn step(&mut self, action: [f32; 2]) -> Step {
        let spec = &*self.spec;
        let s = self.state;
        if s.outcome != Outcome::Running {
            return Step {
                obs: self.observe(),
                reward: 0.0,
                terminated: s.outcome != Outcome::TimeLimit,
                truncated: s.outcome == Outcome::TimeLimit,
                info: self.info(s.heading, 0.0, s.bearing_to_goal, None),
            };
        }
        let a = action.map(|x| if x.is_finite() { x.clamp(-1.0, 1.0) as f64 } else { 0.0 });
        let heading = wrap_angle(s.heading + a[0] * spec.max_yaw);
        let heading_sin_cos = heading.sin_cos();
        let step_fraction = (a[1] + 1.0) * 0.5;
        let step_km = step_fraction * spec.max_step_km;
        let shaped = spec.reward.mode == RewardMode::Shaped;
        let lambda_prime = if shaped { s.lambda_prime } else { None };
        let bearing_before = s.bearing_to_goal;
        let fix = s.fix.advance(heading_sin_cos, step_km, spec.earth_radius_km);
        let position = fix.pos;
        let cell = if spec.map.contains(position) { spec.grid.locate(position) } else { None };
        let st = &mut self.state;
        st.heading = heading;
        st.steps += 1;
        st.position = position;
        st.fix = fix;
        let f_before = st.f;
        let out_of_map = cell.is_none();
        if let Some(cell) = cell {
            st.cell = cell;
            st.values = spec.grid.cell(cell).params();
            st.f = st.objective.value(st.values);
            // Computed on arrival, so that the neighbours' loads overlap the cell's.
            if shaped {
                st.lambda_prime = st.objective.parallel_approach_heading(st.values, &spec.grid.gradient(cell));
            }
        }
        let (distance_km, bearing) = fix.range_and_heading(&st.goal, spec.earth_radius_km);
        st.distance_km = distance_km;
        st.bearing_to_goal = bearing;
        let success = !out_of_map && st.f < spec.reward.zeta;
        st.outcome = if out_of_map {
            Outcome::OutOfMap
        } else if success {
            Outcome::Success
        } else if st.steps >= spec.max_steps {
            Outcome::TimeLimit
        } else {
            Outcome::Running
        };
        let transition = Transition { f_before, f_after: st.f, heading, lambda_prime, step_fraction, success, out_of_map };
        let r = reward(&spec.reward, &transition);
        let outcome = st.outcome;
        let st = &self.state;
        Step {
            obs: spec.encoder.encode_with_heading(st.values, st.objective.target, heading_sin_cos),
            reward: r,
            terminated: matches!(outcome, Outcome::Success | Outcome::OutOfMap),
            truncated: outcome == Outcome::TimeLimit,
            info: self.info(heading, step_km, bearing_before, lambda_prime),
        }
    }

    fn info(&self, heading: f64, step_km: f64, bearing_to_goal: f64, lambda_prime: Option<f64>) -> StepInfo {
        let s = &self.state;
        StepInfo {
            position: s.position,
            heading,
            step_km,
            bearing_to_goal,
            distance_km: s.distance_km,
            objective: s.f,
            lambda_prime,
            steps: s.steps,
            outcome: s.outcome,
        }
    }
}
