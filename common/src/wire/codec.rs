//! Encoding and checked decoding. bincode 2 (`config::standard()` with a size limit, so a
//! hostile length prefix cannot make the receiver allocate more than the limit), then
//! validation of everything a peer controls. A bad message becomes a [`Reject`], which the
//! receiver counts in [`RejectCounters`] and logs once per kind; nothing panics.

use std::collections::BTreeMap;

use bincode::config::{self, Configuration, Limit, LittleEndian, Varint};

use super::message::{Body, Control, ExperienceView, Header, MAGIC, Message, Role, WIRE_VERSION};
use crate::nn::policy::PolicyShape;

/// The largest message accepted, bytes (a 400-300 policy is about 0.5 MB; a batch of 4096
/// transitions of 8 observations about 300 kB).
pub const MAX_MESSAGE_BYTES: usize = 16 << 20;
/// The most transitions in one batch.
pub const MAX_BATCH: usize = 65_536;
/// The most episodes in one statistics report (an actor with more sends several).
pub const MAX_EPISODES_PER_REPORT: usize = 4096;
/// The longest region name.
pub const MAX_REGION_LEN: usize = 64;

type Wire = Configuration<LittleEndian, Varint, Limit<MAX_MESSAGE_BYTES>>;

fn wire() -> Wire {
    config::standard().with_limit::<MAX_MESSAGE_BYTES>()
}

/// Why a message was refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Reject {
    #[error("message of {0} bytes exceeds the {MAX_MESSAGE_BYTES}-byte limit")]
    Oversized(usize),
    #[error("undecodable: {0}")]
    Malformed(String),
    #[error("trailing bytes after the message")]
    Trailing,
    #[error("bad magic {0:#010x}")]
    BadMagic(u32),
    #[error("wire version {0}, this build speaks {WIRE_VERSION}")]
    WrongVersion(u16),
    #[error("message of another run")]
    ForeignRun,
    #[error("region {0:?} is not this receiver's")]
    WrongRegion(String),
    #[error("unexpected sender role {0:?}")]
    WrongRole(Role),
    #[error("bad shape: {0}")]
    BadShape(String),
    #[error("non-finite value in {0}")]
    NonFinite(&'static str),
    #[error("a {0} message on a channel that does not carry them")]
    UnexpectedKind(&'static str),
    #[error("a message from {sender} on key {key}, which is not that sender's")]
    ForgedSender { sender: String, key: String },
}

impl Reject {
    /// The counter a reject goes to.
    pub fn kind(&self) -> &'static str {
        match self {
            Reject::Oversized(_) => "oversized",
            Reject::Malformed(_) | Reject::Trailing => "malformed",
            Reject::BadMagic(_) => "bad_magic",
            Reject::WrongVersion(_) => "wrong_version",
            Reject::ForeignRun => "foreign_run",
            Reject::WrongRegion(_) => "wrong_region",
            Reject::WrongRole(_) => "wrong_role",
            Reject::BadShape(_) => "bad_shape",
            Reject::NonFinite(_) => "non_finite",
            Reject::UnexpectedKind(_) => "unexpected_kind",
            Reject::ForgedSender { .. } => "forged_sender",
        }
    }
}

/// What a receiver accepts.
#[derive(Clone, Debug)]
pub struct Expectation {
    pub run_id: u64,
    /// Only this region's messages (`None`: any region, e.g. the distiller).
    pub region: Option<String>,
    pub obs_dim: usize,
    pub act_dim: usize,
    /// The shape policy weights must have.
    pub policy: PolicyShape,
}

/// Encodes a message.
pub fn encode(msg: &Message) -> Result<Vec<u8>, Reject> {
    let bytes = bincode::serde::encode_to_vec(msg, wire()).map_err(|e| Reject::Malformed(e.to_string()))?;
    if bytes.len() > MAX_MESSAGE_BYTES {
        return Err(Reject::Oversized(bytes.len()));
    }
    Ok(bytes)
}

