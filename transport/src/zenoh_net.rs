//! The `zenoh` backend: zenoh 1.x pub/sub, any host.
//!
//! - Explicit everything: mode, listen and connect endpoints from `[transport.zenoh]`,
//!   multicast and gossip scouting off unless configured, a maximum message size.
//! - Nothing dropped silently: experience and statistics use `CongestionControl::Block`
//!   (zenoh's default, `Drop`, loses samples under load); weights, credits and joins, which
//!   are superseded or repeated, use `Drop` so a learner never waits on a dead link. A broken
//!   link (a partition longer than the lease, or a send blocked longer than
//!   `wait_before_close`) closes the session and drops what was queued on it, so actors keep
//!   every batch until it is acknowledged and send it again ([`crate::resend`]). TCP links
//!   are reliable (zenoh's `Reliability` is only a routing marker, and unstable, so it is
//!   left at its default, reliable).
//! - A send says whether any subscriber matched its key ([`crate::Delivery`]), as an iceoryx2
//!   send says whether any subscriber got it. Subscribers use a bounded FIFO (`transport.buffer` x 64 messages) that makes
//!   zenoh wait rather than drop when it is full.
//! - Liveliness: every process declares a token on its `alive` key; [`ZenohTransport::alive`]
//!   follows the tokens of a region through a liveliness subscriber with history.
//! - Messages are bincode 2 with a size limit (the codec), checked on arrival.
//! - Memory is bounded under any traffic: zenoh drops, on arrival, messages larger than
//!   their channel's limit ([`size_limit`]: a full experience block, 4096 episodes, a control
//!   message; weights up to `max_message_bytes`), and every subscriber queues a bounded
//!   number of them ([`fifo_len`]). `geonav bench hostile` measures it.

use std::collections::BTreeSet;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use geonav_common::config::{Backend, TransportConfig, ZenohMode};
use geonav_common::wire::codec::{self, Expectation, MAX_EPISODES_PER_REPORT, RejectCounters};
use geonav_common::wire::keys::{Channel, KeySpace};
use geonav_common::wire::message::{Body, ExperienceBatch, ExperienceView, Header, Message};
use zenoh::bytes::ZBytes;
use zenoh::handlers::FifoChannelHandler;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::{Sample, SampleKind};
use zenoh::{Session, Wait};

use crate::block::{ExperienceBlock, check_dims};
use crate::resend::{BlockChannel, Delivery, ReliableExperience};
use crate::security::{ROUTER_USER, SessionOwner, secure, user_of};
use crate::{ExperiencePublisher, ExperienceSubscriber, Identity, MessagePublisher, MessageSubscriber, Transport, TransportError, accept};

/// A zenoh session and this process's liveliness token.
pub struct ZenohTransport {
    session: Session,
    identity: Identity,
    /// `transport.buffer`: subscriber queue lengths are derived from it ([`fifo_len`]).
    buffer: usize,
    _token: LivelinessToken,
    /// Liveliness subscribers by region, with the ids they have seen declared.
    watchers: Vec<(String, Subscriber<FifoChannelHandler<Sample>>, BTreeSet<String>)>,
}

/// `["a","b"]` (quotes and backslashes, which no endpoint has, are dropped).
fn json_list(items: &[String]) -> String {
    let quoted: Vec<String> = items.iter().map(|s| format!("\"{}\"", s.replace(['\\', '"'], ""))).collect();
    format!("[{}]", quoted.join(","))
}

/// How long a client's session waits for its router at start before it fails (then the
/// supervisor restarts the process).
pub const CLIENT_WAITS_FOR_ROUTER_MS: u64 = 60_000;

