//! What a learner knows of each actor incarnation: the sequence numbers it has seen (to drop
//! duplicates, count the batches still missing and acknowledge the rest), the credits it
//! granted and the transitions it received.
//!
//! Batches may arrive late and out of order: an actor sends again what was not acknowledged
//! when a link broke (a partition closes the zenoh session and drops what was queued on it).
//! A batch that fills a gap is fresh; one seen before is a duplicate and dropped. An actor
//! that went silent is retired (its unused credits return to the pool) but remembered, so if
//! that same incarnation comes back its sequence numbers and grants carry on.

use std::collections::{BTreeMap, BTreeSet};
use std::time::Instant;

/// Missing sequence numbers remembered per actor (older ones stay counted as lost).
const MAX_MISSING: usize = 4096;

/// One actor incarnation.
#[derive(Clone, Debug)]
pub struct ActorLedger {
    pub index: u32,
    pub incarnation: u64,
    last_seq: Option<u64>,
    /// Sequence numbers below `last_seq` that have not arrived.
    missing: BTreeSet<u64>,
    pub received: u64,
    pub granted: u64,
    pub random_until: u64,
    pub last_heard: Instant,
    /// `granted` and `acked` as last sent to the actor (a grant is resent when they change).
    pub announced: u64,
    pub announced_acked: u64,
    pub announced_at: Option<Instant>,
}

impl ActorLedger {
    /// Credits granted and not yet used.
    pub fn outstanding(&self) -> u64 {
        self.granted.saturating_sub(self.received)
    }

    /// Every batch with a lower sequence number has arrived.
    pub fn acked(&self) -> u64 {
        match (self.missing.first(), self.last_seq) {
            (Some(m), _) => *m,
            (None, Some(last)) => last + 1,
            (None, None) => 0,
        }
    }
}

/// What an arriving batch is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arrival {
    /// New; `gap` batches were skipped before it (missing until they are sent again).
    Fresh { gap: u64 },
    /// Seen before: dropped.
    Duplicate,
}

/// Every known actor incarnation of one region, by actor index.
#[derive(Clone, Debug, Default)]
pub struct Ledgers {
    pub actors: BTreeMap<u32, ActorLedger>,
    /// Retired actors, kept in case the same incarnation comes back (after a partition).
    retired: BTreeMap<u32, ActorLedger>,
    pub duplicates: u64,
    /// Batches missing now (skipped and not sent again yet, or lost for good).
    pub gaps: u64,
    /// Fresh batches taken in (by this learner process).
    pub batches: u64,
}

impl Ledgers {
    /// The ledger of `(index, incarnation)`; a new incarnation of an index replaces the old one
    /// (that process is gone: its credits are void), a retired one comes back as it was.
    pub fn entry(&mut self, index: u32, incarnation: u64) -> &mut ActorLedger {
        if !self.actors.contains_key(&index)
            && let Some(old) = self.retired.remove(&index).filter(|l| l.incarnation == incarnation)
        {
            tracing::info!(actor = index, "actor {index} is back");
            self.actors.insert(index, old);
        }
        let fresh = || ActorLedger {
            index,
            incarnation,
            last_seq: None,
            missing: BTreeSet::new(),
            received: 0,
            granted: 0,
            random_until: 0,
            last_heard: Instant::now(),
            announced: 0,
            announced_acked: 0,
            announced_at: None,
        };
        let e = self.actors.entry(index).or_insert_with(fresh);
        if e.incarnation != incarnation {
            tracing::info!(actor = index, incarnation = format!("{incarnation:016x}"), "a new incarnation of actor {index}");
            self.gaps -= e.missing.len() as u64;
            *e = fresh();
        }
        e.last_heard = Instant::now();
        e
    }

