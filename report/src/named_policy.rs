//! The policies every evaluation understands by name: the oracle, the bionic methods, the
//! map-free parallel-approach controller and trained networks, as one [`Policy`] type.

use std::path::Path;

use anyhow::{Context, bail};
use geonav_baselines::{BionicPolicy, Handover, MapMatching, Method, ParallelApproach, Searching, TrialFlight};
use geonav_common::config::{BaselinesConfig, Sensing};
use geonav_common::nn::network_file::load_policy;
use geonav_common::nn::policy::NetworkPolicy;
use geonav_common::policy::{HandedOver, Oracle, Policy};

/// A policy every evaluation command understands: `oracle`, a bionic method (`pso`, `afsa`,
/// `de`, `ga`, sensing as `baselines.sensing` says; `pso+map` and so on always with map
/// look-ahead), the map-free parallel-approach controller (`parallel`), the map-matching
/// navigator (`map_matching`, which reads the map), or a checkpoint path; any of them with
/// `+search` after it searches once its descent stalls ([`Searching`]); and `A>B`, which flies
/// `A` until its descent stalls and `B` from there ([`Handover`]).
#[derive(Clone)]
pub enum NamedPolicy {
    Oracle(Oracle),
    Bionic(BionicPolicy),
    TrialFlight(TrialFlight),
    Parallel(ParallelApproach),
    MapMatching(MapMatching),
    Network(NetworkPolicy),
    Searching(Box<Searching<NamedPolicy>>),
    Handover(Box<Handover<NamedPolicy, NamedPolicy>>),
}

impl NamedPolicy {
    /// A method that decides a heading and a step length (everything but a network): it is
    /// evaluated with actions that name the motion itself ([`geonav_common::World::env_spec_for`]).
    pub fn decides_motions(&self) -> bool {
        match self {
            NamedPolicy::Network(_) => false,
            NamedPolicy::Searching(p) => p.inner().decides_motions(),
            // A network's own motion references: the first policy's motions are turned into
            // actions under them (`NavEnv::action_for`).
            NamedPolicy::Handover(p) => p.first().decides_motions() && p.then().decides_motions(),
            _ => true,
        }
    }
}

impl Policy for NamedPolicy {
    fn name(&self) -> String {
        match self {
            NamedPolicy::Oracle(p) => p.name(),
            NamedPolicy::Bionic(p) => p.name(),
            NamedPolicy::TrialFlight(p) => p.name(),
            NamedPolicy::Parallel(p) => p.name(),
            NamedPolicy::MapMatching(p) => p.name(),
            NamedPolicy::Network(p) => p.name(),
            NamedPolicy::Searching(p) => p.name(),
            NamedPolicy::Handover(p) => p.name(),
        }
    }

    fn reset(&mut self) {
        match self {
            NamedPolicy::Oracle(p) => p.reset(),
            NamedPolicy::Bionic(p) => p.reset(),
            NamedPolicy::TrialFlight(p) => p.reset(),
            NamedPolicy::Parallel(p) => p.reset(),
            NamedPolicy::MapMatching(p) => p.reset(),
            NamedPolicy::Network(p) => p.reset(),
            NamedPolicy::Searching(p) => p.reset(),
            NamedPolicy::Handover(p) => p.reset(),
        }
    }

    fn act(&mut self, obs: &geonav_common::observation::Observation, env: &geonav_common::NavEnv) -> [f32; 2] {
        match self {
            NamedPolicy::Oracle(p) => p.act(obs, env),
            NamedPolicy::Bionic(p) => p.act(obs, env),
            NamedPolicy::TrialFlight(p) => p.act(obs, env),
            NamedPolicy::Parallel(p) => p.act(obs, env),
            NamedPolicy::MapMatching(p) => p.act(obs, env),
            NamedPolicy::Network(p) => p.act(obs, env),
            NamedPolicy::Searching(p) => p.act(obs, env),
            NamedPolicy::Handover(p) => p.act(obs, env),
        }
    }

