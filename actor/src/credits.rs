//! The actor's side of the rate limit. A learner grants each actor incarnation a cumulative
//! number of transitions (`granted`); the actor sends until it has sent that many to that
//! learner incarnation. A grant from a new learner incarnation (the learner restarted) starts
//! the count afresh.

/// Grants from the current learner incarnation, and what was sent against them.
#[derive(Clone, Debug, Default)]
pub struct Credits {
    learner: Option<u64>,
    granted: u64,
    random_until: u64,
    sent: u64,
}

impl Credits {
    /// Applies a grant from learner incarnation `learner`.
    pub fn grant(&mut self, learner: u64, granted: u64, random_until: u64) {
        if self.learner != Some(learner) {
            if self.learner.is_some() {
                tracing::info!(learner = format!("{learner:016x}"), "a new learner incarnation: credits start afresh");
            }
            *self = Self { learner: Some(learner), granted: 0, random_until: 0, sent: 0 };
        }
        self.granted = self.granted.max(granted);
        self.random_until = self.random_until.max(random_until);
    }

    /// Transitions that may still be sent.
    pub fn available(&self) -> u64 {
        self.granted.saturating_sub(self.sent)
    }

    /// Whether transition number `sent + pending` is part of the random warm-up.
    pub fn is_random(&self, pending: u64) -> bool {
        self.sent + pending < self.random_until
    }

    pub fn record_sent(&mut self, n: u64) {
        self.sent += n;
    }

    pub fn learner(&self) -> Option<u64> {
        self.learner
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grants_are_cumulative_idempotent_and_reset_by_a_new_learner() {
        let mut c = Credits::default();
        assert_eq!(c.available(), 0);
        c.grant(1, 32, 16);
        c.grant(1, 32, 16); // repeated
        c.grant(1, 20, 0); // stale, out of order
        assert_eq!(c.available(), 32);
        assert!(c.is_random(15) && !c.is_random(16));
        c.record_sent(32);
        assert_eq!(c.available(), 0);
        c.grant(1, 64, 16);
        assert_eq!(c.available(), 32);
        c.grant(2, 16, 0); // the learner restarted
        assert_eq!((c.available(), c.learner()), (16, Some(2)));
        assert!(!c.is_random(0));
    }
}