/// Decodes and validates a message.
pub fn decode(bytes: &[u8], expect: &Expectation) -> Result<Message, Reject> {
    if bytes.len() > MAX_MESSAGE_BYTES {
        return Err(Reject::Oversized(bytes.len()));
    }
    let (msg, used): (Message, usize) = bincode::serde::decode_from_slice(bytes, wire()).map_err(|e| Reject::Malformed(e.to_string()))?;
    if used != bytes.len() {
        return Err(Reject::Trailing);
    }
    validate(&msg, expect)?;
    Ok(msg)
}

/// Checks everything a peer controls.
pub fn validate(msg: &Message, expect: &Expectation) -> Result<(), Reject> {
    let h = &msg.header;
    validate_header(h, expect)?;
    match &msg.body {
        Body::Experience(b) => validate_experience(h, &b.view(), expect)?,
        Body::Policy(p) => {
            if h.sender.role != Role::Learner && h.sender.role != Role::Distiller {
                return Err(Reject::WrongRole(h.sender.role));
            }
            if p.shape != expect.policy {
                return Err(Reject::BadShape(format!("policy shape {:?}, expected {:?}", p.shape, expect.policy)));
            }
            let want = p.shape.param_count();
            if p.params.len() != want {
                return Err(Reject::BadShape(format!("{} policy parameters, expected {want}", p.params.len())));
            }
            if p.params.iter().any(|x| !x.is_finite()) {
                return Err(Reject::NonFinite("policy parameters"));
            }
        }
        Body::Stats(s) => {
            if h.sender.role != Role::Actor {
                return Err(Reject::WrongRole(h.sender.role));
            }
            if s.episodes.len() > MAX_EPISODES_PER_REPORT {
                return Err(Reject::BadShape(format!("{} episodes in one report", s.episodes.len())));
            }
            if s.episodes.iter().any(|e| !e.episodic_return.is_finite()) {
                return Err(Reject::NonFinite("episodic returns"));
            }
        }
        Body::Control(c) => {
            // Only actors join; only learners and the supervisor grant credits or stop.
            if (h.sender.role == Role::Actor) != matches!(c, Control::Join) {
                return Err(Reject::WrongRole(h.sender.role));
            }
        }
    }
    Ok(())
}

/// Checks the envelope: magic, format version, run and region.
pub fn validate_header(h: &Header, expect: &Expectation) -> Result<(), Reject> {
    if h.magic != MAGIC {
        return Err(Reject::BadMagic(h.magic));
    }
    if h.version != WIRE_VERSION {
        return Err(Reject::WrongVersion(h.version));
    }
    if h.run_id != expect.run_id {
        return Err(Reject::ForeignRun);
    }
    if h.sender.region.len() > MAX_REGION_LEN {
        return Err(Reject::BadShape(format!("region name of {} bytes", h.sender.region.len())));
    }
    if let Some(region) = &expect.region
        && &h.sender.region != region
    {
        return Err(Reject::WrongRegion(h.sender.region.clone()));
    }
    Ok(())
}

/// Checks an experience batch, header and body, whether it was decoded from bytes or read in
/// place from shared memory.
pub fn validate_experience(h: &Header, b: &ExperienceView<'_>, expect: &Expectation) -> Result<(), Reject> {
    validate_header(h, expect)?;
    if h.sender.role != Role::Actor {
        return Err(Reject::WrongRole(h.sender.role));
    }
    let n = b.rewards.len();
    let (o, a) = (b.obs_dim, b.act_dim);
    if o != expect.obs_dim || a != expect.act_dim {
        return Err(Reject::BadShape(format!("obs_dim {o} act_dim {a}, expected {} and {}", expect.obs_dim, expect.act_dim)));
    }
    if n == 0 || n > MAX_BATCH || b.obs.len() != n * o || b.next_obs.len() != n * o || b.actions.len() != n * a || b.terminated.len() != n {
        return Err(Reject::BadShape(format!(
            "{n} rewards with {} obs, {} next_obs, {} actions, {} terminated values",
            b.obs.len(),
            b.next_obs.len(),
            b.actions.len(),
            b.terminated.len()
        )));
    }
    // Branch-free folds: these run over every value of every batch, and vectorise.
    if b.terminated.iter().fold(0u8, |m, t| m | (*t & !1)) != 0 {
        return Err(Reject::BadShape("terminated flags must be 0 or 1".into()));
    }
    for (name, v) in [("obs", b.obs), ("next_obs", b.next_obs), ("actions", b.actions), ("rewards", b.rewards)] {
        if !all_finite(v) {
            return Err(Reject::NonFinite(name));
        }
    }
    if !b.actions.iter().fold(true, |ok, x| ok & (x.abs() <= 1.0)) {
        return Err(Reject::BadShape("actions outside [-1, 1]".into()));
    }
    Ok(())
}

