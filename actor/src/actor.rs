//! The actor process's loop.

use std::time::{Duration, Instant};

use geonav_common::World;
use geonav_common::config::TeacherConfig;
use geonav_common::exploration;
use geonav_common::nn::policy::PolicyShape;
use geonav_common::seed_streams::SeedStreams;
use geonav_common::shutdown::Shutdown;
use geonav_common::train_env::{TeacherEnv, TrainEnv};
use geonav_common::wire::codec::{Expectation, MAX_EPISODES_PER_REPORT};
use geonav_common::wire::keys::Channel;
use geonav_common::wire::message::{Body, Control, EpisodeStat, EpisodeStats, NO_POLICY, Role};
use geonav_transport::{Delivery, ExperiencePublisher, Identity, MessagePublisher, MessageSubscriber, Transport};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

use crate::credits::Credits;
use crate::error::ActorError;

type Result<T> = std::result::Result<T, ActorError>;
use crate::newest_policy::NewestPolicy;

/// Which actor this process is.
#[derive(Clone, Debug)]
pub struct ActorOptions {
    pub run: String,
    pub region: String,
    pub index: u32,
    /// An ablation teacher's reward (`None`: `reward.mode`).
    pub reward: Option<geonav_common::config::RewardMode>,
    /// This process replaces an earlier one of the same actor (a restart after a crash or a
    /// kill, or any start of a resumed run): its tasks and noise come from streams of its own
    /// ([`geonav_common::seed_streams::ActorStreams::later_life`]), not the first life's.
    pub restarted: bool,
}

/// What an actor did, written when it stops.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ActorSummary {
    pub env_steps: u64,
    pub episodes: u64,
    pub batches: u64,
    /// Batches no receiver got (no learner subscribed at that moment); they are kept and sent
    /// again.
    pub unreceived_batches: u64,
    /// Sends that failed (a receiver full for longer than the send timeout, or gone).
    pub send_failures: u64,
    pub policies_received: u64,
    pub rejected_messages: u64,
    /// Joins that could not be delivered (a paused learner's buffer was full); they repeat.
    pub unsent_joins: u64,
    /// Batches sent again because the learner had not acknowledged them (after a broken link,
    /// a failed send, or a send no receiver got).
    pub resent_batches: u64,
    pub stopped_by_learner: bool,
}

/// One env of the actor and its episode in progress.
struct Slot {
    env: TeacherEnv,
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

/// Who actor `opts` is on the transport: what a caller connects with before [`run`].
pub fn identity(opts: &ActorOptions) -> Result<Identity> {
    let teacher = geonav_common::config::teacher_id(&opts.region, opts.reward);
    Ok(Identity::new(&opts.run, Role::Actor, &teacher, opts.index)?)
}

/// Runs actor `opts` on `transport` (connected with [`identity`]) until its learner says stop
/// or `shutdown` is requested.
pub fn run(config: &TeacherConfig, opts: &ActorOptions, transport: Box<dyn Transport>, shutdown: &Shutdown) -> Result<ActorSummary> {
    let config = &config.with_reward(opts.reward);
    let mut actor = Actor::open(config, opts, transport)?;
    while !shutdown.requested() && !actor.summary.stopped_by_learner {
        actor.read_control()?;
        actor.read_policy()?;
        let pending = actor.net.experience.block()?.len() as u64;
        if actor.starving(pending) {
            actor.starve()?;
            continue;
        }
        actor.fed();
        actor.step(pending)?;
        actor.send_if_full()?;
        actor.flush_stats_if_due()?;
    }
    actor.finish()
}

/// The actor's transport endpoints.
struct Endpoints {
    experience: Box<dyn ExperiencePublisher>,
    policy: Box<dyn MessageSubscriber>,
    control_in: Box<dyn MessageSubscriber>,
    control_out: Box<dyn MessagePublisher>,
    stats: Box<dyn MessagePublisher>,
    /// The session the endpoints live on: dropped after them, when the actor ends.
    _transport: Box<dyn Transport>,
}

/// One actor between two turns of its loop. A turn reads grants and weights; a starving
/// actor ([`Actor::starve`]) asks again and resends what was not acknowledged, a fed one
/// steps one of its envs and sends the block once it is full or uses up the credits.
struct Actor<'a> {
    config: &'a TeacherConfig,
    index: u32,
    incarnation: u64,
    shape: PolicyShape,
    net: Endpoints,
    slots: Vec<Slot>,
    /// The slot that steps next (round robin).
    turn: usize,
    next_obs: Vec<f32>,
    action: Vec<f32>,
    /// Exploration: warm-up actions and noise.
    rng: Pcg64Mcg,
    credits: Credits,
    policy: NewestPolicy,
    /// The oldest policy version in the block being filled.
    block_version: u64,
    summary: ActorSummary,
    pending_stats: Vec<EpisodeStat>,
    last_stats: Instant,
    last_join: Option<Instant>,
    starving_since: Option<Instant>,
    /// The last (granted, acknowledged) pair heard: a change is progress.
    last_grant: (u64, u64),
    idle: Duration,
}

