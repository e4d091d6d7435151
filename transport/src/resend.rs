//! The one reliability protocol of experience, for both backends.
//!
//! An actor numbers its batches (`seq`, from 0 per incarnation) and keeps each batch it sent
//! until the learner acknowledges it: the `acked` of the learner's credits says that every
//! batch below it has arrived. When the learner has been silent for a while the actor sends
//! the kept batches again, in order ([`ExperiencePublisher::resend_unacknowledged`]), and the
//! learner's ledger drops the copies it already has; a new learner incarnation wants none of
//! them ([`ExperiencePublisher::forget_unacknowledged`]). At most [`MAX_UNACKNOWLEDGED`] are
//! kept; older ones are forgotten, and counted missing by the learner if they were lost.
//!
//! What a backend supplies is a [`BlockChannel`]: how a block is filled, sent and sent again,
//! and whether handing a batch over is delivery.
//! - zenoh: a put only hands the batch to a session; a link that breaks drops what was queued
//!   on it, so every batch is kept until acknowledged.
//! - iceoryx2: a batch handed over lies in the live subscriber's shared-memory queue and is lost
//!   only with that subscriber (whose successor wants none of it), so only the batches that
//!   reached nobody, or whose send failed (a queue full past the send deadline), are kept.

use std::collections::VecDeque;

use geonav_common::wire::message::{Body, ExperienceBatch, Message};

use crate::{ExperienceBlock, ExperiencePublisher, Identity, TransportError};

/// Unacknowledged batches an actor keeps for sending again (about 10 MB at most).
pub const MAX_UNACKNOWLEDGED: usize = 1024;

/// What one send reached; the same on both backends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delivery {
    /// At least one receiver was subscribed, and the message was handed over for it (iceoryx2:
    /// placed in its queue; zenoh: put on a session with a matching subscriber, where a link
    /// that breaks later may still lose it).
    Reached,
    /// No receiver was subscribed: nobody got the message.
    NoReceiver,
}

impl Delivery {
    /// `Reached` when any receiver was there.
    pub fn from_receivers(receivers: usize) -> Self {
        if receivers > 0 { Delivery::Reached } else { Delivery::NoReceiver }
    }
}

/// A backend's way of moving experience blocks.
pub(crate) trait BlockChannel {
    /// Whether a batch that [`Delivery::Reached`] its receiver can no longer be lost (then it
    /// need not be kept).
    const HANDOVER_IS_DELIVERY: bool;
    /// The block being filled.
    fn block(&mut self) -> Result<&mut ExperienceBlock, TransportError>;
    /// Sends the block being filled, whose header and rows are `msg`, and starts an empty one.
    fn send_block(&mut self, msg: &Message) -> Result<Delivery, TransportError>;
    /// Sends `msg` (sent before) again; the block being filled is left alone.
    fn send_again(&mut self, msg: &Message) -> Result<Delivery, TransportError>;
}

/// An experience publisher that keeps what may still be lost: [`BlockChannel`] plus the
/// protocol above.
pub(crate) struct ReliableExperience<C: BlockChannel> {
    channel: C,
    identity: Identity,
    next_seq: u64,
    /// Sent and not acknowledged, oldest first.
    unacknowledged: VecDeque<Message>,
}

impl<C: BlockChannel> ReliableExperience<C> {
    pub(crate) fn new(channel: C, identity: Identity) -> Self {
        Self { channel, identity, next_seq: 0, unacknowledged: VecDeque::new() }
    }

    fn keep(&mut self, msg: Message) {
        if self.unacknowledged.len() == MAX_UNACKNOWLEDGED {
            self.unacknowledged.pop_front();
        }
        self.unacknowledged.push_back(msg);
    }

    /// Whether a send that returned `outcome` (`None`: it failed) can no longer be lost.
    fn delivered(outcome: Option<Delivery>) -> bool {
        C::HANDOVER_IS_DELIVERY && outcome == Some(Delivery::Reached)
    }
}

impl<C: BlockChannel> ExperiencePublisher for ReliableExperience<C> {
    fn block(&mut self) -> Result<&mut ExperienceBlock, TransportError> {
        self.channel.block()
    }

    fn send(&mut self, policy_version: u64) -> Result<Option<Delivery>, TransportError> {
        let block = self.channel.block()?;
        if block.is_empty() {
            return Ok(None);
        }
        let view = block.view().map_err(|e| TransportError::send("experience block", format!("{e:?}")))?;
        let rows = ExperienceBatch::from_view(&view);
        let msg = Message { header: self.identity.header(self.next_seq, policy_version), body: Body::Experience(rows) };
        self.next_seq += 1;
        let outcome = self.channel.send_block(&msg);
        if !Self::delivered(outcome.as_ref().ok().copied()) {
            self.keep(msg);
        }
        outcome.map(Some)
    }

    fn acknowledge(&mut self, seq: u64) {
        while self.unacknowledged.front().is_some_and(|m| m.header.seq < seq) {
            self.unacknowledged.pop_front();
        }
    }

    fn resend_unacknowledged(&mut self) -> Result<usize, TransportError> {
        let mut resent = 0;
        let mut i = 0;
        while i < self.unacknowledged.len() {
            let outcome = self.channel.send_again(&self.unacknowledged[i])?;
            resent += 1;
            if Self::delivered(Some(outcome)) {
                self.unacknowledged.remove(i);
            } else {
                i += 1;
            }
        }
        Ok(resent)
    }

    fn forget_unacknowledged(&mut self) {
        self.unacknowledged.clear();
    }

