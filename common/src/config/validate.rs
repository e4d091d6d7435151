//! The checks serde's types cannot make: ranges, names that must exist, keys that only make
//! sense together. Each error names the key.

use super::{Config, ConfigError, ControllerResidual, EnvConfig, ObservationMode, RESERVED_SUITES, StepReference, YawReference};

impl Config {
    /// Checks every value that serde's types cannot: the world's sections
    /// ([`EnvConfig::validate`]), then the rest.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.env().validate()?;
        self.validate_td3()?;
        self.validate_train()?;
        let regions: Vec<&str> = self.map.regions.keys().map(String::as_str).collect();
        self.system.validate(&regions)?;
        let a = &self.system.ablations;
        if a.contains(&self.reward.mode) || (1..a.len()).any(|i| a[..i].contains(&a[i])) {
            return bad(format!("system.ablations {a:?} must not repeat a reward or contain reward.mode ({:?})", self.reward.mode));
        }
        self.transport.validate()?;
        self.distill.validate()?;
        self.report.validate()?;
        self.dqn.validate()
    }

    /// `[td3]`: rates, noises, sizes.
    fn validate_td3(&self) -> Result<(), ConfigError> {
        let t = &self.td3;
        for (name, v) in [("learning_rate", t.learning_rate), ("actor_learning_rate", t.actor_lr()), ("gamma", t.gamma), ("tau", t.tau)] {
            if !(v > 0.0 && v <= 1.0) {
                return bad(format!("td3.{name} must be within (0, 1], got {v}"));
            }
        }
        for (name, v) in [
            ("policy_noise", t.policy_noise),
            ("noise_clip", t.noise_clip),
            ("exploration_noise", t.exploration_noise),
            ("preactivation_l2", t.preactivation_l2),
            ("zero_action_alpha", t.zero_action_alpha),
        ] {
            if !(0.0..=10.0).contains(&v) {
                return bad(format!("td3.{name} must be within [0, 10], got {v}"));
            }
        }
        if t.batch_size == 0 || t.buffer_size < t.batch_size {
            return bad(format!("td3: need 0 < batch_size <= buffer_size, got {} and {}", t.batch_size, t.buffer_size));
        }
        if t.policy_frequency == 0 || t.updates_per_step == 0 || t.hidden.contains(&0) {
            return bad("td3.policy_frequency, td3.updates_per_step and td3.hidden must be positive".into());
        }
        Ok(())
    }

    /// `[train]`: schedules, evaluation, selection.
    fn validate_train(&self) -> Result<(), ConfigError> {
        let tr = &self.train;
        if tr.log_every == 0 || tr.checkpoint_every == 0 || tr.keep_checkpoints == 0 || tr.success_window == 0 {
            return bad("train.log_every, train.checkpoint_every, train.keep_checkpoints and train.success_window must be positive".into());
        }
        if !(tr.lost_f == 0.0 || tr.lost_f > 3.0) || !tr.lost_f.is_finite() {
            return bad(format!("train.lost_f must be 0 (off) or above 3 (F at the start), got {}", tr.lost_f));
        }
        if tr.eval_every > 0 && tr.eval_tasks == 0 {
            return bad("train.eval_tasks must be positive when train.eval_every is".into());
        }
        if let Some(r) = tr.eval_regions.iter().find(|r| !self.map.regions.contains_key(*r)) {
            return bad(format!("train.eval_regions: {r:?} is not a region of map.regions"));
        }
        if let Some(r) = tr.task_regions.iter().find(|r| !self.map.regions.contains_key(*r)) {
            return bad(format!("train.task_regions: {r:?} is not a region of map.regions"));
        }
        let levels = &tr.world_levels;
        if (1..levels.len()).any(|i| levels[..i].contains(&levels[i])) {
            return bad(format!("train.world_levels {levels:?} must not repeat a level"));
        }
        if !(tr.selection_margin.is_finite() && (0.0..=10.0).contains(&tr.selection_margin)) {
            return bad(format!("train.selection_margin must be within [0, 10] standard errors, got {}", tr.selection_margin));
        }
        if tr.threads > 256 {
            return bad(format!("train.threads looks wrong: {}", tr.threads));
        }
        Ok(())
    }
}