impl<'a> Actor<'a> {
    /// Its envs (seeded from the actor's own stream) and its endpoints.
    fn open(config: &'a TeacherConfig, opts: &ActorOptions, transport: Box<dyn Transport>) -> Result<Self> {
        let teacher = geonav_common::config::teacher_id(&opts.region, opts.reward);
        let sys = &config.system;
        let world = World::new(config.env.clone())?;
        if !sys.regions.contains(&opts.region) {
            return Err(ActorError::UnknownRegion(opts.region.clone()));
        }
        let me = identity(opts)?;
        let identity = transport.identity();
        if identity.run_id != me.run_id || identity.sender != me.sender {
            return Err(ActorError::WrongTransport(format!("it is connected as {:?}, this actor is {:?}", identity.sender, me.sender)));
        }
        let (incarnation, run_id) = (identity.incarnation, identity.run_id);
        let first_life = SeedStreams::new(config.train.seed).actor(&teacher, opts.index);
        let seeds = if opts.restarted { first_life.later_life(incarnation) } else { first_life };
        let mut slots = Vec::with_capacity(sys.envs_per_actor as usize);
        for e in 0..sys.envs_per_actor as u64 {
            let mut env = TeacherEnv::new(&world, &config.train, &opts.region, seeds.env(e))?;
            let mut obs = vec![0.0; env.obs_dim()];
            env.reset(Some(seeds.first_episode(e)), &mut obs)?;
            slots.push(Slot { env, obs, ret: 0.0, len: 0 });
        }
        let (obs_dim, act_dim) = (slots[0].env.obs_dim(), slots[0].env.act_dim());
        let shape = PolicyShape { obs_dim, act_dim, hidden: config.td3.hidden };

        let backend = transport.backend();
        let expect = Expectation { run_id, region: Some(teacher.clone()), obs_dim, act_dim, policy: shape };
        let net = Endpoints {
            experience: transport.experience_publisher(obs_dim, act_dim)?,
            policy: transport.subscriber(Channel::Policy, expect.clone())?,
            control_in: transport.subscriber(Channel::Ctl, expect)?,
            control_out: transport.publisher(Channel::Ctl, &teacher)?,
            stats: transport.publisher(Channel::Stats, &teacher)?,
            _transport: transport,
        };
        let first = &slots[0].env.nav_env().state().task;
        let first_task = format!("{:.4},{:.4}->{:.4},{:.4}", first.start.lon, first.start.lat, first.goal.lon, first.goal.lat);
        tracing::info!(
            teacher = %teacher,
            index = opts.index,
            incarnation = format!("{incarnation:016x}"),
            restarted = opts.restarted,
            first_task,
            ?backend,
            "actor up"
        );
        Ok(Self {
            config,
            index: opts.index,
            incarnation,
            shape,
            net,
            slots,
            turn: 0,
            next_obs: vec![0.0; obs_dim],
            action: vec![0.0; act_dim],
            rng: Pcg64Mcg::seed_from_u64(seeds.exploration()),
            credits: Credits::default(),
            policy: NewestPolicy::default(),
            block_version: NO_POLICY,
            summary: ActorSummary::default(),
            pending_stats: Vec::new(),
            last_stats: Instant::now(),
            last_join: None,
            starving_since: None,
            last_grant: (0, 0),
            idle: IDLE_FIRST,
        })
    }

    /// Grants addressed to this incarnation, and stop.
    fn read_control(&mut self) -> Result<()> {
        let (index, incarnation) = (self.index, self.incarnation);
        let (credits, experience, starving_since, last_grant, summary) =
            (&mut self.credits, &mut self.net.experience, &mut self.starving_since, &mut self.last_grant, &mut self.summary);
        self.net.control_in.drain(usize::MAX, &mut |m| match m.body {
            Body::Control(Control::Credits { actor, incarnation: inc, granted, random_until, acked })
                if actor == index && inc == incarnation =>
            {
                if credits.learner().is_some_and(|l| l != m.header.incarnation) {
                    experience.forget_unacknowledged();
                }
                // Progress (a new grant or acknowledgement) restarts the resend clock; a
                // repeated grant does not.
                if (granted, acked) != *last_grant {
                    *starving_since = None;
                    *last_grant = (granted, acked);
                }
                credits.grant(m.header.incarnation, granted, random_until);
                experience.acknowledge(acked);
            }
            Body::Control(Control::Stop) => summary.stopped_by_learner = true,
            _ => {}
        })?;
        Ok(())
    }

    /// The newest weights of the current learner.
    fn read_policy(&mut self) -> Result<()> {
        let (policy, shape) = (&mut self.policy, self.shape);
        self.net.policy.drain(usize::MAX, &mut |m| {
            if let Body::Policy(w) = m.body {
                policy.offer(m.header.incarnation, w, shape);
            }
        })?;
        Ok(())
    }

    /// With `pending` transitions in the block: no credit left for another step, or a
    /// policy step due with no policy yet.
    fn starving(&self, pending: u64) -> bool {
        let need_policy = !self.credits.is_random(pending) && self.policy.version().is_none();
        self.credits.available() <= pending || need_policy
    }

