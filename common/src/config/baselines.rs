//! `[baselines]`: the bionic navigation methods (PSO, AFSA, DE, GA) and the map-free
//! parallel-approach controller.

use serde::{Deserialize, Serialize};

use super::ConfigError;
use super::load::toml_value;

/// `[baselines]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct BaselinesConfig {
    /// What the bionic methods sense: `"map_free"`, F only where the vehicle is, every fitness
    /// evaluation a real move (the paper's methods); or `"map_lookahead"`, F from the field map
    /// at candidate positions one step ahead (an upper bound of what a map buys).
    pub sensing: Sensing,
    /// Map-free only: a flown candidate's fitness, `"change"` (`ln(F on arrival / F before the
    /// flight)`: how far, relatively, that heading descended, wherever it was tried) or
    /// `"value"` (F on arrival).
    pub trial_fitness: TrialFitness,
    /// Map-free only: the length of a flown candidate, `"fixed"` (`step_km` always, as the
    /// paper describes its baselines) or `"by_f"` (`step_km * sqrt(F / F at the start)`, within
    /// `step_km / 50 ..= step_km`: F is quadratic in the parameters' gaps, so its square root
    /// falls like the remaining distance, and the steps with it).
    pub trial_step: TrialStep,
    /// Map-free, `trial_step = "by_f"`: the shortest flight, km. About a grid cell (0.01
    /// degrees, 1.1 km): a shorter one often stays in its cell and sees no change of F.
    pub trial_min_step_km: f64,
    /// Map-free only: the search starts afresh (a new population, memories forgotten) once F
    /// has fallen to this fraction of F where the running search started (0: never). A heading's
    /// remembered fitness was earned where it was tried; on a quadratic bowl 0.25 means the
    /// remaining distance has halved since then.
    pub trial_renew: f64,
    /// Map-free only: a candidate whose flight raised F is flown back (after turning in place
    /// as far as the yaw limit needs), so the next starts where it did and the vehicle keeps
    /// only the moves that descended. `false`: every candidate is flown on from where the last
    /// one ended.
    pub trial_return: bool,
    /// The step length every method moves per step, km (with `trial_step = "by_f"`, the
    /// longest).
    pub step_km: f64,
    /// F evaluations per step, the same for every method (`map_lookahead` only: map-free, every
    /// evaluation is a step).
    pub evaluations_per_step: u64,
    /// Particles, individuals or fish.
    pub population: usize,
    /// Seed of the searches (mixed with the task and the step number).
    pub seed: u64,
    /// AFSA: how far a fish sees, in units of the yaw limit (the search interval is [-1, 1]).
    pub afsa_visual: f64,
    /// AFSA: the longest move of a fish, same units.
    pub afsa_step: f64,
    /// AFSA: the crowding factor delta (a place seen by this fraction of the school is crowded).
    pub afsa_crowding: f64,
    /// AFSA: random tries of the prey behaviour.
    pub afsa_try_number: usize,
    /// Parallel-approach controller: the length of each of its two probing steps, km.
    pub parallel_probe_km: f64,
    /// Parallel-approach controller: if positive, its probing steps are at least this many km
    /// per nT of the standard deviation of B_H over the launch calibration's readings
    /// (`world.calibration.at_start` with two readings or more; nothing without them), so that
    /// a noisier sensor probes farther (0, the default: `parallel_probe_km` always;
    /// docs/baselines.md). Not the paper's.
    pub parallel_probe_km_per_nt: f64,
    /// Parallel-approach controller: its gradient fit forgets a reading over this much path, km
    /// (weight 1/e).
    pub parallel_memory_km: f64,
    /// Parallel-approach controller: if positive, its fit's memory is this share of the
    /// distance to the goal that the fit predicts (its Gauss-Newton step), within
    /// `parallel_memory_min_km` ..= `parallel_memory_km`, set at every reading: a plane over the
    /// last few kilometres near the goal, where small-scale anomalies bend the field within a
    /// few steps, and over a long path far from it (0, the default: `parallel_memory_km`
    /// always). Not the paper's.
    pub parallel_memory_share: f64,
    /// Parallel-approach controller: with `parallel_memory_share`, the shortest memory its fit
    /// is given, km (1, the default: about a grid cell). Near the goal a noisy sensor's
    /// readings over a kilometre or so make a plane of noise; a longer minimum averages them
    /// (docs/baselines.md). Not the paper's.
    pub parallel_memory_min_km: f64,
    /// Parallel-approach controller: a step is at most this many times the path flown so far
    /// (and at least `parallel_probe_km`), so it never extrapolates its fit far beyond its base.
    pub parallel_trust: f64,
    /// Parallel-approach controller: what it does when the direction of its Gauss-Newton step
    /// lies beyond the yaw limit (`motion.max_yaw_deg`): `"in_place"`, turn by the limit with a
    /// step of length zero (as the straight-line oracle does), or `"flying"`, turn by the limit
    /// and fly the step's projection on the new heading (`L cos(excess)`, zero only for a
    /// direction straight behind). A turn in place costs a step of the episode's budget and
    /// moves nothing. Not the paper's.
    pub parallel_wide_turn: WideTurn,
    /// Parallel-approach controller: when its descent stalls (F, as read, has not fallen below
    /// 0.9 of its best for `parallel_search_stall_steps` steps), fly an outward spiral around
    /// the best point, `parallel_search_spacing_km` between turns, until a reading falls below
    /// `parallel_search_found` of that best (half, by default); then descend again from there
    /// with a fresh fit. Not the paper's; off by default.
    pub parallel_search: bool,
    /// Parallel-approach controller: steps without a 10% fall of F that make a stall
    /// (`parallel_search` only).
    pub parallel_search_stall_steps: u32,
    /// Parallel-approach controller, `--policy P+search` and a chain's stages (`A>B`): if
    /// positive, a stall test shortened by the sensor's noise that the launch calibration
    /// measured: with a B_H spread of s nT, a stall is this many nT-steps over s steps without
    /// progress (at least `parallel_search_stall_min_steps`, 1 by default), never more than
    /// `parallel_search_stall_steps`. A noisier sensor's descent meets its traps sooner and
    /// hides its progress longer, so the next stage takes over sooner. Without a spread (no
    /// `world.calibration.at_start`, or one reading) it has no effect. 0, the default: off. Not
    /// the paper's.
    pub parallel_search_stall_nt_steps: f64,
    /// With `parallel_search_stall_nt_steps`: the shortest stall test the noise makes, steps
    /// (1, the default). Above 1, the rule lengthens a quiet sensor's test instead of only
    /// shortening a noisy one's: with `parallel_search_stall_steps = 35`,
    /// `parallel_search_stall_nt_steps = 60` and this at 25, a B_H spread of 1 nT (L1) waits
    /// 35 readings and one of 2.4 nT or more (L2's 5 nT, L3's 15) 25. At most
    /// `parallel_search_stall_steps`. Not the paper's.
    pub parallel_search_stall_min_steps: u32,
    /// Parallel-approach controller, `--policy P+search` and a chain's stages (`A>B`): if
    /// positive, the stall test counts only while the field read is within this many nT of the
    /// goal's (the length of the difference of their vectors, [`Objective::field_distance_nt`]);
    /// farther out the descent goes on whatever F does, and its count of readings without
    /// progress starts again. A search's jumps and a chain's handover are for the traps near a
    /// goal; on a long task they would spend the steps its descent needs. 0, the default: off
    /// (every reading counts). Not the paper's.
    ///
    /// [`Objective::field_distance_nt`]: crate::objective::Objective::field_distance_nt
    pub parallel_search_stall_within_nt: f64,
    /// Parallel-approach controller, `--policy P+search` and a chain's stages (`A>B`): if
    /// positive, when the launch calibration's B_H spread is above this many nT the stall test
    /// finds a stall at the first reading it watches: a chain's stage hands over before its
    /// first step, a search begins at once. A sensor that noisy makes a descent of F, read
    /// without a map, worse than a learned policy's course (docs/disturbed-world.md). Without a
    /// spread (no `world.calibration.at_start`, or one reading) it has no effect. 0, the
    /// default: off. Not the paper's.
    pub parallel_search_stall_at_once_above_nt: f64,
    /// Parallel-approach controller, `--policy P+search` and a chain's stages (`A>B`): if
    /// positive, when the launch calibration's B_H spread is above this many nT the stall test
    /// never finds a stall: a chain's stage flies to the episode's end, a search never begins.
    /// Without a spread it has no effect. 0, the default: off. Not the paper's.
    pub parallel_search_stall_never_above_nt: f64,
    /// Parallel-approach controller: the search spiral's spacing between turns and between its
    /// waypoints, km (`parallel_search` only).
    pub parallel_search_spacing_km: f64,
    /// Parallel-approach controller and `--policy P+search`: the search reads F as the mean of
    /// this many last readings (1-64), at the mean of their dead-reckoned places (1: each
    /// reading itself, the default).
    pub parallel_search_window: u32,
    /// Parallel-approach controller and `--policy P+search`: a reading below this share of the
    /// best F the spiral began with ends the search (0.5, the default: half; within 0..=1).
    pub parallel_search_found: f64,
    /// Parallel-approach controller and `--policy P+search`: if positive, a stall is followed
    /// not by the spiral but by a jump of this many km from the best reading, each stall in a
    /// new direction, and a fresh descent from where it lands (0, the default: the spiral).
    pub parallel_search_jump_km: f64,
    /// Parallel-approach controller and `--policy P+search`, with a jump: where each jump
    /// starts, `"trap"` (the best reading of the descent that stalled, the default) or `"best"`
    /// (the lowest F this search has read, wherever it was: the vehicle flies back towards it and
    /// on past it, in a new direction each time; monotonic basin hopping) or `"episode"` (as
    /// `"best"`, counting in a chain `A>B` the readings of the stages before it too). Not the
    /// paper's.
    pub parallel_search_jump_from: JumpFrom,
    /// `--policy P+search` taking over in a chain (`A>B+search`), with a jump: `true` jumps at
    /// its first reading, since the stage before it has just stalled there, instead of
    /// descending afresh until its own stall test fires (`false`, the default). Not the paper's.
    pub parallel_search_jump_on_take_over: bool,
    /// Map-matching navigator: particles of its filter.
    pub map_matching_particles: usize,
    /// Map-matching navigator: how well it knows its launch point, km (1 sigma).
    pub map_matching_start_sigma_km: f64,
    /// Map-matching navigator: the reading's error it expects beyond its offset, nT per
    /// component (1 sigma): the sensor's noise, the map's error, what the offset misses.
    pub map_matching_reading_sigma_nt: f64,
    /// Map-matching navigator: its prior on the reading's slowly varying offset from the map
    /// (daily variation, storm, sensor bias), nT per component (1 sigma).
    pub map_matching_offset_sigma_nt: f64,
    /// Map-matching navigator: how far that offset may wander, nT per square root of a km flown.
    pub map_matching_offset_walk_nt: f64,
    /// Map-matching navigator: its prior on the heading reference's bias, degrees (1 sigma).
    pub map_matching_heading_sigma_deg: f64,
    /// Map-matching navigator: its prior on the dead-reckoning scale error (1 sigma, a fraction).
    pub map_matching_scale_sigma: f64,
    /// Map-matching navigator: the particles' diffusion per step, km (1 sigma).
    pub map_matching_diffusion_km: f64,
}

