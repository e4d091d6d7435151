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
//! What a backend supplies is a [`BlockChannel`]: how a block is filled and sent, what copy of
//! it to keep, and how a kept copy is sent again.
//! - zenoh: a put only hands the batch to a session; a link that breaks drops what was queued
//!   on it, so every batch is kept (as its encoded message) until acknowledged.
//! - iceoryx2 keeps nothing, and its blocks go out without a copy. A batch in a live learner's
//!   shared-memory queue is lost only with that learner, and a send reaches nobody, or fails
//!   at its deadline, only when the learner is gone (flow control keeps a live learner's queue
//!   from filling): its successor is a new incarnation, which wants none of the old batches.

use std::collections::VecDeque;

use geonav_common::wire::message::Header;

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
    /// What is kept of a sent batch to send it again (zenoh: its encoded bytes; iceoryx2,
    /// which keeps nothing: a type with no values).
    type Kept;
    /// The block being filled.
    fn block(&mut self) -> Result<&mut ExperienceBlock, TransportError>;
    /// Sends the block being filled under `header` and starts an empty one. Returns what the
    /// send reached, and the copy to keep until acknowledged where a handed-over batch may
    /// still be lost (`None` where it cannot).
    fn send_block(&mut self, header: Header) -> (Result<Delivery, TransportError>, Option<Self::Kept>);
    /// Sends a kept copy again; the block being filled is left alone.
    fn send_again(&mut self, kept: &Self::Kept) -> Result<Delivery, TransportError>;
}

/// An experience publisher that keeps what may still be lost: [`BlockChannel`] plus the
/// protocol above.
pub(crate) struct ReliableExperience<C: BlockChannel> {
    channel: C,
    identity: Identity,
    next_seq: u64,
    /// Sent and not acknowledged, oldest first, by sequence number.
    unacknowledged: VecDeque<(u64, C::Kept)>,
}

impl<C: BlockChannel> ReliableExperience<C> {
    pub(crate) fn new(channel: C, identity: Identity) -> Self {
        Self { channel, identity, next_seq: 0, unacknowledged: VecDeque::new() }
    }

    fn keep(&mut self, seq: u64, kept: C::Kept) {
        if self.unacknowledged.len() == MAX_UNACKNOWLEDGED {
            self.unacknowledged.pop_front();
        }
        self.unacknowledged.push_back((seq, kept));
    }
}

impl<C: BlockChannel> ExperiencePublisher for ReliableExperience<C> {
    fn block(&mut self) -> Result<&mut ExperienceBlock, TransportError> {
        self.channel.block()
    }

    fn send(&mut self, policy_version: u64) -> Result<Option<Delivery>, TransportError> {
        if self.channel.block()?.is_empty() {
            return Ok(None);
        }
        let seq = self.next_seq;
        self.next_seq += 1;
        let (outcome, kept) = self.channel.send_block(self.identity.header(seq, policy_version));
        if let Some(kept) = kept {
            self.keep(seq, kept);
        }
        outcome.map(Some)
    }

    fn acknowledge(&mut self, seq: u64) {
        while self.unacknowledged.front().is_some_and(|(kept_seq, _)| *kept_seq < seq) {
            self.unacknowledged.pop_front();
        }
    }