/// The zenoh configuration of one process (`owner`: who it is, for its security settings).
pub fn zenoh_config(cfg: &TransportConfig, owner: &SessionOwner<'_>) -> Result<zenoh::Config, TransportError> {
    let z = &cfg.zenoh;
    let mut c = zenoh::Config::default();
    let mut set = |key: &str, value: String| {
        c.insert_json5(key, &value).map_err(|e| TransportError::setup(format!("zenoh config {key} = {value}"), e))
    };
    set("mode", format!("\"{}\"", z.mode.name()))?;
    set("listen/endpoints", json_list(&z.listen))?;
    set("connect/endpoints", json_list(&z.connect))?;
    set("scouting/multicast/enabled", z.multicast_scouting.to_string())?;
    set("scouting/gossip/enabled", "false".into())?;
    // Dial again soon when a peer is not (or no longer) there: processes start in any order and
    // restart within a second (zenoh's default starts at 1 s and backs off to 4 s).
    set("connect/retry", "{period_init_ms: 100, period_max_ms: 1000, period_increase_factor: 2}".into())?;
    // A client waits for its router at start, dialling on the schedule above, for up to
    // CLIENT_WAITS_FOR_ROUTER_MS; zenoh's default for a client is not to wait at all, so a
    // process started a moment before its router (every host of a run starts at once) failed,
    // and its restarts, backing off, could outlast a router that was slow to come up. A peer
    // does not wait (it dials in the background).
    set("connect/timeout_ms", format!("{{router: -1, peer: -1, client: {CLIENT_WAITS_FOR_ROUTER_MS}}}"))?;
    set("transport/link/rx/max_message_size", z.max_message_bytes.to_string())?;
    set("low_pass_filter", low_pass_filter(owner.run).to_string())?;
    secure(&mut c, &z.security, owner)?;
    Ok(c)
}

/// The largest message a channel carries, bytes. Larger ones are dropped by zenoh on arrival
/// (they cannot be valid: an actor sends at most one full block per message, and at most
/// [`MAX_EPISODES_PER_REPORT`] episodes per report). Weights are bounded by
/// `transport.zenoh.max_message_bytes` alone.
pub fn size_limit(channel: Channel) -> Option<usize> {
    match channel {
        // A full block at the largest dimensions, plus the header and bincode's lengths.
        Channel::Exp => Some(std::mem::size_of::<ExperienceBlock>() + 4096),
        // An episode is at most 10 bytes encoded (f32, varint u32, bool).
        Channel::Stats => Some(MAX_EPISODES_PER_REPORT * 10 + 4096),
        Channel::Ctl => Some(4096),
        Channel::Policy | Channel::Teacher | Channel::Alive => None,
    }
}

/// How many messages a subscriber of `channel` queues before zenoh waits: experience,
/// statistics and control `buffer` x 64 (one buffer per possible sender); weights, which
/// supersede each other and are large, 4.
pub fn fifo_len(channel: Channel, buffer: usize) -> usize {
    match channel {
        Channel::Policy | Channel::Teacher => 4,
        _ => buffer * 64,
    }
}

/// zenoh's `low_pass_filter` for the size limits of `run`'s channels, on arrival.
fn low_pass_filter(run: &str) -> serde_json::Value {
    let rules: Vec<serde_json::Value> = geonav_common::wire::keys::CHANNELS
        .iter()
        .filter_map(|&c| size_limit(c).map(|limit| (c, limit)))
        .map(|(c, limit)| {
            serde_json::json!({
                "id": format!("{}-size", c.as_str()), "flows": ["ingress"], "messages": ["put"],
                "key_exprs": [format!("geonav/{run}/{}/**", c.as_str())], "size_limit": limit
            })
        })
        .collect();
    serde_json::Value::Array(rules)
}

impl ZenohTransport {
    pub fn open(cfg: &TransportConfig, identity: Identity) -> Result<Self, TransportError> {
        let teacher = identity.sender.region.clone();
        let user = user_of(identity.sender.role, &teacher);
        let owner = SessionOwner {
            user: &user,
            run: identity.keys.run(),
            guards: std::slice::from_ref(&teacher),
            listens: !cfg.zenoh.listen.is_empty(),
        };
        let config = zenoh_config(cfg, &owner)?;
        let session = zenoh::open(config).wait().map_err(|e| TransportError::setup("zenoh session", e))?;
        let alive = identity.key(Channel::Alive, &identity.sender.region.clone())?.to_string();
        let token = session
            .liveliness()
            .declare_token(alive.clone())
            .wait()
            .map_err(|e| TransportError::setup(format!("zenoh liveliness token {alive}"), e))?;
        Ok(Self { session, identity, buffer: cfg.buffer, _token: token, watchers: Vec::new() })
    }

