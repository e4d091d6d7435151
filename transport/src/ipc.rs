//! The `ipc` backend: iceoryx2 publish-subscribe in shared memory, one host.
//!
//! - Experience: a service of [`ExperienceBlock`]s per region (`geonav/<run>/exp/<region>/*`);
//!   actors loan a block, write transitions into it in place and send it; the learner reads it
//!   in place. No serialisation, no copy.
//! - Everything else (weights, statistics, control): a `[u8]` slice service per channel and
//!   region carrying the bincode encoding, with slices that grow by powers of two.
//! - Experience and statistics are never dropped silently: safe overflow is off, so a full
//!   subscriber buffer makes the sender retry; the retry has a deadline
//!   (`transport.send_timeout_ms`) after which the send fails with an error the caller
//!   counts, so a killed receiver never hangs its senders.
//! - Weights and control (credits, stop, joins) supersede or repeat each other: their services
//!   overwrite a full subscriber's oldest message (safe overflow), so a stopped or slow actor
//!   never holds up its learner; a subscriber keeps the newest two weights.
//! - Liveliness: every process is a node named by its `alive` key; [`IpcTransport::alive`]
//!   lists the nodes of a region, and removes the stale resources of dead ones.

use std::collections::BTreeSet;
use std::convert::Infallible;
use std::time::Duration;

use geonav_common::config::{Backend, TransportConfig};
use geonav_common::wire::codec::{self, Expectation, Reject, RejectCounters};
use geonav_common::wire::keys::Channel;
use geonav_common::wire::message::{Body, ExperienceView, Header, Message};
use iceoryx2::node::NodeView;
use iceoryx2::port::{BackpressureAction, BackpressureInfo};
use iceoryx2::prelude::*;
use iceoryx2::sample_mut::SampleMut;

use crate::block::{BlockDefect, ExperienceBlock};
use crate::resend::{BlockChannel, Delivery, ReliableExperience};
use crate::{ExperiencePublisher, ExperienceSubscriber, Identity, MessagePublisher, MessageSubscriber, Transport, TransportError, accept};

/// Publishers one service admits (actors of a region, plus learner, supervisor, distiller).
pub const MAX_PUBLISHERS: usize = 72;
/// Subscribers one service admits.
pub const MAX_SUBSCRIBERS: usize = 72;
/// Weights a subscriber keeps: the newest two (older ones are overwritten).
const WEIGHTS_BUFFER: usize = 2;
/// First slice length of a message publisher, bytes (grows by powers of two).
const INITIAL_SLICE: usize = 4096;

type Service = ipc::Service;
type PubSubBuilder<P> = iceoryx2::service::builder::publish_subscribe::Builder<P, (), Service>;
type PortFactory<P> = iceoryx2::service::port_factory::publish_subscribe::PortFactory<Service, P, ()>;

/// An iceoryx2 node and the settings its ports share.
pub struct IpcTransport {
    node: Node<Service>,
    identity: Identity,
    buffer: usize,
    send_timeout: Duration,
}

fn service_name(name: &str) -> Result<ServiceName, TransportError> {
    ServiceName::new(name).map_err(|e| TransportError::Name(format!("{name:?} as an iceoryx2 service name: {e:?}")))
}

fn retry_until(deadline: Duration) -> impl Fn(&BackpressureInfo) -> BackpressureAction + Send + 'static {
    move |info: &BackpressureInfo| {
        if info.elapsed_time < deadline { BackpressureAction::Retry } else { BackpressureAction::DiscardDataAndFail }
    }
}

