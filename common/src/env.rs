//! The navigation MDP, with a gymnasium-like API: [`NavEnv::reset`] and [`NavEnv::step`].
//!
//! Each step the action `a in [-1, 1]^2` turns the vehicle by `psi = a0 * max_yaw` and moves it
//! `L = (a1 + 1) / 2 * max_step_km` along the great circle of the new heading. Then, in order:
//! - **terminated, failure** (`Outcome::OutOfMap`): the new position is off the map;
//! - **terminated, success** (`Outcome::Success`): F at the new cell is below `zeta`;
//! - **truncated, failure** (`Outcome::TimeLimit`): `max_steps` steps have been taken.
//!
//! Termination masks the TD3 bootstrap; truncation does not. Stepping allocates nothing.
//!
//! In a disturbed world (`[world]`, [`crate::disturbance`]) the vehicle *reads* the static field
//! plus the external field at the time of the step, through its sensor, and is told the goal's
//! values by a survey or a model: its observation, its own objective and everything a map-free
//! method computes come from those. The env itself, the referee, judges by the truth, as in the
//! paper: F, success, the reward and lambda' are of the static field at the vehicle's true cell
//! against the surveyed goal. In the ideal world the reading is the static field and the
//! vehicle's objective is the truth, so nothing changes.

use std::sync::Arc;

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

use crate::config::{ControllerResidual, EnvConfig, RewardConfig, RewardMode, StepReference, YawReference};
use crate::disturbance::{Disturbances, EpisodeDisturbance};
use crate::geo::{Fix, LonLat, wrap_angle};
use crate::gradient_estimate::{GradientEstimate, Memory};
use crate::grid::{CellIndex, Grid};
use crate::objective::Objective;
use crate::observation::{GradientAdvice, Observation, ObservationEncoder, PreviousReading};
use crate::parallel_rule::{ParallelDecision, ParallelRule};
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
    /// What the yaw turns from (`motion.yaw_reference`).
    pub yaw_reference: YawReference,
    /// What the step length scales (`motion.step_reference`).
    pub step_reference: StepReference,
    /// When a residual on the controller acts (`motion.controller_residual`).
    pub controller_residual: ControllerResidual,
    /// The parallel-approach controller the `"controller"` references follow.
    pub parallel: ParallelRule,
    /// With `observation.gradient_estimate`, how the env's estimate forgets
    /// (`baselines.parallel_memory_km` and `parallel_memory_share`, as the controller's).
    pub gradient_memory: Memory,
    /// The disturbed world (`None`: the ideal world, read without error).
    pub disturbances: Option<Arc<Disturbances>>,
}