impl Default for BaselinesConfig {
    fn default() -> Self {
        Self {
            sensing: Sensing::MapFree,
            trial_fitness: TrialFitness::Change,
            trial_step: TrialStep::Fixed,
            trial_min_step_km: 1.0,
            trial_renew: 0.25,
            trial_return: true,
            step_km: 5.0,
            evaluations_per_step: 200,
            population: 20,
            seed: 0,
            afsa_visual: 0.3,
            afsa_step: 0.1,
            afsa_crowding: 0.618,
            afsa_try_number: 5,
            parallel_probe_km: 1.0,
            parallel_probe_km_per_nt: 0.0,
            parallel_memory_km: 100.0,
            parallel_memory_share: 0.0,
            parallel_memory_min_km: 1.0,
            parallel_trust: 0.2,
            parallel_wide_turn: WideTurn::InPlace,
            parallel_search: false,
            parallel_search_stall_steps: 45,
            parallel_search_stall_nt_steps: 0.0,
            parallel_search_stall_min_steps: 1,
            parallel_search_stall_within_nt: 0.0,
            parallel_search_stall_at_once_above_nt: 0.0,
            parallel_search_stall_never_above_nt: 0.0,
            parallel_search_spacing_km: 6.0,
            parallel_search_window: 1,
            parallel_search_found: 0.5,
            parallel_search_jump_km: 0.0,
            parallel_search_jump_from: JumpFrom::Trap,
            parallel_search_jump_on_take_over: false,
            map_matching_particles: 1000,
            map_matching_start_sigma_km: 1.0,
            map_matching_reading_sigma_nt: 15.0,
            map_matching_offset_sigma_nt: 60.0,
            map_matching_offset_walk_nt: 3.0,
            map_matching_heading_sigma_deg: 1.0,
            map_matching_scale_sigma: 0.01,
            map_matching_diffusion_km: 0.2,
        }
    }
}