    fn unacknowledged(&self) -> usize {
        self.unacknowledged.len()
    }
}

#[cfg(test)]
mod tests {
    use geonav_common::wire::message::Role;

    use super::*;

    /// A channel that records what it sent and answers with a scripted outcome.
    struct Recording {
        block: Box<ExperienceBlock>,
        sent: Vec<(u64, bool)>,
        outcome: fn() -> Result<Delivery, TransportError>,
    }

    impl BlockChannel for Recording {
        const HANDOVER_IS_DELIVERY: bool = false;

        fn block(&mut self) -> Result<&mut ExperienceBlock, TransportError> {
            Ok(&mut self.block)
        }

        fn send_block(&mut self, msg: &Message) -> Result<Delivery, TransportError> {
            self.sent.push((msg.header.seq, false));
            self.block.reset(3, 2);
            (self.outcome)()
        }

        fn send_again(&mut self, msg: &Message) -> Result<Delivery, TransportError> {
            self.sent.push((msg.header.seq, true));
            (self.outcome)()
        }
    }

    /// The same channel, for which a batch that reached its receiver is delivered.
    struct Delivering(Recording);

    impl BlockChannel for Delivering {
        const HANDOVER_IS_DELIVERY: bool = true;

        fn block(&mut self) -> Result<&mut ExperienceBlock, TransportError> {
            self.0.block()
        }

        fn send_block(&mut self, msg: &Message) -> Result<Delivery, TransportError> {
            self.0.send_block(msg)
        }

        fn send_again(&mut self, msg: &Message) -> Result<Delivery, TransportError> {
            self.0.send_again(msg)
        }
    }

    fn recording(outcome: fn() -> Result<Delivery, TransportError>) -> Recording {
        let mut block: Box<ExperienceBlock> = bytemuck::zeroed_box();
        block.reset(3, 2);
        Recording { block, sent: Vec::new(), outcome }
    }

    fn identity() -> Identity {
        Identity::new("resend-test", Role::Actor, "A", 0).unwrap()
    }

    fn fill_and_send(p: &mut dyn ExperiencePublisher, rows: usize) -> Result<Option<Delivery>, TransportError> {
        for _ in 0..rows {
            p.block()?.push(&[1.0, 2.0, 3.0], &[0.5, -0.5], 1.0, &[1.0, 2.0, 3.0], false);
        }
        p.send(7)
    }

    #[test]
    fn kept_batches_are_sent_again_in_order_until_acknowledged() {
        let mut p = ReliableExperience::new(recording(|| Ok(Delivery::Reached)), identity());
        for _ in 0..3 {
            assert_eq!(fill_and_send(&mut p, 2).unwrap(), Some(Delivery::Reached));
        }
        assert_eq!(p.unacknowledged(), 3, "a handover is not delivery here: all kept");
        p.acknowledge(1);
        assert_eq!(p.resend_unacknowledged().unwrap(), 2);
        p.acknowledge(3);
        assert_eq!(p.resend_unacknowledged().unwrap(), 0);
        let sent = &p.channel.sent;
        assert_eq!(sent, &[(0, false), (1, false), (2, false), (1, true), (2, true)]);
    }

    #[test]
    fn an_empty_block_is_not_sent_and_uses_no_sequence_number() {
        let mut p = ReliableExperience::new(recording(|| Ok(Delivery::Reached)), identity());
        assert_eq!(p.send(0).unwrap(), None);
        fill_and_send(&mut p, 1).unwrap();
        assert_eq!(p.channel.sent, [(0, false)]);
    }

    #[test]
    fn a_new_learner_incarnation_gets_none_of_the_old_batches() {
        let mut p = ReliableExperience::new(recording(|| Ok(Delivery::NoReceiver)), identity());
        fill_and_send(&mut p, 1).unwrap();
        p.forget_unacknowledged();
        assert_eq!(p.resend_unacknowledged().unwrap(), 0);
    }

    #[test]
    fn at_most_the_window_is_kept_and_the_oldest_go_first() {
        let mut p = ReliableExperience::new(recording(|| Ok(Delivery::Reached)), identity());
        for _ in 0..MAX_UNACKNOWLEDGED + 5 {
            fill_and_send(&mut p, 1).unwrap();
        }
        assert_eq!(p.unacknowledged(), MAX_UNACKNOWLEDGED);
        assert_eq!(p.unacknowledged.front().map(|m| m.header.seq), Some(5));
    }

    #[test]
    fn where_handover_is_delivery_only_what_reached_nobody_or_failed_is_kept() {
        let mut p = ReliableExperience::new(Delivering(recording(|| Ok(Delivery::Reached))), identity());
        fill_and_send(&mut p, 1).unwrap();
        assert_eq!(p.unacknowledged(), 0);
        p.channel.0.outcome = || Ok(Delivery::NoReceiver);
        fill_and_send(&mut p, 1).unwrap();
        p.channel.0.outcome = || Err(TransportError::send("test", "queue full past the deadline"));
        assert!(fill_and_send(&mut p, 1).is_err());
        assert_eq!(p.unacknowledged(), 2);
        // The receiver is back: both go again, reach it, and are no longer kept.
        p.channel.0.outcome = || Ok(Delivery::Reached);
        assert_eq!(p.resend_unacknowledged().unwrap(), 2);
        assert_eq!(p.unacknowledged(), 0);
        assert_eq!(p.channel.0.sent, [(0, false), (1, false), (2, false), (1, true), (2, true)]);
    }
}