impl IpcTransport {
    pub fn open(cfg: &TransportConfig, identity: Identity) -> Result<Self, TransportError> {
        iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
        let alive = identity.key(Channel::Alive, &identity.sender.region.clone())?.to_string();
        let name = NodeName::new(&alive).map_err(|e| TransportError::Name(format!("{alive:?} as an iceoryx2 node name: {e:?}")))?;
        // Signals stay ours (the roles stop cleanly on SIGTERM); creating a node also cleans
        // up nodes of processes that died.
        let node = NodeBuilder::new()
            .name(&name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Service>()
            .map_err(|e| TransportError::setup(format!("iceoryx2 node {alive}"), e))?;
        Ok(Self { node, identity, buffer: cfg.buffer, send_timeout: Duration::from_millis(cfg.send_timeout_ms) })
    }

    /// The service settings every geonav service shares, whatever its payload: lossless
    /// (no safe overflow) unless [`IpcTransport::message_service`] says otherwise.
    fn shared_settings<P: std::fmt::Debug + iceoryx2::prelude::IceoryxSend + ?Sized>(&self, b: PubSubBuilder<P>) -> PubSubBuilder<P> {
        b.enable_safe_overflow(false)
            .history_size(0)
            .subscriber_max_buffer_size(self.buffer)
            .subscriber_max_borrowed_samples(2)
            .max_publishers(MAX_PUBLISHERS)
            .max_subscribers(MAX_SUBSCRIBERS)
            .max_nodes(MAX_PUBLISHERS + MAX_SUBSCRIBERS)
    }

    fn experience_service(&self, region: &str) -> Result<(String, PortFactory<ExperienceBlock>), TransportError> {
        let name = self.identity.meeting_point(Channel::Exp, region)?;
        let builder = self.node.service_builder(&service_name(&name)?).publish_subscribe::<ExperienceBlock>();
        let service =
            self.shared_settings(builder).open_or_create().map_err(|e| TransportError::setup(format!("iceoryx2 service {name}"), e))?;
        Ok((name, service))
    }

    /// Experience and statistics are lossless: a full subscriber holds its senders back (flow
    /// control). Weights, credits, stops and joins supersede or repeat each other, so their
    /// services overwrite a subscriber's oldest message instead (safe overflow), and a
    /// stopped or slow receiver never holds up a learner; weights keep only the newest
    /// [`WEIGHTS_BUFFER`].
    fn message_service(&self, channel: Channel, region: &str) -> Result<(String, PortFactory<[u8]>), TransportError> {
        let name = self.identity.meeting_point(channel, region)?;
        let builder = self.node.service_builder(&service_name(&name)?).publish_subscribe::<[u8]>();
        let overwrites = matches!(channel, Channel::Ctl | Channel::Policy | Channel::Teacher);
        let builder = self.shared_settings(builder).enable_safe_overflow(overwrites).subscriber_max_buffer_size(self.buffer_of(channel));
        let service = builder.open_or_create().map_err(|e| TransportError::setup(format!("iceoryx2 service {name}"), e))?;
        Ok((name, service))
    }

    /// A subscriber's queue length on `channel`.
    fn buffer_of(&self, channel: Channel) -> usize {
        if matches!(channel, Channel::Policy | Channel::Teacher) { WEIGHTS_BUFFER } else { self.buffer }
    }
}

impl Transport for IpcTransport {
    fn identity(&self) -> &Identity {
        &self.identity
    }

    fn backend(&self) -> Backend {
        Backend::Ipc
    }

    fn experience_publisher(&self, obs_dim: usize, act_dim: usize) -> Result<Box<dyn ExperiencePublisher>, TransportError> {
        crate::block::check_dims(obs_dim, act_dim)?;
        let region = self.identity.sender.region.clone();
        let (name, service) = self.experience_service(&region)?;
        let publisher = service
            .publisher_builder()
            .max_loaned_samples(2)
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            .set_backpressure_handler(retry_until(self.send_timeout))
            .create()
            .map_err(|e| TransportError::setup(format!("iceoryx2 publisher on {name}"), e))?;
        let blocks = IpcBlocks { name, publisher, loaned: None, dims: (obs_dim, act_dim) };
        Ok(Box::new(ReliableExperience::new(blocks, self.identity.clone())))
    }

    fn experience_subscriber(&self, expect: Expectation) -> Result<Box<dyn ExperienceSubscriber>, TransportError> {
        let region = expect.region.clone().ok_or_else(|| TransportError::Name("an experience subscriber needs a region".into()))?;
        let (name, service) = self.experience_service(&region)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(self.buffer)
            .create()
            .map_err(|e| TransportError::setup(format!("iceoryx2 subscriber on {name}"), e))?;
        Ok(Box::new(IpcExperienceSubscriber { name, subscriber, expect, rejects: RejectCounters::default() }))
    }

