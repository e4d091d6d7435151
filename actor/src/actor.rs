//! The actor process's loop.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;
use geonav_common::exploration;
use geonav_common::nn::policy::PolicyShape;
use geonav_common::task::derive_seed;
use geonav_common::train_env::{NavTrainEnv, TrainEnv};
use geonav_common::wire::codec::{Expectation, MAX_EPISODES_PER_REPORT};
use geonav_common::wire::keys::Channel;
use geonav_common::wire::message::{Body, Control, EpisodeStat, EpisodeStats, NO_POLICY, Role};
use geonav_common::{Config, World};
use geonav_transport::{Identity, Transport, connect};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

use crate::credits::Credits;
use crate::newest_policy::NewestPolicy;

/// Which actor this process is.
#[derive(Clone, Debug)]
pub struct ActorOptions {
    pub run: String,
    pub region: String,
    pub index: u32,
    /// An ablation teacher's reward (`None`: `reward.mode`).
    pub reward: Option<geonav_common::config::RewardMode>,
}

/// What an actor did, written when it stops.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ActorSummary {
    pub env_steps: u64,
    pub episodes: u64,
    pub batches: u64,
    /// Batches no receiver got (no learner subscribed at that moment).
    pub unreceived_batches: u64,
    /// Sends that failed (a receiver full for longer than the send timeout, or gone).
    pub send_failures: u64,
    pub policies_received: u64,
    pub rejected_messages: u64,
    /// Joins that could not be delivered (a paused learner's buffer was full); they repeat.
    pub unsent_joins: u64,
    /// Batches sent again because the learner had not acknowledged them (after a broken link).
    pub resent_batches: u64,
    pub stopped_by_learner: bool,
}

/// One env of the actor and its episode in progress.
struct Slot {
    env: NavTrainEnv,
    obs: Vec<f32>,
    ret: f64,
    len: u32,
}

/// How often a starving actor asks for credits and weights again.
const JOIN_EVERY: Duration = Duration::from_millis(250);
/// A starving actor that has heard no grant for this long sends its unacknowledged batches
/// again.
const RESEND_AFTER: Duration = Duration::from_secs(2);
/// How long a starving actor sleeps between polls: from the first up to the longest, doubling
/// while it starves. A learner paced by its updates (tens of ms a step) keeps its actor
/// starving most of the time, and a fixed 0.5 ms poll spent about 2% of a core per actor on
/// wake-ups; the rate limiter's error band (tens of steps) hides a few ms of grant latency.
const IDLE_FIRST: Duration = Duration::from_micros(250);
const IDLE_LONGEST: Duration = Duration::from_millis(4);