/// What the bionic methods sense (`baselines.sensing`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Sensing {
    /// F where the vehicle is; every fitness evaluation of a candidate heading is flown.
    #[default]
    MapFree,
    /// F from the field map at each candidate position one step ahead.
    MapLookahead,
}

/// A flown candidate's fitness (`baselines.trial_fitness`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum TrialFitness {
    /// `ln(F after / F before)` of the flight.
    #[default]
    Change,
    /// F after the flight.
    Value,
}

/// A flown candidate's length (`baselines.trial_step`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum TrialStep {
    /// `step_km`.
    #[default]
    Fixed,
    /// `step_km * sqrt(F / F at the start)`, within `trial_min_step_km ..= step_km`.
    ByF,
}

/// What the parallel-approach controller does with a turn beyond the yaw limit
/// (`baselines.parallel_wide_turn`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum WideTurn {
    /// Turn by the limit in place: a step of length zero.
    #[default]
    InPlace,
    /// Turn by the limit and fly the step's projection on the new heading. Not the paper's.
    Flying,
}

/// Where the stall search's jumps start (`baselines.parallel_search_jump_from`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum JumpFrom {
    /// The best reading of the descent that stalled.
    #[default]
    Trap,
    /// The lowest F this search has read: in the whole episode for a policy alone, since its
    /// stage took over in a chain (`A>B`). Not the paper's.
    Best,
    /// The lowest F read so far in the episode, by this search or, in a chain, by the stages
    /// before it (what each stage hands on as it hands over). Not the paper's.
    Episode,
}