impl EnvConfig {
    /// Checks every value of these sections that serde's types cannot ([`Config::validate`]
    /// checks these and the rest).
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.field.model()?;
        self.validate_map()?;
        self.validate_task_and_motion()?;
        self.validate_reward()?;
        self.validate_observation()?;
        self.baselines.validate(self.motion.max_step_km)?;
        self.world.validate()
    }

    /// `[grid]` and `[map]`: the cell size, the bounds, the regions' names and extents.
    fn validate_map(&self) -> Result<(), ConfigError> {
        let g = &self.grid;
        if !(g.cell_deg.is_finite() && g.cell_deg >= 0.001 && g.cell_deg <= 1.0) {
            return bad(format!("grid.cell_deg must be within 0.001..=1 degrees, got {}", g.cell_deg));
        }
        let m = &self.map;
        m.bounds.validate("map.bounds").map_err(ConfigError::Invalid)?;
        m.atlantic.validate("map.atlantic").map_err(ConfigError::Invalid)?;
        m.atlantic_unknown.validate("map.atlantic_unknown").map_err(ConfigError::Invalid)?;
        if m.regions.is_empty() {
            return bad("map.regions must name at least one training region".into());
        }
        for (name, b) in &m.regions {
            if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                return bad(format!("map.regions: region name {name:?} must be ASCII letters, digits or _"));
            }
            if RESERVED_SUITES.contains(&name.as_str()) {
                return bad(format!("map.regions: {name:?} is reserved for a built-in suite"));
            }
            b.validate(&format!("map.regions.{name}")).map_err(ConfigError::Invalid)?;
            if !m.bounds.encloses(b) {
                return bad(format!("map.regions.{name} must lie inside map.bounds"));
            }
        }
        Ok(())
    }

    /// `[task]` and `[motion]`.
    fn validate_task_and_motion(&self) -> Result<(), ConfigError> {
        let t = &self.task;
        if !(t.min_km > 0.0 && t.min_km <= t.max_km && t.max_km <= 5000.0) {
            return bad(format!("task: need 0 < min_km <= max_km <= 5000, got {} and {}", t.min_km, t.max_km));
        }
        if !(t.long_min_km > 0.0 && t.long_min_km <= t.long_max_km && t.long_max_km <= 5000.0) {
            return bad(format!("task: need 0 < long_min_km <= long_max_km <= 5000, got {} and {}", t.long_min_km, t.long_max_km));
        }
        if t.max_steps == 0 {
            return bad("task.max_steps must be at least 1".into());
        }
        if !(0.0..1.0).contains(&t.min_gap_ratio) {
            return bad(format!("task.min_gap_ratio must be within 0..1, got {}", t.min_gap_ratio));
        }
        let mo = &self.motion;
        if !(mo.max_step_km > 0.0 && mo.max_step_km.is_finite()) {
            return bad(format!("motion.max_step_km must be positive, got {}", mo.max_step_km));
        }
        if !(mo.max_yaw_deg > 0.0 && mo.max_yaw_deg <= 180.0) {
            return bad(format!("motion.max_yaw_deg must be within (0, 180], got {}", mo.max_yaw_deg));
        }
        if !(mo.earth_radius_km > 1000.0 && mo.earth_radius_km < 10_000.0) {
            return bad(format!("motion.earth_radius_km looks wrong: {}", mo.earth_radius_km));
        }
        Ok(())
    }

    /// `[reward]`: finite terms, zeta within F's range.
    fn validate_reward(&self) -> Result<(), ConfigError> {
        let r = &self.reward;
        for (name, v) in [
            ("r_goal", r.r_goal),
            ("alpha", r.alpha),
            ("beta", r.beta),
            ("out_of_map_reward", r.out_of_map_reward),
            ("step_reward", r.step_reward),
            ("km_reward", r.km_reward),
        ] {
            if !v.is_finite() {
                return bad(format!("reward.{name} must be a finite number, got {v}"));
            }
        }
        if !(r.zeta > 0.0 && r.zeta < 3.0) {
            return bad(format!("reward.zeta must be within (0, 3) (F is 3 at the start), got {}", r.zeta));
        }
        Ok(())
    }

    /// `[observation]`, and the motion references that need the gradient estimate.
    fn validate_observation(&self) -> Result<(), ConfigError> {
        let o = &self.observation;
        if o.scale.iter().chain(o.gap_scale.iter()).any(|s| !(s.is_finite() && *s > 0.0)) {
            return bad("observation.scale and observation.gap_scale must be positive".into());
        }
        if o.center.iter().any(|c| !c.is_finite()) {
            return bad("observation.center must be finite".into());
        }
        if let Some(m) = o.log_gap_max {
            if !m.is_finite() {
                return bad(format!("observation.log_gap_max must be finite, got {m}"));
            }
            if o.mode != ObservationMode::DirectionHeading {
                return bad(format!("observation.log_gap_max applies only to mode \"direction_heading\", not {:?}", o.mode));
            }
        }
        if self.motion.yaw_reference != YawReference::Heading && !o.gradient_estimate {
            return bad(format!("motion.yaw_reference = {:?} needs observation.gradient_estimate = true", self.motion.yaw_reference));
        }
        if self.motion.step_reference != StepReference::Absolute && !o.gradient_estimate {
            return bad(format!("motion.step_reference = {:?} needs observation.gradient_estimate = true", self.motion.step_reference));
        }
        if o.gradient_estimate && o.mode != ObservationMode::DirectionHeading {
            return bad(format!("observation.gradient_estimate applies only to mode \"direction_heading\", not {:?}", o.mode));
        }
        if o.history && o.mode != ObservationMode::DirectionHeading {
            return bad(format!("observation.history applies only to mode \"direction_heading\", not {:?}", o.mode));
        }
        if o.history && o.gradient_estimate {
            return bad(
                "observation.history and observation.gradient_estimate cannot both be on (an observation holds at most 14 values)".into()
            );
        }
        let on_controller =
            self.motion.yaw_reference == YawReference::Controller && self.motion.step_reference == StepReference::Controller;
        if self.motion.controller_residual != ControllerResidual::Always && !on_controller {
            return bad(format!(
                "motion.controller_residual = {:?} needs motion.yaw_reference and motion.step_reference both \"controller\"",
                self.motion.controller_residual
            ));
        }
        Ok(())
    }
}