    /// Experience and episode statistics wait for a full link (`Block`: nothing dropped);
    /// weights, credits and joins, which are superseded or repeated anyway, are dropped when a
    /// link is full (`Drop`), so a learner never stalls on one partitioned actor.
    fn raw_publisher(&self, key: String, channel: Channel) -> Result<MatchedPublisher, TransportError> {
        let congestion = match channel {
            Channel::Exp | Channel::Stats => CongestionControl::Block,
            _ => CongestionControl::Drop,
        };
        let publisher = self
            .session
            .declare_publisher(key.clone())
            .congestion_control(congestion)
            .wait()
            .map_err(|e| TransportError::setup(format!("zenoh publisher {key}"), e))?;
        MatchedPublisher::new(key, publisher)
    }

    fn raw_subscriber(&self, key: String, channel: Channel) -> Result<Subscriber<FifoChannelHandler<Sample>>, TransportError> {
        self.session
            .declare_subscriber(key.clone())
            .with(zenoh::handlers::FifoChannel::new(fifo_len(channel, self.buffer)))
            .wait()
            .map_err(|e| TransportError::setup(format!("zenoh subscriber {key}"), e))
    }
}

impl Transport for ZenohTransport {
    fn identity(&self) -> &Identity {
        &self.identity
    }

    fn backend(&self) -> Backend {
        Backend::Zenoh
    }

    fn experience_publisher(&self, obs_dim: usize, act_dim: usize) -> Result<Box<dyn ExperiencePublisher>, TransportError> {
        check_dims(obs_dim, act_dim)?;
        let key = self.identity.key(Channel::Exp, &self.identity.sender.region)?.to_string();
        let publisher = self.raw_publisher(key, Channel::Exp)?;
        let mut block: Box<ExperienceBlock> = bytemuck::zeroed_box();
        block.reset(obs_dim, act_dim);
        Ok(Box::new(ReliableExperience::new(ZenohBlocks { publisher, block }, self.identity.clone())))
    }

    fn experience_subscriber(&self, expect: Expectation) -> Result<Box<dyn ExperienceSubscriber>, TransportError> {
        let region = expect.region.clone().ok_or_else(|| TransportError::Name("an experience subscriber needs a region".into()))?;
        let key = self.identity.meeting_point(Channel::Exp, &region)?;
        let subscriber = self.raw_subscriber(key.clone(), Channel::Exp)?;
        Ok(Box::new(ZenohExperienceSubscriber {
            key,
            keys: self.identity.keys.clone(),
            subscriber,
            expect,
            rejects: RejectCounters::default(),
        }))
    }

    fn publisher(&self, channel: Channel, region: &str) -> Result<Box<dyn MessagePublisher>, TransportError> {
        let key = self.identity.key(channel, region)?.to_string();
        let publisher = self.raw_publisher(key, channel)?;
        Ok(Box::new(ZenohMessagePublisher { publisher, identity: self.identity.clone(), seq: 0 }))
    }

    fn subscriber(&self, channel: Channel, expect: Expectation) -> Result<Box<dyn MessageSubscriber>, TransportError> {
        let region = expect.region.clone().ok_or_else(|| TransportError::Name("a subscriber needs a region".into()))?;
        let key = self.identity.meeting_point(channel, &region)?;
        let subscriber = self.raw_subscriber(key.clone(), channel)?;
        Ok(Box::new(ZenohMessageSubscriber {
            key,
            keys: self.identity.keys.clone(),
            channel,
            subscriber,
            expect,
            rejects: RejectCounters::default(),
        }))
    }