    fn publisher(&self, channel: Channel, region: &str) -> Result<Box<dyn MessagePublisher>, TransportError> {
        let (name, service) = self.message_service(channel, region)?;
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(INITIAL_SLICE)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .max_loaned_samples(2)
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            .set_backpressure_handler(retry_until(self.send_timeout))
            .create()
            .map_err(|e| TransportError::setup(format!("iceoryx2 publisher on {name}"), e))?;
        Ok(Box::new(IpcMessagePublisher { name, publisher, identity: self.identity.clone(), seq: 0 }))
    }

    fn subscriber(&self, channel: Channel, expect: Expectation) -> Result<Box<dyn MessageSubscriber>, TransportError> {
        let region = expect.region.clone().ok_or_else(|| TransportError::Name("a subscriber needs a region".into()))?;
        let (name, service) = self.message_service(channel, &region)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(self.buffer_of(channel))
            .create()
            .map_err(|e| TransportError::setup(format!("iceoryx2 subscriber on {name}"), e))?;
        Ok(Box::new(IpcMessageSubscriber { name, channel, subscriber, expect, rejects: RejectCounters::default() }))
    }

    fn alive(&mut self, region: &str) -> Result<BTreeSet<String>, TransportError> {
        let prefix = format!("{}/", self.identity.meeting_point(Channel::Alive, region)?.trim_end_matches("/*"));
        let mut alive = BTreeSet::new();
        let mut dead = Vec::new();
        Node::<Service>::list(self.node.config(), |state| {
            match state {
                NodeState::Alive(view) => {
                    if let Some(id) = view.details().as_ref().and_then(|d| d.name().as_str().strip_prefix(&prefix)) {
                        alive.insert(id.to_string());
                    }
                }
                NodeState::Dead(view) => dead.push(view),
                NodeState::Inaccessible(_) | NodeState::Undefined(_) => {}
            }
            CallbackProgression::Continue
        })
        .map_err(|e| TransportError::receive("iceoryx2 node list", e))?;
        for view in dead {
            let name = view.details().as_ref().map(|d| d.name().as_str().to_string()).unwrap_or_default();
            match view.try_remove_stale_resources() {
                Ok(()) => tracing::info!(node = %name, "removed the stale resources of a dead iceoryx2 node"),
                Err(e) => tracing::debug!(node = %name, "dead node not cleaned up (yet): {e:?}"),
            }
        }
        Ok(alive)
    }
}

/// Experience blocks in shared memory: filled in place in a loaned sample and sent without a
/// copy. Nothing is kept for sending again ([`crate::resend`] says why).
struct IpcBlocks {
    name: String,
    publisher: iceoryx2::port::publisher::Publisher<Service, ExperienceBlock, ()>,
    loaned: Option<SampleMut<Service, ExperienceBlock, ()>>,
    dims: (usize, usize),
}

impl IpcBlocks {
    fn send(&mut self, header: &Header) -> Result<Delivery, TransportError> {
        let mut sample = self.loaned.take().ok_or_else(|| TransportError::send(&self.name, "no block is being filled"))?;
        sample.payload_mut().stamp(header);
        let receivers =
            sample.send().map_err(|e| TransportError::send(format!("{} (receiver full past the send timeout, or gone)", self.name), e))?;
        Ok(Delivery::from_receivers(receivers))
    }
}

impl BlockChannel for IpcBlocks {
    /// Nothing is kept (see [`crate::resend`]).
    type Kept = Infallible;

