//! How geonav processes talk: one small, synchronous interface ([`Transport`]) and two real
//! backends behind it, chosen by `[transport] backend`. Role crates never name an iceoryx2 or
//! zenoh type.
//!
//! # Layout
//! - [`identity`]: who this process is (run, role, region, index, incarnation) and the headers
//!   it stamps on what it sends.
//! - [`block`]: the `#[repr(C)]` experience block actors fill in place.
//! - [`ipc`]: iceoryx2 publish-subscribe in shared memory (one host, zero-copy experience).
//! - [`zenoh_net`]: zenoh pub/sub over TCP or TLS (any host).
//! - [`resend`]: the one reliability protocol of experience (sequence numbers, acknowledgement,
//!   sending again), which both backends use.
//! - [`security`]: zenoh TLS, user/password authentication and the run's access rules.
//! - [`credentials`]: a test CA, certificates and passwords for local use.
//! - [`error`]: what can go wrong, by name.
//!
//! Every role loop here is synchronous and CPU-bound (env steps, TD3 updates), so the
//! interface is poll-based: `drain` hands over whatever has arrived and never blocks, `send`
//! blocks at most `transport.send_timeout_ms`. There is no async code for iceoryx2 to be
//! bridged to; zenoh runs its own runtime threads behind its synchronous `Wait` API.

pub mod block;
pub mod credentials;
pub mod error;
pub mod identity;
pub mod ipc;
pub mod resend;
pub mod security;
pub mod zenoh_net;

use std::collections::BTreeSet;

use geonav_common::config::{Backend, TransportConfig};
use geonav_common::wire::codec::{Expectation, RejectCounters};
use geonav_common::wire::keys::Channel;
use geonav_common::wire::message::{Body, ExperienceView, Header, Message};

pub use block::{BLOCK_CAPACITY, ExperienceBlock};
pub use error::TransportError;
pub use identity::Identity;
pub use resend::Delivery;

/// Sends this process's experience, written in place into a block, and keeps what may still
/// be lost until the learner acknowledges it ([`resend`]: one protocol, both backends).
pub trait ExperiencePublisher {
    /// The block being filled: a loaned shared-memory sample (ipc) or a reused heap block
    /// (zenoh). Empty after every send.
    fn block(&mut self) -> Result<&mut ExperienceBlock, TransportError>;
    /// Stamps the block (the next sequence number, incarnation, `policy_version`, send time)
    /// and sends it; `None` when it was empty (nothing sent, no sequence number used).
    fn send(&mut self, policy_version: u64) -> Result<Option<Delivery>, TransportError>;
    /// The learner has every batch with a sequence number below `seq`: forget them.
    fn acknowledge(&mut self, seq: u64);
    /// Sends again, in order, every batch kept and not acknowledged yet (the learner drops
    /// what it already has). Returns how many.
    fn resend_unacknowledged(&mut self) -> Result<usize, TransportError>;
    /// Forgets every unacknowledged batch (a new learner incarnation wants none of them).
    fn forget_unacknowledged(&mut self);
    /// Batches kept for sending again.
    fn unacknowledged(&self) -> usize;
}

/// Receives the experience of every actor of one region.
pub trait ExperienceSubscriber {
    /// Hands at most `max` waiting, valid batches to `f` and returns how many; invalid ones
    /// are dropped and counted in [`ExperienceSubscriber::rejects`]. Never blocks.
    fn drain(&mut self, max: usize, f: &mut dyn FnMut(&Header, &ExperienceView<'_>)) -> Result<usize, TransportError>;
    fn rejects(&self) -> &RejectCounters;
}

/// Sends this process's messages on one channel.
pub trait MessagePublisher {
    /// Wraps `body` in this process's header and sends it; says whether any receiver was there.
    fn send(&mut self, body: Body, policy_version: u64) -> Result<Delivery, TransportError>;
}

/// Receives messages of one channel and region from every sender.
pub trait MessageSubscriber {
    /// Hands at most `max` waiting, valid messages to `f` (bad ones are counted). Never blocks.
    fn drain(&mut self, max: usize, f: &mut dyn FnMut(Message)) -> Result<usize, TransportError>;
    fn rejects(&self) -> &RejectCounters;
}

/// One process's connection to the others of its run.
pub trait Transport {
    fn identity(&self) -> &Identity;
    fn backend(&self) -> Backend;
    /// The publisher of this process's experience (`exp/<region>/<index>`), in blocks of
    /// `obs_dim` / `act_dim` transitions.
    fn experience_publisher(&self, obs_dim: usize, act_dim: usize) -> Result<Box<dyn ExperiencePublisher>, TransportError>;
    /// Every actor's experience for `expect.region`.
    fn experience_subscriber(&self, expect: Expectation) -> Result<Box<dyn ExperienceSubscriber>, TransportError>;
    /// A publisher of this process on `channel` in `region`.
    fn publisher(&self, channel: Channel, region: &str) -> Result<Box<dyn MessagePublisher>, TransportError>;
    /// Every sender's messages on `channel` in `region` (`expect.region` must match).
    fn subscriber(&self, channel: Channel, expect: Expectation) -> Result<Box<dyn MessageSubscriber>, TransportError>;
    /// The ids (`0`, `1`, ..., `learner`) of the live processes of `region`, as the transport
    /// sees them: zenoh liveliness tokens, iceoryx2 nodes whose process is alive. Dead
    /// iceoryx2 nodes found on the way are cleaned up.
    fn alive(&mut self, region: &str) -> Result<BTreeSet<String>, TransportError>;
}

/// Opens this process's transport.
pub fn connect(cfg: &TransportConfig, identity: Identity) -> Result<Box<dyn Transport>, TransportError> {
    Ok(match cfg.backend {
        Backend::Ipc => Box::new(ipc::IpcTransport::open(cfg, identity)?),
        Backend::Zenoh => Box::new(zenoh_net::ZenohTransport::open(cfg, identity)?),
    })
}

/// Whether a message of `body`'s kind belongs on `channel`; anything else is refused.
pub fn channel_carries(channel: Channel, body: &Body) -> bool {
    matches!(
        (channel, body),
        (Channel::Exp, Body::Experience(_))
            | (Channel::Policy | Channel::Teacher, Body::Policy(_))
            | (Channel::Stats, Body::Stats(_))
            | (Channel::Ctl, Body::Control(_))
    )
}

/// Decodes, validates and checks the channel of one message: the shared receive path.
pub fn accept(bytes: &[u8], channel: Channel, expect: &Expectation, rejects: &mut RejectCounters) -> Option<Message> {
    match geonav_common::wire::codec::decode(bytes, expect) {
        Ok(m) if channel_carries(channel, &m.body) => Some(m),
        Ok(m) => {
            rejects.record(&geonav_common::wire::codec::Reject::UnexpectedKind(m.body.kind()));
            None
        }
        Err(r) => {
            rejects.record(&r);
            None
        }
    }
}