    fn alive(&mut self, region: &str) -> Result<BTreeSet<String>, TransportError> {
        if !self.watchers.iter().any(|(r, _, _)| r == region) {
            let pattern = self.identity.meeting_point(Channel::Alive, region)?;
            let sub = self
                .session
                .liveliness()
                .declare_subscriber(pattern.clone())
                .history(true)
                .with(zenoh::handlers::FifoChannel::new(1024))
                .wait()
                .map_err(|e| TransportError::setup(format!("zenoh liveliness subscriber {pattern}"), e))?;
            self.watchers.push((region.to_string(), sub, BTreeSet::new()));
        }
        let keys = self.identity.keys.clone();
        let (_, sub, seen) = self.watchers.iter_mut().find(|(r, _, _)| r == region).expect("inserted above");
        while let Some(sample) = sub.try_recv().map_err(|e| TransportError::receive("zenoh liveliness", e))? {
            let Some(key) = keys.parse(sample.key_expr().as_str()) else { continue };
            match sample.kind() {
                SampleKind::Put => seen.insert(key.id),
                SampleKind::Delete => seen.remove(&key.id),
            };
        }
        Ok(seen.clone())
    }
}

/// Experience blocks over zenoh: filled on the heap, encoded, put. A put only hands a batch to
/// the session, so every batch is kept until acknowledged ([`crate::resend`]).
struct ZenohBlocks {
    publisher: MatchedPublisher,
    block: Box<ExperienceBlock>,
}

impl BlockChannel for ZenohBlocks {
    /// The encoded batch (shared with the put, not copied).
    type Kept = ZBytes;

    fn block(&mut self) -> Result<&mut ExperienceBlock, TransportError> {
        Ok(&mut self.block)
    }

    fn send_block(&mut self, header: Header) -> (Result<Delivery, TransportError>, Option<ZBytes>) {
        let encoded = self.block.view().map_err(|e| TransportError::send(&self.publisher.key, format!("{e:?}"))).and_then(|view| {
            let msg = Message { header, body: Body::Experience(ExperienceBatch::from_view(&view)) };
            codec::encode(&msg).map(ZBytes::from).map_err(|e| TransportError::encode(&msg, e))
        });
        let (o, a) = (self.block.obs_dim as usize, self.block.act_dim as usize);
        self.block.reset(o, a);
        match encoded {
            Ok(bytes) => (self.publisher.put_bytes(bytes.clone()), Some(bytes)),
            Err(e) => (Err(e), None),
        }
    }

    fn send_again(&mut self, kept: &ZBytes) -> Result<Delivery, TransportError> {
        self.publisher.put_bytes(kept.clone())
    }
}

/// A publisher on one key that knows whether any subscriber matches it: a background
/// matching listener (which zenoh calls at once with the current status, then on every
/// change) keeps a flag, so a put does not query the routing tables.
struct MatchedPublisher {
    key: String,
    publisher: Publisher<'static>,
    matching: Arc<AtomicBool>,
}

impl MatchedPublisher {
    fn new(key: String, publisher: Publisher<'static>) -> Result<Self, TransportError> {
        let matching = Arc::new(AtomicBool::new(false));
        let flag = matching.clone();
        publisher
            .matching_listener()
            .callback(move |status| flag.store(status.matching(), Ordering::Release))
            .background()
            .wait()
            .map_err(|e| TransportError::setup(format!("zenoh matching listener {key}"), e))?;
        Ok(Self { key, publisher, matching })
    }

    /// Encodes and puts `msg`.
    fn put(&self, msg: &Message) -> Result<Delivery, TransportError> {
        self.put_bytes(codec::encode(msg).map_err(|e| TransportError::encode(msg, e))?.into())
    }

    /// Puts an encoded message; whether a subscriber matched the key says what it reached.
    fn put_bytes(&self, bytes: ZBytes) -> Result<Delivery, TransportError> {
        self.publisher.put(bytes).wait().map_err(|e| TransportError::send(&self.key, e))?;
        Ok(if self.matching.load(Ordering::Acquire) { Delivery::Reached } else { Delivery::NoReceiver })
    }
}