/// A validation failure with its message.
fn bad(message: String) -> Result<(), ConfigError> {
    Err(ConfigError::Invalid(message))
}

#[cfg(test)]
mod tests {
    use crate::config::Config;

    #[test]
    fn invalid_values_are_named() {
        let err = Config::load(None, &["reward.zeta=5".into()]).unwrap_err().to_string();
        assert!(err.contains("reward.zeta"), "{err}");
        let err = Config::load(None, &["field.date=2040-01-01".into()]).unwrap_err().to_string();
        assert!(err.contains("2040-01-01"), "{err}");
        let err = Config::load(None, &["map.regions.A.lon=[95.0, 90.0]".into()]).unwrap_err().to_string();
        assert!(err.contains("map.regions.A"), "{err}");
        let err = Config::load(None, &["observation.log_gap_max=1.25".into()]).unwrap_err().to_string();
        assert!(err.contains("log_gap_max") && err.contains("direction_heading"), "{err}");
        let scale_free = ["observation.mode=\"direction_heading\"".to_string(), "observation.log_gap_max=1.25".into()];
        assert_eq!(Config::load(None, &scale_free).unwrap().observation.log_gap_max, Some(1.25));
        let err = Config::load(None, &["observation.gradient_estimate=true".into()]).unwrap_err().to_string();
        assert!(err.contains("gradient_estimate") && err.contains("direction_heading"), "{err}");
        let err = Config::load(None, &["observation.history=true".into()]).unwrap_err().to_string();
        assert!(err.contains("history") && err.contains("direction_heading"), "{err}");
        let both = [
            "observation.mode=\"direction_heading\"".into(),
            "observation.history=true".into(),
            "observation.gradient_estimate=true".into(),
        ];
        let err = Config::load(None, &both).unwrap_err().to_string();
        assert!(err.contains("history") && err.contains("gradient_estimate"), "{err}");
        let err = Config::load(None, &["motion.yaw_reference=\"advice\"".into()]).unwrap_err().to_string();
        assert!(err.contains("yaw_reference") && err.contains("gradient_estimate"), "{err}");
        let err = Config::load(None, &["motion.step_reference=\"advice\"".into()]).unwrap_err().to_string();
        assert!(err.contains("step_reference") && err.contains("gradient_estimate"), "{err}");
        let err = Config::load(None, &["motion.controller_residual=\"while_probing\"".into()]).unwrap_err().to_string();
        assert!(err.contains("controller_residual") && err.contains("\"controller\""), "{err}");
        for bad in [
            "baselines.parallel_probe_km=60.0",
            "baselines.parallel_memory_km=0.0",
            "baselines.parallel_memory_share=-1.0",
            "baselines.parallel_probe_km_per_nt=-1.0",
            "baselines.parallel_search_stall_nt_steps=-2.0",
            "baselines.parallel_search_stall_within_nt=-300.0",
            "baselines.parallel_search_stall_at_once_above_nt=-40.0",
            "baselines.parallel_search_stall_never_above_nt=-40.0",
            "baselines.parallel_search_stall_min_steps=0",
            "baselines.parallel_search_stall_min_steps=46",
            "baselines.parallel_memory_min_km=0.0",
            "baselines.parallel_memory_min_km=101.0",
            "baselines.parallel_trust=-1.0",
            "baselines.parallel_search_stall_steps=0",
            "baselines.parallel_search_spacing_km=0.0",
            "baselines.parallel_search_window=0",
            "baselines.parallel_search_window=65",
            "baselines.parallel_search_found=0.0",
            "baselines.parallel_search_found=1.5",
            "baselines.parallel_search_jump_km=-1.0",
            "report.composite_policy=\"parallel>oracle\"",
            "report.map_free_policy=\"parallel>oracle\"",
            "report.map_free_policy=\"student\"",
        ] {
            let err = Config::load(None, &[bad.into()]).unwrap_err().to_string();
            assert!(err.contains(bad.split('=').next().unwrap()), "{bad}: {err}");
        }
    }
}
