//! What a learner knows of each actor incarnation: the sequence numbers it has seen (to drop
//! duplicates and count gaps), the credits it granted and the transitions it received.

use std::collections::BTreeMap;
use std::time::Instant;

/// One actor incarnation.
#[derive(Clone, Debug)]
pub struct ActorLedger {
    pub index: u32,
    pub incarnation: u64,
    last_seq: Option<u64>,
    pub received: u64,
    pub granted: u64,
    pub random_until: u64,
    pub last_heard: Instant,
    /// `granted` as last sent to the actor (a grant is resent when it changes).
    pub announced: u64,
    pub announced_at: Option<Instant>,
}

impl ActorLedger {
    /// Credits granted and not yet used.
    pub fn outstanding(&self) -> u64 {
        self.granted.saturating_sub(self.received)
    }
}

/// What an arriving batch is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arrival {
    /// New; `gap` batches were skipped before it (lost on the way).
    Fresh { gap: u64 },
    /// Seen before (or older than the newest seen): dropped.
    Duplicate,
}

/// Every known actor incarnation of one region, by actor index.
#[derive(Clone, Debug, Default)]
pub struct Ledgers {
    pub actors: BTreeMap<u32, ActorLedger>,
    pub duplicates: u64,
    pub gaps: u64,
}

impl Ledgers {
    /// The ledger of `(index, incarnation)`; a new incarnation of an index replaces the old one
    /// (that process is gone: its credits are void).
    pub fn entry(&mut self, index: u32, incarnation: u64) -> &mut ActorLedger {
        let fresh = || ActorLedger {
            index,
            incarnation,
            last_seq: None,
            received: 0,
            granted: 0,
            random_until: 0,
            last_heard: Instant::now(),
            announced: 0,
            announced_at: None,
        };
        let e = self.actors.entry(index).or_insert_with(fresh);
        if e.incarnation != incarnation {
            tracing::info!(actor = index, incarnation = format!("{incarnation:016x}"), "a new incarnation of actor {index}");
            *e = fresh();
        }
        e.last_heard = Instant::now();
        e
    }

    /// Records batch `seq` of `len` transitions from `(index, incarnation)`.
    pub fn arrive(&mut self, index: u32, incarnation: u64, seq: u64, len: u64) -> Arrival {
        let e = self.entry(index, incarnation);
        let arrival = match e.last_seq {
            Some(last) if seq <= last => Arrival::Duplicate,
            Some(last) => Arrival::Fresh { gap: seq - last - 1 },
            None => Arrival::Fresh { gap: 0 },
        };
        if let Arrival::Fresh { gap } = arrival {
            e.last_seq = Some(seq);
            e.received += len;
            self.gaps += gap;
        } else {
            self.duplicates += 1;
        }
        arrival
    }

    /// Credits granted and not used, over every actor.
    pub fn outstanding(&self) -> u64 {
        self.actors.values().map(ActorLedger::outstanding).sum()
    }

    /// Forgets actors for which `gone` holds; returns their indices.
    pub fn retire(&mut self, mut gone: impl FnMut(&ActorLedger) -> bool) -> Vec<u32> {
        let out: Vec<u32> = self.actors.values().filter(|l| gone(l)).map(|l| l.index).collect();
        for i in &out {
            self.actors.remove(i);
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
        assert_eq!((l.duplicates, l.gaps, l.actors[&0].received), (2, 2, 48));
        // The actor restarts: its sequence starts again at 0.
        assert_eq!(l.arrive(0, 8, 0, 5), Arrival::Fresh { gap: 0 });
        assert_eq!(l.actors[&0].received, 5);
        l.entry(1, 3).granted = 20;
        assert_eq!(l.outstanding(), 20);
        assert_eq!(l.retire(|a| a.index == 1), vec![1]);
        assert_eq!(l.outstanding(), 0);
    }
}
