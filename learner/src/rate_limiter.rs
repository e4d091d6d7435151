//! The learner's rate limiter, after Reverb's `SampleToInsertRatio`: samples per insert =
//! `td3.batch_size * td3.updates_per_step` (256 by default: the paper's one update of 256 per
//! env step). Updates may run only as far as the inserted experience allows; inserts may run
//! ahead of the updates by at most `system.rate_error_band` transitions, enforced by the
//! credits the learner grants its actors. During the warm-up inserts flow freely up to
//! `warmup_until`, and the first `random_until` transitions are uniformly random.
//!
//! With one actor this reproduces the serial loop's schedule: after `t` inserted transitions
//! with `t > warmup_until`, `t - warmup_until` updates (times `updates_per_step`) are due,
//! and the actor is at most the band ahead of them.

/// Counters and limits of one learner.
#[derive(Clone, Debug)]
pub struct RateLimiter {
    /// Transitions inserted so far (the run's env steps).
    pub inserted: u64,
    /// Updates done so far.
    pub updates: u64,
    /// No updates until this many transitions are in (the warm-up).
    pub warmup_until: u64,
    /// Transitions before this global position are uniformly random.
    pub random_until: u64,
    /// Updates when the warm-up ended (a resumed run's count).
    pub updates_at_warmup: u64,
    pub updates_per_step: u64,
    pub band: u64,
    pub total: u64,
    /// `false`: no updates and no limit (throughput benchmarks).
    pub train: bool,
}

impl RateLimiter {
    /// Updates the inserted experience allows in total.
    pub fn updates_due(&self) -> u64 {
        if !self.train {
            return self.updates;
        }
        self.updates_at_warmup + self.inserted.saturating_sub(self.warmup_until) * self.updates_per_step
    }

    /// Updates that may run now.
    pub fn updates_ready(&self) -> u64 {
        self.updates_due().saturating_sub(self.updates)
    }

    /// How far (in transitions) inserts plus outstanding credits may reach.
    pub fn insert_allowance(&self) -> u64 {
        if !self.train {
            return self.total;
        }
        let done_since_warmup = self.updates.saturating_sub(self.updates_at_warmup) / self.updates_per_step;
        (self.warmup_until + done_since_warmup + self.band).max(self.warmup_until).min(self.total)
    }

    /// The budget is spent: every transition is in and every due update done.
    pub fn finished(&self) -> bool {
        self.inserted >= self.total && self.updates >= self.updates_due()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limiter() -> RateLimiter {
        RateLimiter {
            inserted: 0,
            updates: 0,
            warmup_until: 100,
            random_until: 100,
            updates_at_warmup: 0,
            updates_per_step: 1,
            band: 16,
            total: 1000,
            train: true,
        }
    }

    #[test]
    fn the_warm_up_flows_freely_then_inserts_track_updates_within_the_band() {
        let mut r = limiter();
        assert_eq!((r.insert_allowance(), r.updates_ready()), (116, 0), "warm-up, plus the band");
        r.inserted = 100;
        assert_eq!(r.updates_ready(), 0, "update t happens after insert t > warmup_until");
        r.inserted = 116;
        assert_eq!((r.updates_ready(), r.insert_allowance()), (16, 116));
        r.updates = 10;
        assert_eq!((r.updates_ready(), r.insert_allowance()), (6, 126));
        r.inserted = 1000;
        r.updates = 900;
        assert!(r.finished());
        r.updates = 899;
        assert!(!r.finished());
    }

    #[test]
    fn more_updates_per_step_and_a_resumed_count() {
        let mut r =
            RateLimiter { updates_per_step: 2, updates_at_warmup: 500, updates: 500, inserted: 300, warmup_until: 300, ..limiter() };
        r.inserted = 310;
        assert_eq!(r.updates_ready(), 20);
        r.updates = 520;
        assert_eq!(r.insert_allowance(), 300 + 10 + 16);
    }

    #[test]
    fn without_training_nothing_limits_inserts() {
        let r = RateLimiter { train: false, ..limiter() };
        assert_eq!((r.insert_allowance(), r.updates_ready()), (1000, 0));
    }
}