struct ZenohExperienceSubscriber {
    key: String,
    keys: KeySpace,
    subscriber: Subscriber<FifoChannelHandler<Sample>>,
    expect: Expectation,
    rejects: RejectCounters,
}

impl ExperienceSubscriber for ZenohExperienceSubscriber {
    fn drain(&mut self, max: usize, f: &mut dyn FnMut(&Header, &ExperienceView<'_>)) -> Result<usize, TransportError> {
        let mut n = 0;
        while n < max {
            let Some(sample) = self.subscriber.try_recv().map_err(|e| TransportError::receive(&self.key, e))? else {
                break;
            };
            if let Some(Message { header, body: Body::Experience(batch) }) =
                accept_sample(&sample, Channel::Exp, &self.keys, &self.expect, &mut self.rejects)
            {
                f(&header, &batch.view());
                n += 1;
            }
        }
        Ok(n)
    }

    fn rejects(&self) -> &RejectCounters {
        &self.rejects
    }
}

struct ZenohMessagePublisher {
    publisher: MatchedPublisher,
    identity: Identity,
    seq: u64,
}

impl MessagePublisher for ZenohMessagePublisher {
    fn send(&mut self, body: Body, policy_version: u64) -> Result<Delivery, TransportError> {
        let msg = Message { header: self.identity.header(self.seq, policy_version), body };
        self.seq += 1;
        self.publisher.put(&msg)
    }
}

struct ZenohMessageSubscriber {
    key: String,
    keys: KeySpace,
    channel: Channel,
    subscriber: Subscriber<FifoChannelHandler<Sample>>,
    expect: Expectation,
    rejects: RejectCounters,
}

impl MessageSubscriber for ZenohMessageSubscriber {
    fn drain(&mut self, max: usize, f: &mut dyn FnMut(Message)) -> Result<usize, TransportError> {
        let mut n = 0;
        while n < max {
            let Some(sample) = self.subscriber.try_recv().map_err(|e| TransportError::receive(&self.key, e))? else {
                break;
            };
            if let Some(m) = accept_sample(&sample, self.channel, &self.keys, &self.expect, &mut self.rejects) {
                f(m);
                n += 1;
            }
        }
        Ok(n)
    }

    fn rejects(&self) -> &RejectCounters {
        &self.rejects
    }
}

/// A bare zenoh session that puts arbitrary bytes on arbitrary keys, without waiting for
/// anyone (`Drop`): hostile traffic for `geonav bench hostile`.
pub struct RawPutter {
    session: Session,
}

impl RawPutter {
    pub fn open(cfg: &TransportConfig, owner: &SessionOwner<'_>) -> Result<Self, TransportError> {
        let session = zenoh::open(zenoh_config(cfg, owner)?).wait().map_err(|e| TransportError::setup("zenoh session", e))?;
        Ok(Self { session })
    }