/// No NaN or infinity in `v` (the exponent bits of an f32 are all ones only for those).
fn all_finite(v: &[f32]) -> bool {
    v.iter().fold(true, |ok, x| ok & (x.to_bits() & 0x7f80_0000 != 0x7f80_0000))
}

/// Rejects by kind; the first of each kind is logged (at warn), the rest only counted.
#[derive(Clone, Debug, Default)]
pub struct RejectCounters {
    pub counts: BTreeMap<&'static str, u64>,
}

impl RejectCounters {
    pub fn record(&mut self, reject: &Reject) {
        let n = self.counts.entry(reject.kind()).or_insert(0);
        if *n == 0 {
            tracing::warn!(kind = reject.kind(), "dropping a bad message: {reject} (further ones of this kind are only counted)");
        }
        *n += 1;
    }

    pub fn total(&self) -> u64 {
        self.counts.values().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::message::*;

    fn shape() -> PolicyShape {
        PolicyShape { obs_dim: 2, act_dim: 1, hidden: [3, 2] }
    }

    fn expect() -> Expectation {
        Expectation { run_id: run_id("run-1"), region: Some("A".into()), obs_dim: 2, act_dim: 1, policy: shape() }
    }

    fn header(role: Role, region: &str) -> Header {
        Header {
            magic: MAGIC,
            version: WIRE_VERSION,
            run_id: run_id("run-1"),
            sender: Sender { role, region: region.into(), index: 0 },
            incarnation: 7,
            seq: 3,
            policy_version: 2,
            sent_ns: 0,
        }
    }

    fn experience() -> Message {
        Message {
            header: header(Role::Actor, "A"),
            body: Body::Experience(ExperienceBatch {
                obs_dim: 2,
                act_dim: 1,
                obs: vec![0.1, 0.2, 0.3, 0.4],
                actions: vec![0.5, -0.5],
                rewards: vec![1.0, 2.0],
                next_obs: vec![0.3, 0.4, 0.5, 0.6],
                terminated: vec![0, 1],
            }),
        }
    }

    fn with_body(m: &Message, f: impl FnOnce(&mut ExperienceBatch)) -> Message {
        let mut m = m.clone();
        if let Body::Experience(b) = &mut m.body {
            f(b);
        }
        m
    }

    #[test]
    fn every_kind_round_trips() {
        let policy = Message {
            header: header(Role::Learner, "A"),
            body: Body::Policy(PolicyWeights { version: 4, shape: shape(), params: vec![0.5; 2 * 3 + 3 + 3 * 2 + 2 + 2 + 1] }),
        };
        let stats = Message {
            header: header(Role::Actor, "A"),
            body: Body::Stats(EpisodeStats { episodes: vec![EpisodeStat { episodic_return: 3.5, length: 7, success: true }] }),
        };
        let ctl = Message {
            header: header(Role::Learner, "A"),
            body: Body::Control(Control::Credits { actor: 0, incarnation: 7, granted: 512, random_until: 0, acked: 0 }),
        };
        for m in [experience(), policy, stats, ctl] {
            assert_eq!(decode(&encode(&m).unwrap(), &expect()).unwrap(), m);
        }
    }

    #[test]
    fn bad_messages_are_rejected_by_kind() {
        let good = encode(&experience()).unwrap();
        let e = expect();
        assert_eq!(decode(&good[..good.len() - 3], &e).unwrap_err().kind(), "malformed");
        let mut extra = good.clone();
        extra.push(0);
        assert_eq!(decode(&extra, &e).unwrap_err(), Reject::Trailing);
        assert_eq!(decode(&[0xde, 0xad, 0xbe, 0xef], &e).unwrap_err().kind(), "malformed");
        let mut m = experience();
        m.header.version = WIRE_VERSION + 1;
        assert_eq!(decode(&encode(&m).unwrap(), &e).unwrap_err(), Reject::WrongVersion(WIRE_VERSION + 1));
        m = experience();
        m.header.magic = 1;
        assert_eq!(decode(&encode(&m).unwrap(), &e).unwrap_err().kind(), "bad_magic");
        m = experience();
        m.header.run_id = run_id("run-2");
        assert_eq!(decode(&encode(&m).unwrap(), &e).unwrap_err(), Reject::ForeignRun);
        m = experience();
        m.header.sender.region = "B".into();
        assert_eq!(decode(&encode(&m).unwrap(), &e).unwrap_err().kind(), "wrong_region");
        m = with_body(&experience(), |b| b.rewards[1] = f32::NAN);
        assert_eq!(decode(&encode(&m).unwrap(), &e).unwrap_err(), Reject::NonFinite("rewards"));
        m = with_body(&experience(), |b| {
            b.actions.pop();
        });
        assert_eq!(decode(&encode(&m).unwrap(), &e).unwrap_err().kind(), "bad_shape");
        m = experience();
        m.header.sender.role = Role::Learner;
        assert_eq!(decode(&encode(&m).unwrap(), &e).unwrap_err().kind(), "wrong_role");
        // Weights from an actor are refused: only learners and the distiller publish them.
        let forged = Message {
            header: header(Role::Actor, "A"),
            body: Body::Policy(PolicyWeights { version: 9, shape: shape(), params: vec![0.0; 20] }),
        };
        assert_eq!(decode(&encode(&forged).unwrap(), &e).unwrap_err().kind(), "wrong_role");
        // An actor cannot grant itself credits, and only actors join.
        let credits = Control::Credits { actor: 0, incarnation: 7, granted: u64::MAX, random_until: 0, acked: 0 };
        let self_granted = Message { header: header(Role::Actor, "A"), body: Body::Control(credits) };
        assert_eq!(decode(&encode(&self_granted).unwrap(), &e).unwrap_err().kind(), "wrong_role");
        let learner_join = Message { header: header(Role::Learner, "A"), body: Body::Control(Control::Join) };
        assert_eq!(decode(&encode(&learner_join).unwrap(), &e).unwrap_err().kind(), "wrong_role");
        let join = Message { header: header(Role::Actor, "A"), body: Body::Control(Control::Join) };
        assert!(decode(&encode(&join).unwrap(), &e).is_ok());
    }

    #[test]
    fn a_huge_length_prefix_is_refused_without_allocating_it() {
        // The header, then the body variant (Experience = 0), dims, and a vector length of 2^62.
        let good = encode(&experience()).unwrap();
        let header_len = bincode::serde::encode_to_vec(&experience().header, wire()).unwrap().len();
        let mut hostile = good[..header_len].to_vec();
        hostile.extend_from_slice(&[0, 2, 1]);
        hostile.push(255); // varint marker for a u64
        hostile.extend_from_slice(&(1u64 << 62).to_le_bytes());
        let err = decode(&hostile, &expect()).unwrap_err();
        assert_eq!(err.kind(), "malformed", "{err}");
        assert_eq!(decode(&vec![0u8; MAX_MESSAGE_BYTES + 1], &expect()).unwrap_err().kind(), "oversized");
    }

    #[test]
    fn counters_count_by_kind() {
        let mut c = RejectCounters::default();
        for r in [Reject::ForeignRun, Reject::ForeignRun, Reject::NonFinite("obs")] {
            c.record(&r);
        }
        assert_eq!((c.counts["foreign_run"], c.counts["non_finite"], c.total()), (2, 1, 3));
    }
}
