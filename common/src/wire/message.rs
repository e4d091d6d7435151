//! The messages. Every message carries a [`Header`]; the body is one of four kinds.

use serde::{Deserialize, Serialize};

use crate::nn::policy::PolicyShape;

/// `"GNAV"`, first in every message.
pub const MAGIC: u32 = u32::from_be_bytes(*b"GNAV");
/// The wire format's version; a receiver refuses any other.
pub const WIRE_VERSION: u16 = 3;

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
    /// The policy version the sender acted with (experience; [`NO_POLICY`] for random
    /// warm-up actions) or publishes (weights).
    pub policy_version: u64,
    /// When it was sent: `CLOCK_MONOTONIC` nanoseconds of the sender's host (comparable only
    /// on one host; used for latency measurements).
    pub sent_ns: u64,
}

/// The policy version of experience gathered with uniformly random actions.
pub const NO_POLICY: u64 = u64::MAX;

/// Nanoseconds of `CLOCK_MONOTONIC`, the clock every process on a host shares.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Transitions of one actor, as structure of arrays.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExperienceBatch {
    pub obs_dim: u16,
    pub act_dim: u16,
    /// `len * obs_dim` values.
    #[serde(with = "super::f32_bytes")]
    pub obs: Vec<f32>,
    /// `len * act_dim` values.
    #[serde(with = "super::f32_bytes")]
    pub actions: Vec<f32>,
    #[serde(with = "super::f32_bytes")]
    pub rewards: Vec<f32>,
    #[serde(with = "super::f32_bytes")]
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

    /// The batch as borrowed slices.
    pub fn view(&self) -> ExperienceView<'_> {
        ExperienceView {
            obs_dim: self.obs_dim as usize,
            act_dim: self.act_dim as usize,
            obs: &self.obs,
            actions: &self.actions,
            rewards: &self.rewards,
            next_obs: &self.next_obs,
            terminated: &self.terminated,
        }
    }

    /// An owned copy of a view.
    pub fn from_view(v: &ExperienceView<'_>) -> Self {
        Self {
            obs_dim: v.obs_dim as u16,
            act_dim: v.act_dim as u16,
            obs: v.obs.to_vec(),
            actions: v.actions.to_vec(),
            rewards: v.rewards.to_vec(),
            next_obs: v.next_obs.to_vec(),
            terminated: v.terminated.to_vec(),
        }
    }
}

/// Experience as borrowed slices: what a receiver reads, whether the batch was decoded from
/// bytes (zenoh) or lies in a shared-memory sample (iceoryx2). Validated before use.
#[derive(Clone, Copy, Debug)]
pub struct ExperienceView<'a> {
    pub obs_dim: usize,
    pub act_dim: usize,
    pub obs: &'a [f32],
    pub actions: &'a [f32],
    pub rewards: &'a [f32],
    pub next_obs: &'a [f32],
    pub terminated: &'a [u8],
}

impl ExperienceView<'_> {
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
    #[serde(with = "super::f32_bytes")]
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

/// Control: flow-control credits and stop (learner to actors), join (actor to learner).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Control {
    /// Reverb-style rate limiting. Actor `actor` in its incarnation `incarnation` may send
    /// transitions until it has sent `granted` of them to this learner incarnation
    /// (cumulative, so a lost or repeated grant is harmless); its first `random_until` of them
    /// are the uniformly random warm-up. `acked`: every experience batch of that incarnation
    /// with a sequence number below it has arrived (the actor may forget them; later ones it
    /// sends again if no new credits come).
    Credits { actor: u32, incarnation: u64, granted: u64, random_until: u64, acked: u64 },
    /// An actor (its incarnation is in the header) asks for credits and the newest weights;
    /// repeated while it has no credits, so it also survives a lost message or a restarted
    /// learner.
    Join,
    /// Stop cleanly: the learner's budget is spent.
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