    /// Whether zenoh took the put (it may still drop it on a full link).
    pub fn put(&self, key: &str, bytes: Vec<u8>) -> bool {
        self.session.put(key, bytes).congestion_control(CongestionControl::Drop).wait().is_ok()
    }
}

/// The shared receive path ([`accept`]) of a zenoh sample, which must also have arrived on
/// its sender's own key.
fn accept_sample(
    sample: &Sample,
    channel: Channel,
    keys: &KeySpace,
    expect: &Expectation,
    rejects: &mut RejectCounters,
) -> Option<Message> {
    accept(&sample.payload().to_bytes(), channel, expect, rejects).filter(|m| owns_key(keys, sample, m, rejects))
}

/// Whether `message` arrived on its sender's own key (`exp/A/3` for actor A.3): a process
/// that may publish on some keys of its region cannot pass its messages off as another's.
/// Anything else is counted as `forged_sender` and dropped.
fn owns_key(keys: &KeySpace, sample: &Sample, message: &Message, rejects: &mut RejectCounters) -> bool {
    let s = &message.header.sender;
    let key = sample.key_expr().as_str();
    let owned = keys.parse(key).is_some_and(|k| k.region == s.region && k.id == KeySpace::peer_id(s.role, s.index));
    if !owned {
        rejects.record(&codec::Reject::ForgedSender { sender: format!("{:?} {}.{}", s.role, s.region, s.index), key: key.to_string() });
    }
    owned
}

/// Runs a zenoh router (`transport.zenoh.mode = "router"` and its `listen` endpoints, with the
/// same security settings as every other process) until `stop` is set: the embedded router of
/// a topology's `[router]`, which every learner and actor dials as a client.
/// It guards the keys of `teachers` of `run` when access control is on.
pub fn serve_router(
    cfg: &TransportConfig,
    run: &str,
    teachers: &[String],
    stop: &std::sync::atomic::AtomicBool,
) -> Result<(), TransportError> {
    if cfg.zenoh.mode != ZenohMode::Router || cfg.zenoh.listen.is_empty() {
        return Err(TransportError::Name(format!(
            "a router needs transport.zenoh.mode = \"router\" and listen endpoints (got mode {:?}, listen {:?})",
            cfg.zenoh.mode, cfg.zenoh.listen
        )));
    }
    KeySpace::new(run).map_err(|e| TransportError::Name(e.to_string()))?;
    let owner = SessionOwner { user: ROUTER_USER, run, guards: teachers, listens: true };
    let session = zenoh::open(zenoh_config(cfg, &owner)?).wait().map_err(|e| TransportError::setup("zenoh router", e))?;
    tracing::info!(listen = ?cfg.zenoh.listen, zid = %session.zid(), "router up");
    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    session.close().wait().map_err(|e| TransportError::setup("closing the zenoh router", e))
}

#[cfg(test)]
mod tests {
    use geonav_common::observation::MAX_OBS_DIM;
    use geonav_common::wire::message::{Control, EpisodeStat, EpisodeStats, ExperienceBatch, Header, MAGIC, Role, Sender, WIRE_VERSION};

    use super::*;
    use crate::block::{BLOCK_CAPACITY, MAX_ACT_DIM};

    /// The largest header: every number at its widest varint.
    fn header() -> Header {
        Header {
            magic: MAGIC,
            version: WIRE_VERSION,
            run_id: u64::MAX,
            sender: Sender { role: Role::Actor, region: "R".repeat(64), index: u32::MAX },
            incarnation: u64::MAX,
            seq: u64::MAX,
            policy_version: u64::MAX,
            sent_ns: u64::MAX,
        }
    }

    fn encoded(body: Body) -> usize {
        codec::encode(&Message { header: header(), body }).unwrap().len()
    }

    #[test]
    fn the_largest_valid_message_of_every_channel_passes_its_size_limit() {
        let (n, o, a) = (BLOCK_CAPACITY, MAX_OBS_DIM, MAX_ACT_DIM);
        let batch = ExperienceBatch {
            obs_dim: o as u16,
            act_dim: a as u16,
            obs: vec![1.0; n * o],
            actions: vec![1.0; n * a],
            rewards: vec![1.0; n],
            next_obs: vec![1.0; n * o],
            terminated: vec![1; n],
        };
        let exp = encoded(Body::Experience(batch));
        let stats = encoded(Body::Stats(EpisodeStats {
            episodes: vec![EpisodeStat { episodic_return: f32::MAX, length: u32::MAX, success: true }; MAX_EPISODES_PER_REPORT],
        }));
        let ctl = encoded(Body::Control(Control::Credits {
            actor: u32::MAX,
            incarnation: u64::MAX,
            granted: u64::MAX,
            random_until: u64::MAX,
            acked: u64::MAX,
        }));
        for (channel, size) in [(Channel::Exp, exp), (Channel::Stats, stats), (Channel::Ctl, ctl)] {
            let limit = size_limit(channel).unwrap();
            assert!(size <= limit, "{channel:?}: a valid message of {size} bytes exceeds the {limit}-byte limit");
        }
    }
}
