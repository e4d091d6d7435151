//! The topology: which processes a run has, and on which host. A TOML file:
//!
//! ```toml
//! transport = "ipc"        # optional; else transport.backend of the config
//! [[process]]
//! role = "learner"         # learner | actor
//! region = "A"
//! [[process]]
//! role = "actor"
//! region = "A"
//! count = 2                # actors A.0 and A.1
//! host = "localhost"       # the host whose supervisor starts them (default localhost)
//! [[process]]
//! role = "learner"
//! region = "A"
//! reward = "sparse"        # an ablation teacher (its own learner and actors): A-sparse
//! ```
//!
//! Without a file, `geonav run` uses one learner and `system.actors_per_region` actors for
//! each of `system.regions` (and for each of `system.ablations` per region), all on this host.
//! A teacher is a region and an optional ablation reward; its id (`A`, `A-sparse`) names its
//! key-space segment and its output directory.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Context;
use geonav_common::config::{teacher_id, Backend, RewardMode};
use geonav_common::Config;
use serde::{Deserialize, Serialize};

/// A process's role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProcessRole {
    Learner,
    Actor,
    /// Started by `geonav run` once the teachers are trained (not part of a topology file).
    Distiller,
}

/// One `[[process]]` group.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProcessGroup {
    pub role: ProcessRole,
    pub region: String,
    /// An ablation teacher's reward (default: `reward.mode`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reward: Option<RewardMode>,
    #[serde(default = "one")]
    pub count: u32,
    #[serde(default = "localhost")]
    pub host: String,
}

fn one() -> u32 {
    1
}

fn localhost() -> String {
    "localhost".into()
}

/// A whole topology.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Topology {
    #[serde(default)]
    pub transport: Option<Backend>,
    #[serde(rename = "process")]
    pub processes: Vec<ProcessGroup>,
}

/// One process to start.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ProcessSpec {
    pub role: ProcessRole,
    pub region: String,
    pub reward: Option<RewardMode>,
    pub index: u32,
    pub host: String,
}

impl ProcessSpec {
    /// `learner-A`, `actor-A-0`: log file and display name.
    pub fn name(&self) -> String {
        match self.role {
            ProcessRole::Learner => format!("learner-{}", self.teacher()),
            ProcessRole::Actor => format!("actor-{}-{}", self.teacher(), self.index),
            ProcessRole::Distiller => "distiller".into(),
        }
    }
}

impl ProcessSpec {
    /// The teacher this process belongs to: `A`, or `A-sparse` for an ablation teacher.
    pub fn teacher(&self) -> String {
        teacher_id(&self.region, self.reward)
    }
}

impl ProcessGroup {
    fn teacher(&self) -> String {
        teacher_id(&self.region, self.reward)
    }
}

impl Topology {
    /// The default: per region of `system.regions`, a learner and its actors.
    pub fn from_config(config: &Config) -> Self {
        let mut processes = Vec::new();
        for r in &config.system.regions {
            for reward in std::iter::once(None).chain(config.system.ablations.iter().copied().map(Some)) {
                processes.push(ProcessGroup { role: ProcessRole::Learner, region: r.clone(), reward, count: 1, host: localhost() });
                processes.push(ProcessGroup { role: ProcessRole::Actor, region: r.clone(), reward, count: config.system.actors_per_region, host: localhost() });
            }
        }
        Self { transport: None, processes }
    }

    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading topology {}", path.display()))?;
        toml::from_str(&text).with_context(|| format!("topology {}", path.display()))
    }

    /// Checks the topology against the config: known regions, exactly one learner for every
    /// region that has actors, actor counts in range.
    pub fn validate(&self, config: &Config) -> anyhow::Result<()> {
        let mut learners: BTreeMap<String, u32> = BTreeMap::new();
        let mut actors: BTreeMap<String, u32> = BTreeMap::new();
        for g in &self.processes {
            anyhow::ensure!(config.map.regions.contains_key(&g.region), "topology: region {:?} is not in map.regions", g.region);
            anyhow::ensure!(g.role != ProcessRole::Distiller, "topology: the distiller is not part of a topology (geonav run starts it after the teachers)");
            anyhow::ensure!(g.count >= 1 && g.count <= 64, "topology: {:?} {} count must be 1..=64, got {}", g.role, g.region, g.count);
            let m = if g.role == ProcessRole::Learner { &mut learners } else { &mut actors };
            *m.entry(g.teacher()).or_default() += g.count;
        }
        for (teacher, n) in &learners {
            anyhow::ensure!(*n == 1, "topology: teacher {teacher} has {n} learners, expected 1");
        }
        for teacher in actors.keys() {
            anyhow::ensure!(learners.contains_key(teacher), "topology: teacher {teacher} has actors but no learner");
        }
        anyhow::ensure!(!learners.is_empty(), "topology: no learner");
        Ok(())
    }

    /// Every process, actors numbered per region in the order of the groups.
    pub fn expand(&self) -> Vec<ProcessSpec> {
        let mut next: BTreeMap<String, u32> = BTreeMap::new();
        let mut out = Vec::new();
        for g in &self.processes {
            for _ in 0..g.count {
                let index = match g.role {
                    ProcessRole::Learner | ProcessRole::Distiller => 0,
                    ProcessRole::Actor => {
                        let i = next.entry(g.teacher()).or_default();
                        *i += 1;
                        *i - 1
                    }
                };
                out.push(ProcessSpec { role: g.role, region: g.region.clone(), reward: g.reward, index, host: g.host.clone() });
            }
        }
        out
    }

    /// Actors of `teacher`, on every host.
    pub fn actors_of(&self, teacher: &str) -> u32 {
        self.processes.iter().filter(|g| g.role == ProcessRole::Actor && g.teacher() == teacher).map(|g| g.count).sum()
    }

    /// The teachers (one per learner), in order: `A`, `A-sparse`, ...
    pub fn teachers(&self) -> Vec<String> {
        self.processes.iter().filter(|g| g.role == ProcessRole::Learner).map(ProcessGroup::teacher).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_topology_file_expands_and_is_checked() {
        let t: Topology = toml::from_str("transport = \"zenoh\"\n[[process]]\nrole = \"learner\"\nregion = \"A\"\n[[process]]\nrole = \"actor\"\nregion = \"A\"\ncount = 2\n[[process]]\nrole = \"actor\"\nregion = \"A\"\nhost = \"b\"\n").unwrap();
        let c = Config::default();
        t.validate(&c).unwrap();
        let names: Vec<String> = t.expand().iter().map(ProcessSpec::name).collect();
        assert_eq!(names, ["learner-A", "actor-A-0", "actor-A-1", "actor-A-2"]);
        assert_eq!(t.expand()[3].host, "b");
        assert_eq!(t.transport, Some(Backend::Zenoh));

        let orphan: Topology = toml::from_str("[[process]]\nrole = \"learner\"\nregion = \"A\"\n[[process]]\nrole = \"actor\"\nregion = \"B\"\n").unwrap();
        assert!(orphan.validate(&c).unwrap_err().to_string().contains("no learner"));
        let err = toml::from_str::<Topology>("[[process]]\nrole = \"learner\"\nregion = \"A\"\ncuont = 2\n").unwrap_err().to_string();
        assert!(err.contains("cuont"), "{err}");
        let err = toml::from_str::<Topology>("[[process]]\nrole = \"critic\"\nregion = \"A\"\n").unwrap_err().to_string();
        assert!(err.contains("critic"), "{err}");
    }
}
