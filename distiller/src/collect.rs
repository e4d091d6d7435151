//! Collection: the student acts in a region's env; every visited state is labelled with the
//! teacher's deterministic action. With probability `beta` the teacher's action is the one
//! executed (DAgger's mixing), so early rounds see the states the teacher leads to as well.

use geonav_common::env::NavEnv;
use geonav_common::nn::policy::PolicySnapshot;
use geonav_common::observation::Observation;
use rand::RngExt;

use crate::dataset::Dataset;

/// A region's env with its episode in progress.
pub struct RegionEnv {
    pub env: NavEnv,
    pub obs: Observation,
}

impl RegionEnv {
    pub fn new(mut env: NavEnv) -> crate::error::Result<Self> {
        let obs = env.reset(None)?;
        Ok(Self { env, obs })
    }
}

/// Visits `states` states of `region` and appends them, labelled, to `dataset`; returns the
/// episodes finished.
pub fn collect<R: rand::Rng>(
    region: &mut RegionEnv,
    student: &mut PolicySnapshot,
    teacher: &mut PolicySnapshot,
    states: usize,
    beta: f64,
    rng: &mut R,
    dataset: &mut Dataset,
) -> crate::error::Result<u64> {
    let mut episodes = 0;
    for _ in 0..states {
        let obs = region.obs.as_slice().to_vec();
        let label = teacher.act2(&obs);
        dataset.push(&obs, &label);
        let action = if beta > 0.0 && rng.random_bool(beta) { label } else { student.act2(&obs) };
        let s = region.env.step(action);
        region.obs = s.obs;
        if s.terminated || s.truncated {
            episodes += 1;
            region.obs = region.env.reset(None)?;
        }
    }
    Ok(episodes)
}