    fn block(&mut self) -> Result<&mut ExperienceBlock, TransportError> {
        if self.loaned.is_none() {
            let uninit = self.publisher.loan_uninit().map_err(|e| TransportError::send(format!("{} (loan)", self.name), e))?;
            // SAFETY: every field of ExperienceBlock is a plain integer or float (array), for
            // which any bit pattern is a valid value, and the sample lies in shared memory that
            // mmap zero-filled when the segment was created (and earlier blocks overwrote
            // since): its bytes are initialised memory. The header and `len` are reset below
            // before anything reads them; rows past `len` are never read.
            let mut sample = unsafe { uninit.assume_init() };
            let (o, a) = self.dims;
            sample.payload_mut().reset(o, a);
            self.loaned = Some(sample);
        }
        let sample = self.loaned.as_mut().expect("loaned above");
        Ok(sample.payload_mut())
    }

    fn send_block(&mut self, header: Header) -> (Result<Delivery, TransportError>, Option<Infallible>) {
        (self.send(&header), None)
    }

    fn send_again(&mut self, kept: &Infallible) -> Result<Delivery, TransportError> {
        match *kept {}
    }
}

struct IpcExperienceSubscriber {
    name: String,
    subscriber: iceoryx2::port::subscriber::Subscriber<Service, ExperienceBlock, ()>,
    expect: Expectation,
    rejects: RejectCounters,
}

fn defect(d: BlockDefect) -> Reject {
    match d {
        BlockDefect::Role(r) => Reject::Malformed(format!("role code {r}")),
        BlockDefect::Region => Reject::Malformed("region is not UTF-8 of at most 64 bytes".into()),
        BlockDefect::Shape(s) => Reject::BadShape(s),
    }
}

fn read_block<'a>(block: &'a ExperienceBlock, expect: &Expectation) -> Result<(Header, ExperienceView<'a>), Reject> {
    let header = block.header().map_err(defect)?;
    let view = block.view().map_err(defect)?;
    codec::validate_experience(&header, &view, expect)?;
    Ok((header, view))
}

impl ExperienceSubscriber for IpcExperienceSubscriber {
    fn drain(&mut self, max: usize, f: &mut dyn FnMut(&Header, &ExperienceView<'_>)) -> Result<usize, TransportError> {
        let mut n = 0;
        while n < max {
            let Some(sample) = self.subscriber.receive().map_err(|e| TransportError::receive(&self.name, e))? else {
                break;
            };
            match read_block(sample.payload(), &self.expect) {
                Ok((header, view)) => {
                    f(&header, &view);
                    n += 1;
                }
                Err(r) => self.rejects.record(&r),
            }
        }
        Ok(n)
    }

    fn rejects(&self) -> &RejectCounters {
        &self.rejects
    }
}

struct IpcMessagePublisher {
    name: String,
    publisher: iceoryx2::port::publisher::Publisher<Service, [u8], ()>,
    identity: Identity,
    seq: u64,
}

impl MessagePublisher for IpcMessagePublisher {
    fn send(&mut self, body: Body, policy_version: u64) -> Result<Delivery, TransportError> {
        let msg = Message { header: self.identity.header(self.seq, policy_version), body };
        let bytes = codec::encode(&msg).map_err(|e| TransportError::encode(&msg, e))?;
        self.seq += 1;
        let sample = self
            .publisher
            .loan_slice_uninit(bytes.len())
            .map_err(|e| TransportError::send(format!("{} (loan of {} bytes)", self.name, bytes.len()), e))?;
        let sample = sample.write_from_slice(&bytes);
        let receivers =
            sample.send().map_err(|e| TransportError::send(format!("{} (receiver full past the send timeout, or gone)", self.name), e))?;
        Ok(Delivery::from_receivers(receivers))
    }
}

struct IpcMessageSubscriber {
    name: String,
    channel: Channel,
    subscriber: iceoryx2::port::subscriber::Subscriber<Service, [u8], ()>,
    expect: Expectation,
    rejects: RejectCounters,
}

impl MessageSubscriber for IpcMessageSubscriber {
    fn drain(&mut self, max: usize, f: &mut dyn FnMut(Message)) -> Result<usize, TransportError> {
        let mut n = 0;
        while n < max {
            let Some(sample) = self.subscriber.receive().map_err(|e| TransportError::receive(&self.name, e))? else {
                break;
            };
            if let Some(m) = accept(sample.payload(), self.channel, &self.expect, &mut self.rejects) {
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