impl BaselinesConfig {
    /// These keys with `keys` laid over them: `key=value` pairs separated by commas, each key a
    /// field of `[baselines]` and each value TOML (`parallel_trust=0.03,parallel_search=true`),
    /// the result validated as the config's own section is.
    pub fn with_keys(&self, keys: &str, max_step_km: f64) -> Result<Self, ConfigError> {
        let invalid = |m: String| ConfigError::Invalid(m);
        let mut table = toml::Table::try_from(self).map_err(|e| invalid(format!("[baselines]: {e}")))?;
        for item in keys.split(',').map(str::trim).filter(|i| !i.is_empty()) {
            let (key, value) = item.split_once('=').ok_or_else(|| invalid(format!("baselines key {item:?}: expected key=value")))?;
            let key = key.trim();
            if !table.contains_key(key) {
                return Err(invalid(format!("unknown baselines key {key:?} (see docs/config.md, [baselines])")));
            }
            let value =
                toml_value(value.trim()).ok_or_else(|| invalid(format!("baselines.{key}: {:?} is not a TOML value", value.trim())))?;
            table.insert(key.to_string(), value);
        }
        let out: Self =
            toml::Value::Table(table).try_into().map_err(|e: toml::de::Error| invalid(format!("baselines keys {keys:?}: {e}")))?;
        out.validate(max_step_km)?;
        Ok(out)
    }