    fn take_over(&mut self, handed: HandedOver) {
        match self {
            NamedPolicy::Oracle(p) => p.take_over(handed),
            NamedPolicy::Bionic(p) => p.take_over(handed),
            NamedPolicy::TrialFlight(p) => p.take_over(handed),
            NamedPolicy::Parallel(p) => p.take_over(handed),
            NamedPolicy::MapMatching(p) => p.take_over(handed),
            NamedPolicy::Network(p) => p.take_over(handed),
            NamedPolicy::Searching(p) => p.take_over(handed),
            NamedPolicy::Handover(p) => p.take_over(handed),
        }
    }
}

/// Resolves `--policy`: a built-in name or a checkpoint whose observation size must be `obs_dim`,
/// with `baselines` (whose step lengths `max_step_km` bounds) for the methods that read them.
/// `A>B` hands over from `A` to `B` at `A`'s first stall (the stall test with `A`'s keys);
/// `P+search` searches around `P`; and `P{key=value,...}` lays `[baselines]` keys over
/// `baselines` for everything in `P` (`parallel{parallel_trust=0.03}`,
/// `parallel+search{parallel_search_stall_steps=25}`).
pub fn policy_by_name(name: &str, obs_dim: usize, baselines: &BaselinesConfig, max_step_km: f64) -> anyhow::Result<NamedPolicy> {
    if name == "oracle" {
        return Ok(NamedPolicy::Oracle(Oracle));
    }
    let by_name = |n: &str, b: &BaselinesConfig| policy_by_name(n, obs_dim, b, max_step_km);
    let keyed = |n: &str| -> anyhow::Result<Option<(String, BaselinesConfig)>> {
        match n.strip_suffix('}').and_then(|n| n.rsplit_once('{')) {
            Some((inner, keys)) => {
                Ok(Some((inner.to_string(), baselines.with_keys(keys, max_step_km).with_context(|| format!("policy {n:?}"))?)))
            }
            None => Ok(None),
        }
    };
    if let Some((first, then)) = name.split_once('>') {
        // The stall test watches the first policy's descent, with its keys.
        let (first, stall) = match keyed(first)? {
            Some((inner, b)) => (by_name(&inner, &b)?, b),
            None => (by_name(first, baselines)?, baselines.clone()),
        };
        return Ok(NamedPolicy::Handover(Box::new(Handover::new(first, by_name(then, baselines)?, &stall))));
    }
    if let Some((inner, b)) = keyed(name)? {
        return by_name(&inner, &b);
    }
    if let Some(inner) = name.strip_suffix("+search") {
        let inner = by_name(inner, baselines)?;
        return Ok(NamedPolicy::Searching(Box::new(Searching::new(inner, baselines))));
    }
    if let Some(m) = name.strip_suffix("+map").and_then(Method::from_name) {
        return Ok(NamedPolicy::Bionic(BionicPolicy::new(m, baselines)));
    }
    if let Some(m) = Method::from_name(name) {
        return Ok(match baselines.sensing {
            Sensing::MapFree => NamedPolicy::TrialFlight(TrialFlight::new(m, baselines)),
            Sensing::MapLookahead => NamedPolicy::Bionic(BionicPolicy::new(m, baselines)),
        });
    }
    if name == "parallel" {
        return Ok(NamedPolicy::Parallel(ParallelApproach::new(baselines)));
    }
    if name == "map_matching" {
        return Ok(NamedPolicy::MapMatching(MapMatching::new(baselines)));
    }
    let path = Path::new(name);
    if !path.exists() {
        bail!(
            "unknown policy {name:?}: not a built-in policy (oracle, parallel, map_matching, pso, afsa, de, ga, pso+map, afsa+map, de+map, ga+map; any with +search or {{key=value,...}}; A>B) and no such checkpoint file or directory"
        );
    }
    let (net, file) = load_policy(path)?;
    if net.shape.obs_dim != obs_dim {
        bail!(
            "checkpoint {} observes {} values, the configured observation has {obs_dim} (check observation.mode)",
            file.display(),
            net.shape.obs_dim
        );
    }
    Ok(NamedPolicy::Network(NetworkPolicy { name: name.to_string(), snapshot: net.snapshot()? }))
}