    fn resend_unacknowledged(&mut self) -> Result<usize, TransportError> {
        for (_, kept) in &self.unacknowledged {
            self.channel.send_again(kept)?;
        }
        Ok(self.unacknowledged.len())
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

    /// A channel that records what it sent, answers with a scripted outcome, and keeps a copy
    /// (here its sequence number) of every batch when `keeps` (as zenoh does) or none (as
    /// iceoryx2).
    struct Recording {
        block: Box<ExperienceBlock>,
        keeps: bool,
        sent: Vec<(u64, bool)>,
        outcome: fn() -> Result<Delivery, TransportError>,
    }

    impl BlockChannel for Recording {
        type Kept = u64;

        fn block(&mut self) -> Result<&mut ExperienceBlock, TransportError> {
            Ok(&mut self.block)
        }

        fn send_block(&mut self, header: Header) -> (Result<Delivery, TransportError>, Option<u64>) {
            self.sent.push((header.seq, false));
            self.block.reset(3, 2);
            ((self.outcome)(), self.keeps.then_some(header.seq))
        }

        fn send_again(&mut self, seq: &u64) -> Result<Delivery, TransportError> {
            self.sent.push((*seq, true));
            (self.outcome)()
        }
    }

    fn recording(keeps: bool, outcome: fn() -> Result<Delivery, TransportError>) -> ReliableExperience<Recording> {
        let mut block: Box<ExperienceBlock> = bytemuck::zeroed_box();
        block.reset(3, 2);
        let identity = Identity::new("resend-test", Role::Actor, "A", 0).unwrap();
        ReliableExperience::new(Recording { block, keeps, sent: Vec::new(), outcome }, identity)
    }

    fn fill_and_send(p: &mut dyn ExperiencePublisher, rows: usize) -> Result<Option<Delivery>, TransportError> {
        for _ in 0..rows {
            p.block()?.push(&[1.0, 2.0, 3.0], &[0.5, -0.5], 1.0, &[1.0, 2.0, 3.0], false);
        }
        p.send(7)
    }

    #[test]
    fn kept_batches_are_sent_again_in_order_until_acknowledged() {
        let mut p = recording(true, || Ok(Delivery::Reached));
        for _ in 0..3 {
            assert_eq!(fill_and_send(&mut p, 2).unwrap(), Some(Delivery::Reached));
        }
        assert_eq!(p.unacknowledged(), 3);
        p.acknowledge(1);
        assert_eq!(p.resend_unacknowledged().unwrap(), 2);
        p.acknowledge(3);
        assert_eq!(p.resend_unacknowledged().unwrap(), 0);
        assert_eq!(p.channel.sent, [(0, false), (1, false), (2, false), (1, true), (2, true)]);
    }

    #[test]
    fn a_failed_send_is_kept_and_sent_again() {
        let mut p = recording(true, || Err(TransportError::send("test", "link down")));
        assert!(fill_and_send(&mut p, 1).is_err());
        p.channel.outcome = || Ok(Delivery::Reached);
        assert_eq!(p.resend_unacknowledged().unwrap(), 1);
        assert_eq!(p.channel.sent, [(0, false), (0, true)]);
    }

    #[test]
    fn an_empty_block_is_not_sent_and_uses_no_sequence_number() {
        let mut p = recording(true, || Ok(Delivery::Reached));
        assert_eq!(p.send(0).unwrap(), None);
        fill_and_send(&mut p, 1).unwrap();
        assert_eq!(p.channel.sent, [(0, false)]);
    }

    #[test]
    fn a_new_learner_incarnation_gets_none_of_the_old_batches() {
        let mut p = recording(true, || Ok(Delivery::NoReceiver));
        fill_and_send(&mut p, 1).unwrap();
        p.forget_unacknowledged();
        assert_eq!(p.resend_unacknowledged().unwrap(), 0);
    }

    #[test]
    fn at_most_the_window_is_kept_and_the_oldest_go_first() {
        let mut p = recording(true, || Ok(Delivery::Reached));
        for _ in 0..MAX_UNACKNOWLEDGED + 5 {
            fill_and_send(&mut p, 1).unwrap();
        }
        assert_eq!(p.unacknowledged(), MAX_UNACKNOWLEDGED);
        assert_eq!(p.unacknowledged.front().map(|(seq, _)| *seq), Some(5));
    }

    #[test]
    fn a_channel_that_keeps_no_copies_has_nothing_to_send_again() {
        let mut p = recording(false, || Ok(Delivery::NoReceiver));
        assert_eq!(fill_and_send(&mut p, 1).unwrap(), Some(Delivery::NoReceiver));
        assert_eq!((p.unacknowledged(), p.resend_unacknowledged().unwrap()), (0, 0));
        assert_eq!(p.channel.sent, [(0, false)]);
    }
}