    pub fn validate(&self, max_step_km: f64) -> Result<(), ConfigError> {
        if !(self.step_km > 0.0 && self.step_km <= max_step_km) {
            return Err(ConfigError::Invalid(format!(
                "baselines.step_km must be within 0..=motion.max_step_km ({max_step_km}), got {}",
                self.step_km
            )));
        }
        if self.population < 2 || self.population > 1000 {
            return Err(ConfigError::Invalid(format!("baselines.population must be 2..=1000, got {}", self.population)));
        }
        if self.evaluations_per_step < self.population as u64 || self.evaluations_per_step > 1_000_000 {
            return Err(ConfigError::Invalid(format!(
                "baselines.evaluations_per_step must be at least baselines.population ({}) and at most 10^6, got {}",
                self.population, self.evaluations_per_step
            )));
        }
        let in_range = [self.afsa_visual, self.afsa_step].iter().all(|v| v.is_finite() && *v > 0.0 && *v <= 2.0)
            && self.afsa_crowding > 0.0
            && self.afsa_crowding <= 1.0;
        if !in_range || self.afsa_try_number == 0 {
            return Err(ConfigError::Invalid(
                "baselines.afsa_visual and afsa_step must be within 0..=2, afsa_crowding within 0..=1, afsa_try_number positive".into(),
            ));
        }
        if !(self.parallel_probe_km > 0.0 && self.parallel_probe_km <= max_step_km) {
            return Err(ConfigError::Invalid(format!(
                "baselines.parallel_probe_km must be within 0..=motion.max_step_km ({max_step_km}), got {}",
                self.parallel_probe_km
            )));
        }
        if !(self.parallel_memory_share >= 0.0 && self.parallel_memory_share <= 100.0) {
            return Err(ConfigError::Invalid(format!(
                "baselines.parallel_memory_share must be within 0..=100 (0: off), got {}",
                self.parallel_memory_share
            )));
        }
        if !(self.parallel_memory_km > 0.0 && self.parallel_memory_km.is_finite()) {
            return Err(ConfigError::Invalid(format!(
                "baselines.parallel_memory_km must be positive and finite, got {}",
                self.parallel_memory_km
            )));
        }
        off_or_positive("parallel_probe_km_per_nt", self.parallel_probe_km_per_nt)?;
        if !(self.parallel_memory_min_km > 0.0 && self.parallel_memory_min_km <= self.parallel_memory_km) {
            return Err(ConfigError::Invalid(format!(
                "baselines.parallel_memory_min_km must be positive and at most baselines.parallel_memory_km ({}), got {}",
                self.parallel_memory_km, self.parallel_memory_min_km
            )));
        }
        if !(self.trial_min_step_km > 0.0 && self.trial_min_step_km <= self.step_km) {
            return Err(ConfigError::Invalid(format!(
                "baselines.trial_min_step_km must be within 0..=baselines.step_km ({}), got {}",
                self.step_km, self.trial_min_step_km
            )));
        }
        if !(0.0..1.0).contains(&self.trial_renew) {
            return Err(ConfigError::Invalid(format!("baselines.trial_renew must be within 0..1 (0: never), got {}", self.trial_renew)));
        }
        if !(self.parallel_trust > 0.0 && self.parallel_trust.is_finite()) {
            return Err(ConfigError::Invalid(format!("baselines.parallel_trust must be positive and finite, got {}", self.parallel_trust)));
        }
        if !(1..=1000).contains(&self.parallel_search_stall_steps) {
            return Err(ConfigError::Invalid(format!(
                "baselines.parallel_search_stall_steps must be 1..=1000, got {}",
                self.parallel_search_stall_steps
            )));
        }
        off_or_positive("parallel_search_stall_nt_steps", self.parallel_search_stall_nt_steps)?;
        off_or_positive("parallel_search_stall_within_nt", self.parallel_search_stall_within_nt)?;
        off_or_positive("parallel_search_stall_at_once_above_nt", self.parallel_search_stall_at_once_above_nt)?;
        off_or_positive("parallel_search_stall_never_above_nt", self.parallel_search_stall_never_above_nt)?;
        if !(1..=self.parallel_search_stall_steps).contains(&self.parallel_search_stall_min_steps) {
            return Err(ConfigError::Invalid(format!(
                "baselines.parallel_search_stall_min_steps must be within 1..=baselines.parallel_search_stall_steps ({}), got {}",
                self.parallel_search_stall_steps, self.parallel_search_stall_min_steps
            )));
        }
        if !(self.parallel_search_spacing_km > 0.0 && self.parallel_search_spacing_km <= max_step_km) {
            return Err(ConfigError::Invalid(format!(
                "baselines.parallel_search_spacing_km must be within 0..=motion.max_step_km ({max_step_km}), got {}",
                self.parallel_search_spacing_km
            )));
        }
        if !(1..=64).contains(&self.parallel_search_window) {
            return Err(ConfigError::Invalid(format!(
                "baselines.parallel_search_window must be 1..=64, got {}",
                self.parallel_search_window
            )));
        }
        if !(self.parallel_search_found > 0.0 && self.parallel_search_found <= 1.0) {
            return Err(ConfigError::Invalid(format!(
                "baselines.parallel_search_found must be within 0..=1 (a share of the best), got {}",
                self.parallel_search_found
            )));
        }
        if !(self.parallel_search_jump_km >= 0.0 && self.parallel_search_jump_km <= 500.0) {
            return Err(ConfigError::Invalid(format!(
                "baselines.parallel_search_jump_km must be within 0..=500 (0: the spiral), got {}",
                self.parallel_search_jump_km
            )));
        }
        if !(10..=100_000).contains(&self.map_matching_particles) {
            return Err(ConfigError::Invalid(format!(
                "baselines.map_matching_particles must be 10..=100000, got {}",
                self.map_matching_particles
            )));
        }
        for (key, v) in [
            ("map_matching_start_sigma_km", self.map_matching_start_sigma_km),
            ("map_matching_offset_sigma_nt", self.map_matching_offset_sigma_nt),
            ("map_matching_offset_walk_nt", self.map_matching_offset_walk_nt),
            ("map_matching_heading_sigma_deg", self.map_matching_heading_sigma_deg),
            ("map_matching_scale_sigma", self.map_matching_scale_sigma),
            ("map_matching_diffusion_km", self.map_matching_diffusion_km),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ConfigError::Invalid(format!("baselines.{key} must be >= 0 and finite, got {v}")));
            }
        }
        if !(self.map_matching_reading_sigma_nt.is_finite() && self.map_matching_reading_sigma_nt > 0.0) {
            return Err(ConfigError::Invalid(format!(
                "baselines.map_matching_reading_sigma_nt must be > 0, got {}",
                self.map_matching_reading_sigma_nt
            )));
        }
        Ok(())
    }
}