impl EnvSpec {
    /// The spec of `suite` from `config`, over `grid` (which must cover `map`).
    pub fn new(config: &EnvConfig, suite: &str, grid: Arc<Grid>, map: Bounds, sampler: TaskSampler) -> Self {
        Self {
            suite: suite.to_string(),
            grid,
            map,
            sampler,
            reward: config.reward.clone(),
            encoder: ObservationEncoder::new(&config.observation, config.motion.max_step_km),
            max_steps: config.task.max_steps,
            max_step_km: config.motion.max_step_km,
            max_yaw: config.motion.max_yaw_deg.to_radians(),
            earth_radius_km: config.motion.earth_radius_km,
            yaw_reference: config.motion.yaw_reference,
            step_reference: config.motion.step_reference,
            controller_residual: config.motion.controller_residual,
            parallel: ParallelRule::new(&config.baselines),
            gradient_memory: Memory::of(&config.baselines),
            disturbances: None,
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
#[derive(Clone, Debug)]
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
    /// The field's gradients fitted to this episode's readings (kept only with
    /// `observation.gradient_estimate`; otherwise empty).
    pub estimate: GradientEstimate,
    /// The referee's objective: the true start values against the surveyed goal (`objective`
    /// itself in the ideal world). `f` and `lambda_prime` are of it.
    pub truth: Objective,
    /// The static field's [D, I, B_H] at the current cell (`values` in the ideal world).
    pub true_values: [f64; 3],
    /// The disturbed world's draws and clock (`None` in the ideal world).
    pub disturbance: Option<EpisodeDisturbance>,
    /// The reading before this one and the step commanded since (kept only with
    /// `observation.history`; otherwise the start's reading).
    pub previous: PreviousReading,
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
    /// The standard deviations of [D deg, I deg, B_H nT] over the readings the vehicle took at
    /// its launch point to calibrate (`world.calibration.at_start` with two readings or more):
    /// its own measure of its sensor's noise. `None` without them.
    pub launch_spread: Option<[f64; 3]>,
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
        let static_values = grid.cell(cell).params();
        let surveyed = grid.cell(grid.locate_clamped(task.goal)).params();
        let truth = Objective::or_unit_gaps(static_values, surveyed);
        let (values, objective, disturbance) = match &spec.disturbances {
            None => (static_values, truth, None),
            Some(d) => {
                let mut ep = d.episode_over(&task, Some((spec.map.lon, spec.map.lat)));
                d.calibrate(&mut ep, task.start, grid.cell(cell));
                let values = d.read(&mut ep, task.start, grid.cell(cell));
                (values, d.vehicle_objective(values, d.told_goal(surveyed, task.goal)), Some(ep))
            }
        };
        let (fix, goal) = (Fix::new(task.start), Fix::new(task.goal));
        let (distance_km, bearing_to_goal) = fix.range_and_heading(&goal, spec.earth_radius_km);
        let lambda_prime = match spec.reward.mode {
            RewardMode::Shaped => truth.parallel_approach_heading(static_values, &grid.gradient(cell)),
            _ => None,
        };
        let mut estimate = GradientEstimate::new(spec.gradient_memory);
        if spec.encoder.wants_gradient_advice() {
            estimate.observe(values);
        }
        NavState {
            estimate,
            task,
            position: task.start,
            fix,
            goal,
            lambda_prime,
            heading: wrap_angle(task.heading),
            cell,
            values,
            objective,
            f: truth.value(static_values),
            distance_km,
            bearing_to_goal,
            steps: 0,
            outcome: Outcome::Running,
            truth,
            true_values: static_values,
            disturbance,
            previous: PreviousReading { values, step_km: 0.0 },
        }
    }

    /// What the vehicle measures now (no position).
    #[inline]
    pub fn measurement(&self) -> Measurement {
        let s = &self.state;
        Measurement { values: s.values, objective: s.objective, heading: s.heading, steps: s.steps, launch_spread: self.launch_spread() }
    }

    /// The launch calibration's spread of readings this episode ([`Measurement::launch_spread`]).
    fn launch_spread(&self) -> Option<[f64; 3]> {
        self.state.disturbance.as_ref().and_then(|d| d.launch_spread)
    }

    /// The step length, km, that `action` moves (as [`NavEnv::step`] decodes it).
    #[inline]
    pub fn step_km_of(&self, action: [f32; 2]) -> f64 {
        let r = self.reference();
        self.step_length(self.acting(action, &r)[1], &r)
    }

    /// The action as it acts: clamped to [-1, 1], non-finite components read as 0, and zero
    /// where `motion.controller_residual` leaves the controller alone (every step after its
    /// probes; with `"probe_headings"` also the probes' lengths).
    #[inline]
    fn acting(&self, action: [f32; 2], r: &Reference) -> [f64; 2] {
        let a = action.map(|x| if x.is_finite() { x.clamp(-1.0, 1.0) as f64 } else { 0.0 });
        let probing = r.controller.is_some_and(|c| c.probing);
        match self.spec.controller_residual {
            ControllerResidual::Always => a,
            ControllerResidual::WhileProbing if probing => a,
            ControllerResidual::ProbeHeadings if probing => [a[0], 0.0],
            ControllerResidual::WhileProbing | ControllerResidual::ProbeHeadings => [0.0; 2],
        }
    }

    /// The step length, km, of `a1` in [-1, 1], given the current references.
    #[inline]
    fn step_length(&self, a1: f64, r: &Reference) -> f64 {
        let max = self.spec.max_step_km;
        let absolute = (a1 + 1.0) * 0.5 * max;
        match self.spec.step_reference {
            StepReference::Absolute => absolute,
            StepReference::Advice => r.advised_length().map_or(absolute, |advised| ((a1 + 1.0) * advised).min(max)),
            StepReference::Controller => r.controller.map_or(absolute, |c| (c.step_km + a1 * 0.5 * max).clamp(0.0, max)),
        }
    }

    /// What the action is relative to now: the gradient estimate's advice and, with a
    /// `"controller"` reference, the parallel-approach controller's decision.
    #[inline]
    fn reference(&self) -> Reference {
        let spec = &self.spec;
        let advice = self.gradient_advice();
        let wants_controller = spec.yaw_reference == YawReference::Controller || spec.step_reference == StepReference::Controller;
        let controller = (wants_controller && spec.encoder.wants_gradient_advice()).then(|| {
            let s = &self.state;
            // The controller as the baseline flies it, its probes lengthened by the launch
            // calibration's spread where `baselines.parallel_probe_km_per_nt` asks.
            let rule = spec.parallel.for_launch_spread(self.launch_spread());
            rule.decide(&s.estimate, &s.objective, s.values, s.heading, spec.max_yaw)
        });
        Reference { advice, controller }
    }

    /// The current observation.
    #[inline]
    pub fn observe(&self) -> Observation {
        self.encode(self.state.heading.sin_cos())
    }

    /// The observation of the current state with the heading's `(sin, cos)`: the gradient
    /// estimate's advice or the previous reading appended where the encoder wants them.
    #[inline]
    fn encode(&self, heading_sin_cos: (f64, f64)) -> Observation {
        let (s, encoder) = (&self.state, &self.spec.encoder);
        if encoder.wants_gradient_advice() {
            encoder.encode_advised(s.values, s.objective.target, heading_sin_cos, &self.gradient_advice())
        } else if encoder.wants_history() {
            encoder.encode_with_history(s.values, s.objective.target, heading_sin_cos, &s.previous)
        } else {
            encoder.encode_with_heading(s.values, s.objective.target, heading_sin_cos)
        }
    }

    /// The gradient estimate's advice at the current reading (empty unless
    /// `observation.gradient_estimate`).
    #[inline]
    pub fn gradient_advice(&self) -> GradientAdvice {
        let s = &self.state;
        if !self.spec.encoder.wants_gradient_advice() {
            return GradientAdvice::default();
        }
        let step_km = s.estimate.gradient().and_then(|g| s.objective.gauss_newton_step(s.values, &g));
        GradientAdvice { step_km, path_km: s.estimate.path_km() }
    }

    /// lambda' at the current position.
    #[inline]
    pub fn lambda_prime(&self) -> Option<f64> {
        let s = &self.state;
        match self.spec.reward.mode {
            RewardMode::Shaped => s.lambda_prime,
            _ => s.truth.parallel_approach_heading(s.true_values, &self.spec.grid.gradient(s.cell)),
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

    /// The direction the yaw turns from: the heading, or (`motion.yaw_reference = "advice"`)
    /// the gradient estimate's advised direction once there is one, or (`"controller"`) the
    /// heading the parallel-approach controller would fly.
    #[inline]
    fn yaw_origin(&self, r: &Reference) -> f64 {
        let heading = self.state.heading;
        let origin = match self.spec.yaw_reference {
            YawReference::Heading => None,
            YawReference::Advice => r.advice.step_km.map(|[dx, dy]| dy.atan2(dx)),
            YawReference::Controller => r.controller.map(|c| heading + c.yaw),
        };
        origin.unwrap_or(heading)
    }

    /// The largest turn `a0 = ±1` asks for from the yaw origin: `max_yaw` from the heading, or
    /// half a circle from the advice (so that every heading can be asked for).
    #[inline]
    fn yaw_span(&self) -> f64 {
        match self.spec.yaw_reference {
            YawReference::Heading => self.spec.max_yaw,
            YawReference::Advice | YawReference::Controller => std::f64::consts::PI,
        }
    }

    /// The heading an action's `a0` (in [-1, 1]) steers to with `motion.yaw_reference =
    /// "advice"` or `"controller"`: `a0` times half a circle from the reference direction, the
    /// turn from the heading limited to `max_yaw`.
    #[inline]
    fn heading_after(&self, a0: f64, r: &Reference) -> f64 {
        let (heading, max_yaw) = (self.state.heading, self.spec.max_yaw);
        let wanted = self.yaw_origin(r) + a0 * self.yaw_span();
        wrap_angle(heading + wrap_angle(wanted - heading).clamp(-max_yaw, max_yaw))
    }

    /// The action that turns by `yaw` radians from the heading and moves `step_km` (both
    /// clamped to the limits), whatever the yaw reference. Where `motion.controller_residual`
    /// leaves the controller alone, [`NavEnv::step`] ignores what it asks.
    pub fn action_for(&self, yaw: f64, step_km: f64) -> [f32; 2] {
        let r = self.reference();
        let max = self.spec.max_step_km;
        let yaw = wrap_angle(self.state.heading + yaw.clamp(-self.spec.max_yaw, self.spec.max_yaw) - self.yaw_origin(&r));
        let a0 = (yaw / self.yaw_span()).clamp(-1.0, 1.0);
        let step_km = step_km.clamp(0.0, max);
        let absolute = 2.0 * step_km / max - 1.0;
        let a1 = match self.spec.step_reference {
            StepReference::Absolute => absolute,
            StepReference::Advice => match r.advised_length() {
                Some(advised) if advised > 0.0 => step_km / advised - 1.0,
                _ => absolute,
            },
            StepReference::Controller => r.controller.map_or(absolute, |c| (step_km - c.step_km) / (0.5 * max)),
        };
        [a0 as f32, a1.clamp(-1.0, 1.0) as f32]
    }

    /// Applies one action. Components outside [-1, 1] are clamped, non-finite ones read as 0.
    /// Stepping an episode that has ended returns its last state again with zero reward.
    pub fn step(&mut self, action: [f32; 2]) -> Step {
        let spec = &*self.spec;
        let s = &self.state;
        if s.outcome != Outcome::Running {
            return Step {
                obs: self.observe(),
                reward: 0.0,
                terminated: s.outcome != Outcome::TimeLimit,
                truncated: s.outcome == Outcome::TimeLimit,
                info: self.info(s.heading, 0.0, s.bearing_to_goal, None),
            };
        }
        // Computed once for both action components (empty without the gradient estimate).
        let r = self.reference();
        let a = self.acting(action, &r);
        let heading = match spec.yaw_reference {
            YawReference::Heading => wrap_angle(s.heading + a[0] * spec.max_yaw),
            YawReference::Advice | YawReference::Controller => self.heading_after(a[0], &r),
        };
        let heading_sin_cos = heading.sin_cos();
        let step_km = self.step_length(a[1], &r);
        let step_fraction = step_km / spec.max_step_km;
        let shaped = spec.reward.mode == RewardMode::Shaped;
        let lambda_prime = if shaped { s.lambda_prime } else { None };
        let bearing_before = s.bearing_to_goal;
        // The track flown: in a disturbed world the heading reference's error turns it and the
        // drift scales it; what dead-reckons keeps the commanded heading and length.
        let (track, flown_km) = match (&spec.disturbances, &s.disturbance) {
            (Some(d), Some(ep)) => d.flown(ep, heading, step_km),
            _ => (heading, step_km),
        };
        let track_sin_cos = match (&spec.disturbances, &s.disturbance) {
            (Some(d), Some(ep)) if track != heading => d.track_sin_cos(ep, heading_sin_cos),
            _ => heading_sin_cos,
        };
        let fix = s.fix.advance(track_sin_cos, flown_km, spec.earth_radius_km);
        if let (Some(d), Some(ep)) = (&spec.disturbances, &s.disturbance) {
            d.prefetch_reading(ep, flown_km, &fix);
        }
        let position = fix.pos;
        let cell = if spec.map.contains(position) { spec.grid.locate(position) } else { None };
        let st = &mut self.state;
        st.heading = heading;
        st.steps += 1;
        st.position = position;
        st.fix = fix;
        let f_before = st.f;
        let out_of_map = cell.is_none();
        let advised = spec.encoder.wants_gradient_advice();
        if advised {
            st.estimate.moved(heading, step_km);
        }
        if spec.encoder.wants_history() {
            st.previous = PreviousReading { values: st.values, step_km };
        }
        if let Some(cell) = cell {
            st.cell = cell;
            let static_values = spec.grid.cell(cell).params();
            // Computed on arrival, so that the neighbours' loads overlap the cell's (and, in a
            // disturbed world, the reading's arithmetic).
            if shaped {
                st.lambda_prime = st.truth.parallel_approach_heading(static_values, &spec.grid.gradient(cell));
            }
            st.values = match (&spec.disturbances, &mut st.disturbance) {
                (Some(d), Some(ep)) => {
                    d.advance(ep, flown_km);
                    d.read_at(ep, &fix, spec.grid.cell(cell))
                }
                _ => static_values,
            };
            st.true_values = static_values;
            st.f = st.truth.value(static_values);
            if advised {
                st.estimate.observe(st.values);
                st.estimate.scale_memory_to_goal(&st.objective, st.values);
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
        let transition = Transition { f_before, f_after: st.f, heading, lambda_prime, step_fraction, step_km, success, out_of_map };
        let r = reward(&spec.reward, &transition);
        let outcome = st.outcome;
        let obs = self.encode(heading_sin_cos);
        Step {
            obs,
            reward: r,
            terminated: matches!(outcome, Outcome::Success | Outcome::OutOfMap),
            truncated: outcome == Outcome::TimeLimit,
            info: self.info(track, flown_km, bearing_before, lambda_prime),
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

/// What an action is relative to at one reading (see [`NavEnv::step`]).
#[derive(Clone, Copy, Debug)]
struct Reference {
    advice: GradientAdvice,
    /// The parallel-approach controller's decision (with a `"controller"` reference only).
    controller: Option<ParallelDecision>,
}

impl Reference {
    /// The advised (Gauss-Newton) step's length, km, once there is an estimate.
    fn advised_length(&self) -> Option<f64> {
        self.advice.step_km.map(|[dx, dy]| dx.hypot(dy))
    }
}
