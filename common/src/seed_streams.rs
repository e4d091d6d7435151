//! Named seed streams. Every random stream of a training run comes from a root seed
//! (`train.seed` or `distill.seed`) and the stream's *name*, hashed: two streams never share
//! a seed by an accident of arithmetic, and none depends on the position of a region in
//! `system.regions` or of a variant in an enum, so adding a region or an ablation changes no
//! other stream.
//!
//! Evaluation suites are not drawn here: their tasks are indexed by position
//! ([`crate::task::derive_seed`] of the suite seed and the task index), so that task `k` of a
//! suite is the same in every report.

use crate::task::derive_seed;

/// The seed streams of one root seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SeedStreams {
    root: u64,
}

impl SeedStreams {
    pub fn new(root: u64) -> Self {
        Self { root }
    }

    /// The stream called `name` (FNV-1a of its bytes, mixed with the root).
    pub fn named(&self, name: &str) -> u64 {
        let hash = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3));
        derive_seed(self.root, hash)
    }

    /// Element `index` of the stream called `name`.
    pub fn indexed(&self, name: &str, index: u64) -> u64 {
        derive_seed(self.named(name), index)
    }

    /// The networks' initial weights.
    pub fn network_init(&self) -> u64 {
        self.named("network init")
    }

    /// The replay buffer's sampling; a buffer restarted empty at `env_steps` gets a fresh one.
    pub fn replay(&self, env_steps: u64) -> u64 {
        self.indexed("replay", env_steps)
    }

    /// Warm-up actions and exploration noise of the serial loop.
    pub fn exploration(&self) -> u64 {
        self.named("exploration")
    }

    /// The first training episode after `episodes` episodes (the serial loop, and a resume).
    pub fn training_episode(&self, episodes: u64) -> u64 {
        self.indexed("training episode", episodes)
    }

    /// Actor `index` of teacher `teacher` (a region, or `<region>-<reward>`): the root of its
    /// envs' and its exploration's streams ([`ActorStreams`]) in its first life; a later one
    /// draws its own ([`ActorStreams::later_life`]).
    pub fn actor(&self, teacher: &str, index: u32) -> ActorStreams {
        ActorStreams { root: SeedStreams::new(self.indexed(&format!("actor {teacher}"), index as u64)) }
    }

    /// The distiller's env of `region` in round `round`: every round's episodes start afresh
    /// from the round's own stream, so a resumed distillation collects what one never
    /// interrupted does.
    pub fn distill_env(&self, region: &str, round: u32) -> u64 {
        self.indexed(&format!("distill env {region}"), round as u64)
    }

    /// The distiller's validation tasks of `region`.
    pub fn distill_validation(&self, region: &str) -> u64 {
        self.named(&format!("distill validation {region}"))
    }
}

/// The streams of one actor process.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ActorStreams {
    root: SeedStreams,
}

impl ActorStreams {
    /// The streams of a later life of the same actor: a process that replaces a killed or
    /// stopped one, identified by its `incarnation` (drawn at random per process start). The
    /// first life's streams would fly its predecessor's tasks again, from the first, with the
    /// same noise: a teacher whose actor is killed every thousand steps would train on its
    /// first few dozen tasks over and over.
    pub fn later_life(&self, incarnation: u64) -> ActorStreams {
        ActorStreams { root: SeedStreams::new(self.root.indexed("later life", incarnation)) }
    }

    /// Env `env`'s own stream (its dynamics).
    pub fn env(&self, env: u64) -> u64 {
        self.root.indexed("env", env)
    }

    /// Env `env`'s first episode.
    pub fn first_episode(&self, env: u64) -> u64 {
        self.root.indexed("first episode", env)
    }

    /// Warm-up actions and exploration noise.
    pub fn exploration(&self) -> u64 {
        self.root.named("exploration")
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeSet;

    use super::*;

    #[test]
    fn streams_differ_from_each_other_and_across_roots() {
        let mut seen = BTreeSet::new();
        for root in [0, 1, 2, 7] {
            let s = SeedStreams::new(root);
            let mut all =
                vec![s.network_init(), s.exploration(), s.replay(0), s.replay(1000), s.training_episode(0), s.training_episode(1)];
            for teacher in ["A", "B", "A-sparse", "A-extrinsic"] {
                for index in 0..3 {
                    let first = s.actor(teacher, index);
                    for a in [first, first.later_life(0), first.later_life(0xee53_921f_f259_cb3e)] {
                        all.extend([a.env(0), a.env(1), a.first_episode(0), a.first_episode(1), a.exploration()]);
                    }
                }
                all.extend([s.distill_env(teacher, 0), s.distill_env(teacher, 1), s.distill_validation(teacher)]);
            }
            for seed in all {
                assert!(seen.insert(seed), "seed {seed:#x} drawn twice (root {root})");
            }
        }
    }

    #[test]
    fn a_stream_depends_on_its_name_only_not_on_list_or_enum_positions() {
        let s = SeedStreams::new(42);
        // The same teacher's actor has the same streams whatever else the run trains: the
        // name is all that counts, so a run of region B alone and a run of A-D agree on B.
        assert_eq!(s.actor("B", 0), SeedStreams::new(42).actor("B", 0));
        assert_ne!(s.actor("B", 0), s.actor("B", 1));
        assert_ne!(s.actor("A-sparse", 0), s.actor("A-extrinsic", 0));
        assert_ne!(s.actor("A", 0).env(0), s.actor("A", 0).first_episode(0));
        // Pinned values: if the hash or a stream's name changes, every run's streams change
        // with it, and this test says so.
        assert_eq!(s.network_init(), 0xc361_f06a_d860_dfb9);
        assert_eq!(s.actor("A", 0).env(0), 0xd0d5_524d_12c3_f9f2);
    }
}