/// Runs actor `opts` until the learner says stop or `stop` is raised.
pub fn run_actor(config: &Config, opts: &ActorOptions, stop: &AtomicBool) -> anyhow::Result<ActorSummary> {
    let config = &config.for_teacher(opts.reward);
    let teacher = geonav_common::config::teacher_id(&opts.region, opts.reward);
    let sys = &config.system;
    let world = World::new(config.clone())?;
    let region_index =
        sys.regions.iter().position(|r| *r == opts.region).with_context(|| format!("region {:?} is not in system.regions", opts.region))?
            as u64;
    let reward_index = opts.reward.map_or(0, |m| 1 + m as u64);
    let actor_seed = derive_seed(config.train.seed, 10_000 + region_index * 1_000 + reward_index * 100 + opts.index as u64);
    let mut slots = Vec::with_capacity(sys.envs_per_actor as usize);
    for e in 0..sys.envs_per_actor as u64 {
        let mut env = NavTrainEnv::new(world.env(&opts.region, derive_seed(actor_seed, e))?, config);
        let mut obs = vec![0.0; env.obs_dim()];
        env.reset(Some(derive_seed(actor_seed, 1_000_000 + e)), &mut obs)?;
        slots.push(Slot { env, obs, ret: 0.0, len: 0 });
    }
    let obs_dim = slots[0].env.obs_dim();
    let act_dim = slots[0].env.act_dim();
    let shape = PolicyShape { obs_dim, act_dim, hidden: config.td3.hidden };

    let identity = Identity::new(&opts.run, Role::Actor, &teacher, opts.index)?;
    let incarnation = identity.incarnation;
    let run_id = identity.run_id;
    let transport: Box<dyn Transport> = connect(&config.transport, identity)?;
    let expect = Expectation { run_id, region: Some(teacher.clone()), obs_dim, act_dim, policy: shape };
    let mut exp = transport.experience_publisher(obs_dim, act_dim)?;
    let mut policy_sub = transport.subscriber(Channel::Policy, expect.clone())?;
    let mut ctl_sub = transport.subscriber(Channel::Ctl, expect.clone())?;
    let mut ctl_pub = transport.publisher(Channel::Ctl, &teacher)?;
    let mut stats_pub = transport.publisher(Channel::Stats, &teacher)?;
    tracing::info!(teacher = %teacher, index = opts.index, incarnation = format!("{incarnation:016x}"), backend = ?transport.backend(), "actor up");

    let mut rng = Pcg64Mcg::seed_from_u64(derive_seed(actor_seed, 2_000_000));
    let mut credits = Credits::default();
    let mut policy = NewestPolicy::default();
    let mut summary = ActorSummary::default();
    let mut pending_stats: Vec<EpisodeStat> = Vec::new();
    let mut last_stats = Instant::now();
    let mut last_join: Option<Instant> = None;
    let mut starving_since: Option<Instant> = None;
    let mut last_grant = (0u64, 0u64);
    let stats_every = Duration::from_millis(sys.stats_every_ms);
    let mut next_obs = vec![0.0f32; obs_dim];
    let mut action = vec![0.0f32; act_dim];
    let mut block_version = NO_POLICY;
    let mut turn = 0usize;
    let mut idle = IDLE_FIRST;

    while !stop.load(Ordering::Relaxed) && !summary.stopped_by_learner {
        // Control: grants addressed to this incarnation, and stop.
        ctl_sub.drain(usize::MAX, &mut |m| match m.body {
            Body::Control(Control::Credits { actor, incarnation: inc, granted, random_until, acked })
                if actor == opts.index && inc == incarnation =>
            {
                if credits.learner().is_some_and(|l| l != m.header.incarnation) {
                    exp.forget_unacknowledged();
                }
                // Progress (a new grant or acknowledgement) restarts the resend clock; a
                // repeated grant does not.
                if (granted, acked) != last_grant {
                    starving_since = None;
                    last_grant = (granted, acked);
                }
                credits.grant(m.header.incarnation, granted, random_until);
                exp.acknowledge(acked);
            }
            Body::Control(Control::Stop) => summary.stopped_by_learner = true,
            _ => {}
        })?;
        policy_sub.drain(usize::MAX, &mut |m| {
            if let Body::Policy(w) = m.body {
                policy.offer(m.header.incarnation, w, shape);
            }
        })?;
        let pending = exp.block()?.len() as u64;
        let need_policy = !credits.is_random(pending) && policy.version().is_none();
        if credits.available() <= pending || need_policy {
            if last_join.is_none_or(|t| t.elapsed() >= JOIN_EVERY) {
                // A paused or gone learner does not read its joins: a failed one is repeated.
                if let Err(e) = ctl_pub.send(Body::Control(Control::Join), policy.version().unwrap_or(NO_POLICY)) {
                    summary.unsent_joins += 1;
                    tracing::debug!("join not delivered: {e}");
                }
                last_join = Some(Instant::now());
            }
            // No word from the learner for a while: what it has not acknowledged may have
            // been lost with a broken link. Send it again (duplicates are dropped there).
            let since = *starving_since.get_or_insert_with(Instant::now);
            if since.elapsed() >= RESEND_AFTER {
                match exp.resend_unacknowledged() {
                    Ok(n) => summary.resent_batches += n as u64,
                    Err(e) => tracing::debug!("resending: {e}"),
                }
                starving_since = Some(Instant::now());
            }
            flush_stats(&mut *stats_pub, &mut pending_stats, &mut last_stats)?;
            std::thread::sleep(idle);
            idle = (idle * 2).min(IDLE_LONGEST);
            continue;
        }
        idle = IDLE_FIRST;
        last_join = None;
        starving_since = None;

        let n_slots = slots.len();
        let slot = &mut slots[turn];
        turn = (turn + 1) % n_slots;
        let random = credits.is_random(pending);
        if random {
            exploration::random_action(&mut action, &mut rng);
        } else {
            let snapshot = policy.snapshot().expect("checked above");
            snapshot.act_into(&slot.obs, &mut action);
            exploration::add_noise(&mut action, config.td3.exploration_noise, &mut rng);
            block_version = block_version.min(policy.version().expect("checked above"));
        }
        let s = slot.env.step(&action, &mut next_obs);
        exp.block()?.push(&slot.obs, &action, s.reward, &next_obs, s.terminated);
        summary.env_steps += 1;
        slot.ret += s.reward as f64;
        slot.len += 1;
        std::mem::swap(&mut slot.obs, &mut next_obs);
        if s.terminated || s.truncated {
            pending_stats.push(EpisodeStat { episodic_return: slot.ret as f32, length: slot.len, success: s.success });
            summary.episodes += 1;
            slot.ret = 0.0;
            slot.len = 0;
            slot.env.reset(None, &mut slot.obs)?;
        }

        let block = exp.block()?;
        let n = block.len() as u64;
        if n >= sys.batch_transitions as u64 || block.is_full() || n >= credits.available() {
            match exp.send(block_version) {
                Ok(0) => summary.unreceived_batches += 1,
                Ok(_) => {}
                Err(e) => {
                    if summary.send_failures == 0 {
                        tracing::warn!("experience batch lost: {e} (further failures are only counted)");
                    }
                    summary.send_failures += 1;
                }
            }
            summary.batches += 1;
            credits.record_sent(n);
            block_version = NO_POLICY;
        }
        if last_stats.elapsed() >= stats_every || pending_stats.len() >= MAX_EPISODES_PER_REPORT {
            flush_stats(&mut *stats_pub, &mut pending_stats, &mut last_stats)?;
        }
    }
    flush_stats(&mut *stats_pub, &mut pending_stats, &mut last_stats)?;
    summary.policies_received = policy.replaced;
    summary.rejected_messages = policy_sub.rejects().total() + ctl_sub.rejects().total();
    tracing::info!(?summary, "actor stopping");
    Ok(summary)
}

fn flush_stats(
    stats: &mut dyn geonav_transport::MessagePublisher,
    pending: &mut Vec<EpisodeStat>,
    last: &mut Instant,
) -> anyhow::Result<()> {
    if !pending.is_empty() {
        let episodes = std::mem::take(pending);
        if let Err(e) = stats.send(Body::Stats(EpisodeStats { episodes }), NO_POLICY) {
            tracing::warn!("episode statistics lost: {e}");
        }
    }
    *last = Instant::now();
    Ok(())
}