/// `baselines.<key>`, a setting that is 0 (off) or positive and finite.
fn off_or_positive(key: &str, value: f64) -> Result<(), ConfigError> {
    if value >= 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::Invalid(format!("baselines.{key} must be 0 (off) or positive and finite, got {value}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_in_a_policy_name_are_laid_over_the_section_and_checked_as_it_is() {
        let b = BaselinesConfig::default();
        let set = b.with_keys("parallel_trust=0.03, parallel_search=true", 50.0).unwrap();
        assert_eq!((set.parallel_trust, set.parallel_search), (0.03, true));
        assert_eq!(BaselinesConfig { parallel_trust: b.parallel_trust, parallel_search: b.parallel_search, ..set }, b);
        assert_eq!(b.with_keys("", 50.0).unwrap(), b);
        for (keys, named) in [
            ("parallel_trusst=0.03", "parallel_trusst"),
            ("parallel_trust", "expected key=value"),
            ("parallel_trust=abc", "not a TOML value"),
            ("parallel_trust=\"0.03\"", "parallel_trust"),
            ("parallel_trust=-1.0", "parallel_trust"),
            ("parallel_probe_km=60.0", "parallel_probe_km"),
        ] {
            let err = b.with_keys(keys, 50.0).unwrap_err().to_string();
            assert!(err.contains(named), "{keys}: {err}");
        }
    }
}