    /// Records batch `seq` of `len` transitions from `(index, incarnation)`.
    pub fn arrive(&mut self, index: u32, incarnation: u64, seq: u64, len: u64) -> Arrival {
        let e = self.entry(index, incarnation);
        let (arrival, gap_change) = match e.last_seq {
            Some(last) if seq <= last => {
                if e.missing.remove(&seq) {
                    (Arrival::Fresh { gap: 0 }, -1i64)
                } else {
                    (Arrival::Duplicate, 0)
                }
            }
            Some(last) => {
                let gap = seq - last - 1;
                let room = MAX_MISSING.saturating_sub(e.missing.len());
                e.missing.extend((last + 1..seq).rev().take(room));
                e.last_seq = Some(seq);
                (Arrival::Fresh { gap }, gap as i64)
            }
            None => {
                e.last_seq = Some(seq);
                (Arrival::Fresh { gap: 0 }, 0)
            }
        };
        match arrival {
            Arrival::Fresh { .. } => {
                e.received += len;
                self.batches += 1;
                self.gaps = (self.gaps as i64 + gap_change).max(0) as u64;
            }
            Arrival::Duplicate => self.duplicates += 1,
        }
        arrival
    }

    /// Credits granted and not used, over every actor.
    pub fn outstanding(&self) -> u64 {
        self.actors.values().map(ActorLedger::outstanding).sum()
    }

    /// Retires actors for which `gone` holds (their unused credits return to the pool);
    /// returns their indices.
    pub fn retire(&mut self, mut gone: impl FnMut(&ActorLedger) -> bool) -> Vec<u32> {
        let out: Vec<u32> = self.actors.values().filter(|l| gone(l)).map(|l| l.index).collect();
        for i in &out {
            if let Some(mut l) = self.actors.remove(i) {
                l.granted = l.received;
                self.retired.insert(*i, l);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplicates_are_dropped_and_gaps_counted_per_incarnation() {
        let mut l = Ledgers::default();
        assert_eq!(l.arrive(0, 7, 0, 16), Arrival::Fresh { gap: 0 });
        assert_eq!(l.arrive(0, 7, 1, 16), Arrival::Fresh { gap: 0 });
        assert_eq!(l.arrive(0, 7, 1, 16), Arrival::Duplicate);
        assert_eq!(l.arrive(0, 7, 0, 16), Arrival::Duplicate);
        assert_eq!(l.arrive(0, 7, 4, 16), Arrival::Fresh { gap: 2 });
        assert_eq!((l.duplicates, l.gaps, l.actors[&0].received, l.actors[&0].acked()), (2, 2, 48, 2));
        // Sent again: the gap fills, out of order; a second copy is a duplicate.
        assert_eq!(l.arrive(0, 7, 3, 16), Arrival::Fresh { gap: 0 });
        assert_eq!(l.arrive(0, 7, 3, 16), Arrival::Duplicate);
        assert_eq!((l.gaps, l.actors[&0].acked()), (1, 2));
        assert_eq!(l.arrive(0, 7, 2, 16), Arrival::Fresh { gap: 0 });
        assert_eq!((l.gaps, l.actors[&0].acked(), l.actors[&0].received, l.batches), (0, 5, 80, 5));
        // The actor restarts: its sequence starts again at 0.
        assert_eq!(l.arrive(0, 8, 0, 5), Arrival::Fresh { gap: 0 });
        assert_eq!(l.actors[&0].received, 5);
        l.entry(1, 3).granted = 20;
        assert_eq!(l.outstanding(), 20);
        assert_eq!(l.retire(|a| a.index == 1), vec![1]);
        assert_eq!(l.outstanding(), 0);
    }

    #[test]
    fn a_retired_actor_that_comes_back_carries_on() {
        let mut l = Ledgers::default();
        for seq in 0..3 {
            l.arrive(4, 9, seq, 32);
        }
        l.entry(4, 9).granted = 128;
        assert_eq!(l.retire(|_| true), vec![4]);
        assert_eq!(l.outstanding(), 0, "its unused credits went back to the pool");
        // Its batch 3 was in flight: it arrives after the partition, and batch 2 again.
        assert_eq!(l.arrive(4, 9, 3, 32), Arrival::Fresh { gap: 0 });
        assert_eq!(l.arrive(4, 9, 2, 32), Arrival::Duplicate);
        assert_eq!((l.actors[&4].received, l.actors[&4].acked(), l.actors[&4].granted), (128, 4, 96));
        // A new incarnation of the index starts afresh and forgets the old one's gaps.
        l.arrive(4, 9, 6, 32);
        assert_eq!(l.gaps, 2);
        l.arrive(4, 10, 0, 32);
        assert_eq!((l.gaps, l.actors[&4].received), (0, 32));
    }
}
