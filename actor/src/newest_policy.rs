//! The policy an actor acts with: the newest weights received. Versions increase within one
//! learner incarnation; weights from a new incarnation (a restarted learner, which may resume
//! at a lower version) replace the old ones whatever their version.

use geonav_common::nn::policy::{PolicyShape, PolicySnapshot};
use geonav_common::wire::message::PolicyWeights;

/// The weights in use.
#[derive(Default)]
pub struct NewestPolicy {
    current: Option<(u64, u64, PolicySnapshot)>,
    pub replaced: u64,
}

impl NewestPolicy {
    /// Offers weights published by learner incarnation `learner`; returns whether they were
    /// taken.
    pub fn offer(&mut self, learner: u64, weights: PolicyWeights, shape: PolicyShape) -> bool {
        let newer = match &self.current {
            None => true,
            Some((inc, version, _)) => *inc != learner || weights.version > *version,
        };
        if !newer {
            return false;
        }
        let Some(snapshot) = PolicySnapshot::from_flat(shape, &weights.params) else {
            return false;
        };
        self.current = Some((learner, weights.version, snapshot));
        self.replaced += 1;
        true
    }

    /// The version in use, if any.
    pub fn version(&self) -> Option<u64> {
        self.current.as_ref().map(|(_, v, _)| *v)
    }

    pub fn snapshot(&mut self) -> Option<&mut PolicySnapshot> {
        self.current.as_mut().map(|(_, _, s)| s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn weights(version: u64, value: f32, shape: PolicyShape) -> PolicyWeights {
        let n = shape.mlp().param_shapes().iter().map(|s| s.iter().product::<usize>()).sum();
        PolicyWeights { version, shape, params: vec![value; n] }
    }

    #[test]
    fn newer_versions_and_new_incarnations_replace_older_weights() {
        let shape = PolicyShape { obs_dim: 2, act_dim: 1, hidden: [3, 2] };
        let mut p = NewestPolicy::default();
        assert!(p.offer(1, weights(5, 0.1, shape), shape));
        assert!(!p.offer(1, weights(4, 0.2, shape), shape), "older, same learner");
        assert!(p.offer(1, weights(6, 0.2, shape), shape));
        assert!(p.offer(2, weights(0, 0.3, shape), shape), "a restarted learner");
        assert_eq!(p.version(), Some(0));
    }
}