    /// Asks for credits and weights (every [`JOIN_EVERY`]), resends what the learner has not
    /// acknowledged after [`RESEND_AFTER`] without progress, flushes statistics, and sleeps.
    fn starve(&mut self) -> Result<()> {
        if self.last_join.is_none_or(|t| t.elapsed() >= JOIN_EVERY) {
            // A paused or gone learner does not read its joins: a failed one is repeated.
            if let Err(e) = self.net.control_out.send(Body::Control(Control::Join), self.policy.version().unwrap_or(NO_POLICY)) {
                self.summary.unsent_joins += 1;
                tracing::debug!("join not delivered: {e}");
            }
            self.last_join = Some(Instant::now());
        }
        // No word from the learner for a while: what it has not acknowledged may have been
        // lost with a broken link. Send it again (duplicates are dropped there).
        let since = *self.starving_since.get_or_insert_with(Instant::now);
        if since.elapsed() >= RESEND_AFTER {
            match self.net.experience.resend_unacknowledged() {
                Ok(n) => self.summary.resent_batches += n as u64,
                Err(e) => tracing::debug!("resending: {e}"),
            }
            self.starving_since = Some(Instant::now());
        }
        self.flush_stats()?;
        std::thread::sleep(self.idle);
        self.idle = (self.idle * 2).min(IDLE_LONGEST);
        Ok(())
    }

    /// Credits arrived: the starving clocks restart.
    fn fed(&mut self) {
        self.idle = IDLE_FIRST;
        self.last_join = None;
        self.starving_since = None;
    }

    /// One step of the next env (the block holding `pending` transitions), with a warm-up
    /// action or the noisy policy, into the block.
    fn step(&mut self, pending: u64) -> Result<()> {
        let n_slots = self.slots.len();
        let slot = &mut self.slots[self.turn];
        self.turn = (self.turn + 1) % n_slots;
        if self.credits.is_random(pending) {
            exploration::random_action(&mut self.action, &mut self.rng);
        } else {
            let version = self.policy.version();
            let (Some(snapshot), Some(version)) = (self.policy.snapshot(), version) else {
                return Err(ActorError::NoPolicy);
            };
            snapshot.act_into(&slot.obs, &mut self.action);
            exploration::add_noise(&mut self.action, self.config.td3.exploration_noise, &mut self.rng);
            self.block_version = self.block_version.min(version);
        }
        let s = slot.env.step(&self.action, &mut self.next_obs);
        self.net.experience.block()?.push(&slot.obs, &self.action, s.reward, &self.next_obs, s.terminated);
        self.summary.env_steps += 1;
        slot.ret += s.reward as f64;
        slot.len += 1;
        std::mem::swap(&mut slot.obs, &mut self.next_obs);
        if s.terminated || s.truncated {
            self.pending_stats.push(EpisodeStat { episodic_return: slot.ret as f32, length: slot.len, success: s.success });
            self.summary.episodes += 1;
            slot.ret = 0.0;
            slot.len = 0;
            slot.env.reset(None, &mut slot.obs)?;
        }
        Ok(())
    }

    /// Sends the block once it holds `system.batch_transitions`, is full, or uses up the credits.
    fn send_if_full(&mut self) -> Result<()> {
        let block = self.net.experience.block()?;
        let n = block.len() as u64;
        if !(n >= self.config.system.batch_transitions as u64 || block.is_full() || n >= self.credits.available()) {
            return Ok(());
        }
        match self.net.experience.send(self.block_version) {
            Ok(None) => return Ok(()),
            Ok(Some(Delivery::NoReceiver)) => self.summary.unreceived_batches += 1,
            Ok(Some(Delivery::Reached)) => {}
            Err(e) => {
                if self.summary.send_failures == 0 {
                    tracing::warn!("experience batch lost: {e} (further failures are only counted)");
                }
                self.summary.send_failures += 1;
            }
        }
        self.summary.batches += 1;
        self.credits.record_sent(n);
        self.block_version = NO_POLICY;
        Ok(())
    }

    fn flush_stats_if_due(&mut self) -> Result<()> {
        let every = Duration::from_millis(self.config.system.stats_every_ms);
        if self.last_stats.elapsed() >= every || self.pending_stats.len() >= MAX_EPISODES_PER_REPORT {
            self.flush_stats()?;
        }
        Ok(())
    }

    /// The finished episodes' statistics to the learner.
    fn flush_stats(&mut self) -> Result<()> {
        if !self.pending_stats.is_empty() {
            let episodes = std::mem::take(&mut self.pending_stats);
            if let Err(e) = self.net.stats.send(Body::Stats(EpisodeStats { episodes }), NO_POLICY) {
                tracing::warn!("episode statistics lost: {e}");
            }
        }
        self.last_stats = Instant::now();
        Ok(())
    }

    fn finish(mut self) -> Result<ActorSummary> {
        self.flush_stats()?;
        self.summary.policies_received = self.policy.replaced;
        self.summary.rejected_messages = self.net.policy.rejects().total() + self.net.control_in.rejects().total();
        tracing::info!(summary = ?self.summary, "actor stopping");
        Ok(self.summary)
    }
}
