//! The messages. Every message carries a [`Header`]; the body is one of four kinds.

use serde::{Deserialize, Serialize};

use crate::nn::policy::PolicyShape;

/// `"GNAV"`, first in every message.
pub const MAGIC: u32 = u32::from_be_bytes(*b"GNAV");
/// The wire format's version; a receiver refuses any other.
pub const WIRE_VERSION: u16 = 1;

/// Which role sent a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Role {
    Actor,
    Learner,
    Distiller,
    Supervisor,
}

/// Who sent a message: role, region and index (actor `A.3` is `(Actor, "A", 3)`).
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Sender {
    pub role: Role,
    pub region: String,
    pub index: u32,
}

/// The envelope of every message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub magic: u32,
    pub version: u16,
    /// Hash of the run's name: two runs on one machine never accept each other's traffic.
    pub run_id: u64,
    pub sender: Sender,
    /// Random per process start: a restarted sender is a new incarnation.
    pub incarnation: u64,
    /// Per (sender, incarnation), starting at 0, one per message.
    pub seq: u64,
    /// The policy version the sender acted with (experience) or publishes (weights).
    pub policy_version: u64,
}

/// Transitions of one actor, as structure of arrays.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExperienceBatch {
    pub obs_dim: u16,
    pub act_dim: u16,
    /// `len * obs_dim` values.
    pub obs: Vec<f32>,
    /// `len * act_dim` values.
    pub actions: Vec<f32>,
    pub rewards: Vec<f32>,
    pub next_obs: Vec<f32>,
    /// 1 where the transition terminated the episode (masks the bootstrap), else 0.
    pub terminated: Vec<u8>,
}

impl ExperienceBatch {
    /// Transitions in the batch.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }
}

/// A policy's weights, flattened in the parameter order of `nn::policy`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyWeights {
    pub version: u64,
    pub shape: PolicyShape,
    pub params: Vec<f32>,
}

/// One finished episode, as an actor reports it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStat {
    pub episodic_return: f32,
    pub length: u32,
    pub success: bool,
}

/// Episodes an actor finished since its last report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStats {
    pub episodes: Vec<EpisodeStat>,
}

/// Control from a learner (or the supervisor) to actors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Control {
    /// The receiver may send this many more transitions (Reverb-style rate limiting).
    Credits { transitions: u64 },
    /// Stop cleanly.
    Stop,
}

/// The four kinds of body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Body {
    Experience(ExperienceBatch),
    Policy(PolicyWeights),
    Stats(EpisodeStats),
    Control(Control),
}

impl Body {
    /// A short name per kind, for counters and logs.
    pub fn kind(&self) -> &'static str {
        match self {
            Body::Experience(_) => "experience",
            Body::Policy(_) => "policy",
            Body::Stats(_) => "stats",
            Body::Control(_) => "control",
        }
    }
}

/// A whole message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Message {
    pub header: Header,
    pub body: Body,
}

/// A stable 64-bit hash of a run name (FNV-1a), the `run_id` of its messages.
pub fn run_id(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}
