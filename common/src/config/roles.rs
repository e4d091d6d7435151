//! What each role reads of a run's config: its own sections, typed. The supervisor's role
//! processes, the tests, `deploy/examples/one_actor.rs` and a user's own program all hand a
//! role one of these, made from the run's [`Config`] by [`Config::teacher`] or
//! [`Config::distiller`].

use serde::Serialize;

use super::{Config, DistillConfig, EnvConfig, RewardMode, SystemConfig, Td3Config, TrainConfig};

/// The sections a teacher runs with, in its learner, its actors and `geonav train`: the
/// world's ([`EnvConfig`], with the teacher's own reward), `[td3]`, `[train]` and `[system]`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TeacherConfig {
    #[serde(flatten)]
    pub env: EnvConfig,
    pub td3: Td3Config,
    pub train: TrainConfig,
    pub system: SystemConfig,
}

/// The sections the distiller runs with: the world's ([`EnvConfig`]), `[distill]`, and
/// `[train]` (the rollouts' `world_levels`, TensorBoard, threads).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DistillerConfig {
    #[serde(flatten)]
    pub env: EnvConfig,
    pub distill: DistillConfig,
    pub train: TrainConfig,
}

impl Config {
    /// The sections of one teacher. `reward` (an ablation teacher's reward) replaces
    /// `reward.mode`, and the run's list of ablations, which is no business of that teacher, is
    /// cleared (it would otherwise contain the teacher's own reward mode).
    pub fn teacher(&self, reward: Option<RewardMode>) -> TeacherConfig {
        TeacherConfig { env: self.env(), td3: self.td3.clone(), train: self.train.clone(), system: self.system.clone() }.with_reward(reward)
    }

    /// The sections of the distiller.
    pub fn distiller(&self) -> DistillerConfig {
        DistillerConfig { env: self.env(), distill: self.distill.clone(), train: self.train.clone() }
    }
}

impl TeacherConfig {
    /// The sections of the teacher of `reward` ([`Config::teacher`]); `None` leaves them as
    /// they are.
    pub fn with_reward(&self, reward: Option<RewardMode>) -> TeacherConfig {
        let mut t = self.clone();
        if let Some(m) = reward {
            t.env.reward.mode = m;
            t.system.ablations.clear();
        }
        t
    }

    /// These sections as TOML, as written next to a teacher's results and into its
    /// checkpoints: a config file of its own, whose other sections take their defaults.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_else(|e| format!("# cannot serialise the teacher's config: {e}\n"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_teachers_sections_read_back_as_the_same_sections_of_a_config() {
        let mut run = Config::default();
        run.system.ablations = vec![RewardMode::Sparse];
        run.td3.learning_starts = 123;
        let teacher = run.teacher(Some(RewardMode::Sparse));
        let back: Config = toml::from_str(&teacher.to_toml()).unwrap();
        assert_eq!(back.teacher(None), teacher);
        assert_eq!(back.reward.mode, RewardMode::Sparse);
        assert!(back.system.ablations.is_empty());
        assert_eq!(back.td3.learning_starts, 123);
    }

    #[test]
    fn the_main_teacher_keeps_the_runs_reward_and_ablations() {
        let mut run = Config::default();
        run.system.ablations = vec![RewardMode::Sparse];
        let teacher = run.teacher(None);
        assert_eq!(teacher.env.reward.mode, run.reward.mode);
        assert_eq!(teacher.system.ablations, run.system.ablations);
    }
}
