//! The learner process of the distributed system: one per region. It ingests its actors'
//! experience into the replay buffer (dropping duplicates by incarnation and sequence number),
//! trains TD3 with the same [`Td3`] and [`ReplayBuffer`] as the serial loop, publishes its
//! weights every `system.publish_every` updates (and to every actor that joins), grants credits
//! by the [`RateLimiter`], checkpoints, and writes the serial loop's logs plus throughput,
//! policy lag and drop counters.
//!
//! With one actor and the default ratio this is the serial loop of the paper, with the actor's
//! policy at most a few dozen updates behind.

use std::collections::BTreeSet;
use std::fs::File;
use std::io::Write;
use std::path::PathBuf;

use std::time::{Duration, Instant};

use geonav_common::World;
use geonav_common::atomic_file::replace_file;
use geonav_common::config::TeacherConfig;
use geonav_common::error_context::Context;
use geonav_common::metrics::SuccessTracker;
use geonav_common::shutdown::Shutdown;
use geonav_common::wire::codec::Expectation;
use geonav_common::wire::keys::Channel;
use geonav_common::wire::message::{Body, Control, NO_POLICY, PolicyWeights, Role};
use geonav_transport::{ExperienceSubscriber, Identity, MessagePublisher, MessageSubscriber, Transport};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::Td3;
use crate::checkpoint::{self, TrainState, checkpoint_dir};
use crate::error::LearnerError;
use crate::evaluation::Evaluator;
use crate::ledger::{Arrival, Ledgers};
use crate::rate_limiter::RateLimiter;
use crate::replay::ReplayBuffer;
use crate::start::start;
use crate::status::LearnerStatus;
use crate::train_log::{EPISODE_COLUMNS, PROGRESS_COLUMNS, ProgressLog, SYSTEM_COLUMNS, Window, open_csv};

/// Which learner this process is.
#[derive(Clone, Debug)]
pub struct LearnerOptions {
    pub run: String,
    pub region: String,
    pub out_dir: PathBuf,
    /// Continue from the newest checkpoint in `out_dir` (if there is none, start fresh).
    pub resume: bool,
    /// Actors to wait for (up to `system.join_grace_ms`) before granting credits.
    pub expected_actors: u32,
    /// An ablation teacher's reward (`None`: `reward.mode`).
    pub reward: Option<geonav_common::config::RewardMode>,
}

/// What a learner reports when it stops.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LearnerSummary {
    pub region: String,
    pub env_steps: u64,
    pub updates: u64,
    pub episodes: u64,
    pub recent_success_rate: f64,
    pub wall_s: f64,
    /// Env steps per second from the first transition in to the end.
    pub env_steps_per_s: f64,
    /// Updates per second from the first update to the end (the warm-up excluded).
    pub updates_per_s: f64,
    /// Env steps per second over the same span (after the warm-up: the rate-limited loop).
    pub env_steps_per_s_training: f64,
    pub mean_policy_lag: f64,
    /// Fresh experience batches this learner process took in.
    pub batches: u64,
    pub duplicates: u64,
    pub gaps: u64,
    pub rejected: u64,
    pub send_failures: u64,
    /// Reached `train.total_timesteps` (false: stopped early by a signal).
    pub finished: bool,
    pub checkpoint: Option<PathBuf>,
    /// The best evaluation on the validation set (`best.safetensors`), if evaluated.
    #[serde(default)]
    pub best: Option<crate::evaluation::Evaluation>,
}

/// Resend an unchanged grant this often (a lost grant must not starve an actor).
const REGRANT_EVERY: Duration = Duration::from_millis(250);
/// Check the transport's view of who is alive this often.
const LIVELINESS_EVERY: Duration = Duration::from_millis(500);
/// An actor the transport no longer shows alive is dropped after this long unheard.
const DEAD_AFTER: Duration = Duration::from_secs(1);

/// A mean of the policy lag (updates the learner was ahead of the policy that acted) over
/// some span: a log interval, a status interval, the whole run.
#[derive(Clone, Copy, Default)]
struct LagMean {
    sum: f64,
    n: u64,
}

impl LagMean {
    fn add(&mut self, lag: f64) {
        self.sum += lag;
        self.n += 1;
    }

    fn mean(&self) -> f64 {
        if self.n == 0 { 0.0 } else { self.sum / self.n as f64 }
    }
}

/// The policy lag over the three spans it is reported for.
#[derive(Clone, Copy, Default)]
struct Lags {
    /// Since the last `progress.csv` row.
    log: LagMean,
    /// Since the last `status.json`.
    status: LagMean,
    /// The whole run (the summary).
    run: LagMean,
}

impl Lags {
    fn add(&mut self, lag: f64) {
        for m in [&mut self.log, &mut self.status, &mut self.run] {
            m.add(lag);
        }
    }
}

/// A point a rate is measured from.
#[derive(Clone, Copy)]
struct Mark {
    at: Instant,
    env_steps: u64,
    updates: u64,
}

impl Mark {
    fn now(limiter: &RateLimiter) -> Self {
        Self { at: Instant::now(), env_steps: limiter.inserted, updates: limiter.updates }
    }

    /// Env steps and updates per second since this mark.
    fn rates(&self, limiter: &RateLimiter) -> (f64, f64) {
        let dt = self.at.elapsed().as_secs_f64().max(1e-9);
        ((limiter.inserted - self.env_steps) as f64 / dt, (limiter.updates - self.updates) as f64 / dt)
    }
}

/// The learner's transport endpoints.
struct Endpoints {
    experience: Box<dyn ExperienceSubscriber>,
    stats: Box<dyn MessageSubscriber>,
    control_in: Box<dyn MessageSubscriber>,
    control_out: Box<dyn MessagePublisher>,
    policy: Box<dyn MessagePublisher>,
    /// The session the endpoints live on (also asked who is alive): dropped after them.
    transport: Box<dyn Transport>,
}

impl Endpoints {
    /// Messages the subscribers refused, over all of them.
    fn rejected(&self) -> u64 {
        self.experience.rejects().total() + [&self.stats, &self.control_in].iter().map(|s| s.rejects().total()).sum::<u64>()
    }
}

/// Who learner `opts` is on the transport: what a caller connects with before [`run`].
pub fn identity(opts: &LearnerOptions) -> crate::error::Result<Identity> {
    let teacher = geonav_common::config::teacher_id(&opts.region, opts.reward);
    Ok(Identity::new(&opts.run, Role::Learner, &teacher, 0)?)
}

/// Runs the learner of `opts.region` on `transport` (connected with [`identity`]) until its
/// budget is spent or `shutdown` is requested.
pub fn run(
    config: &TeacherConfig,
    opts: &LearnerOptions,
    transport: Box<dyn Transport>,
    shutdown: &Shutdown,
) -> crate::error::Result<LearnerSummary> {
    let config = &config.with_reward(opts.reward);
    let mut learner = Learner::open(config, opts, transport)?;
    loop {
        if shutdown.requested() {
            tracing::info!("stop requested: checkpointing and leaving");
            break;
        }
        let busy = learner.tick()?;
        if learner.limiter.finished() {
            tracing::info!(env_steps = learner.limiter.inserted, updates = learner.limiter.updates, "budget spent: stopping the actors");
            break;
        }
        if !busy {
            std::thread::sleep(Duration::from_micros(200));
        }
    }
    learner.finish()
}

/// One learner between two turns of its loop. A turn ([`Learner::tick`]) ingests experience,
/// reads episode statistics and joins, retires dead actors, publishes weights, grants credits,
/// runs the updates the rate limiter allows, and evaluates, logs, reports status and
/// checkpoints when each is due.
struct Learner<'a> {
    config: &'a TeacherConfig,
    opts: &'a LearnerOptions,
    /// The key-space segment and the summary's name: the region, or `<region>-<reward>`.
    teacher: String,
    td3: Td3,
    replay: ReplayBuffer,
    limiter: RateLimiter,
    tracker: SuccessTracker,
    first_policy_success: Option<u64>,
    /// Saved with each checkpoint (the actors explore, so the learner never draws from it).
    explore_rng: Pcg64Mcg,
    evaluator: Option<Evaluator>,
    evaluated_at: u64,
    net: Endpoints,
    ledgers: Ledgers,
    window: Window,
    lags: Lags,
    send_failures: u64,
    last_liveliness: Option<Instant>,
    published_at: Option<u64>,
    wants_policy: bool,
    started: Instant,
    first_insert: Option<(Instant, u64)>,
    first_update: Option<(Instant, u64, u64)>,
    log_mark: Mark,
    status_mark: Mark,
    checkpointed_at: u64,
    progress: ProgressLog,
    episodes_csv: File,
}

impl<'a> Learner<'a> {
    /// Sets up the run directory, starts fresh or resumes, and connects.
    fn open(config: &'a TeacherConfig, opts: &'a LearnerOptions, transport: Box<dyn Transport>) -> crate::error::Result<Self> {
        let teacher = geonav_common::config::teacher_id(&opts.region, opts.reward);
        std::fs::create_dir_all(&opts.out_dir).context_of(|| format!("creating {}", opts.out_dir.display()))?;
        replace_file(&opts.out_dir.join("config.toml"), config.to_toml().as_bytes())?;
        let world = World::new(config.env.clone())?;
        let (obs_dim, act_dim) = (world.env_spec(&opts.region)?.obs_dim(), 2);
        let ckpt_dir = checkpoint_dir(&opts.out_dir);
        let resume = opts.resume && !checkpoint::list(&ckpt_dir).is_empty();
        let s = start(config, obs_dim, act_dim, &ckpt_dir, resume)?;
        let learning_starts = config.td3.learning_starts;
        let limiter = limiter_for(config, s.env_steps, s.td3.updates, s.warmup_until, learning_starts);
        let evaluator = Evaluator::new(&world, &opts.region, config, &opts.out_dir, resume)?;
        let progress_columns = [&PROGRESS_COLUMNS[..], &SYSTEM_COLUMNS[..]].concat();
        let resumed_at = s.resumed.then_some(s.env_steps);
        let progress = ProgressLog::open(&opts.out_dir, &progress_columns, resumed_at, config.train.tensorboard)?;
        let episodes_csv = open_csv(&opts.out_dir.join("episodes.csv"), &EPISODE_COLUMNS, resumed_at)?;

        let me = identity(opts)?;
        let identity = transport.identity();
        if identity.run_id != me.run_id || identity.sender != me.sender {
            return Err(LearnerError::WrongTransport(format!("it is connected as {:?}, this learner is {:?}", identity.sender, me.sender)));
        }
        let (run_id, incarnation) = (identity.run_id, identity.incarnation);
        let expect = Expectation { run_id, region: Some(teacher.clone()), obs_dim, act_dim, policy: s.td3.shape };
        let net = Endpoints {
            experience: transport.experience_subscriber(expect.clone())?,
            stats: transport.subscriber(Channel::Stats, expect.clone())?,
            control_in: transport.subscriber(Channel::Ctl, expect)?,
            control_out: transport.publisher(Channel::Ctl, &teacher)?,
            policy: transport.publisher(Channel::Policy, &teacher)?,
            transport,
        };
        let backend = net.transport.backend();
        tracing::info!(teacher = %teacher, incarnation = format!("{incarnation:016x}"), ?backend, env_steps = limiter.inserted, "learner up");
        Ok(Self {
            config,
            opts,
            teacher,
            td3: s.td3,
            replay: s.replay,
            tracker: s.tracker,
            first_policy_success: s.first_policy_success,
            explore_rng: s.explore_rng,
            evaluator,
            evaluated_at: limiter.inserted,
            net,
            ledgers: Ledgers::default(),
            window: Window::default(),
            lags: Lags::default(),
            send_failures: 0,
            last_liveliness: None,
            published_at: None,
            wants_policy: false,
            started: Instant::now(),
            first_insert: None,
            first_update: None,
            log_mark: Mark::now(&limiter),
            status_mark: Mark::now(&limiter),
            checkpointed_at: limiter.inserted,
            progress,
            episodes_csv,
            limiter,
        })
    }

    /// One turn of the loop; whether it did any work.
    fn tick(&mut self) -> crate::error::Result<bool> {
        let ingested = self.ingest()?;
        self.read_stats()?;
        self.read_joins()?;
        self.retire_the_dead()?;
        self.publish_if_due()?;
        self.grant()?;
        let updated = self.update()?;
        self.evaluate_if_due()?;
        self.log_if_due()?;
        self.status_if_due()?;
        self.checkpoint_if_due()?;
        Ok(ingested || updated)
    }

    /// Fresh experience into the replay (duplicates dropped by the ledgers).
    fn ingest(&mut self) -> crate::error::Result<bool> {
        let before = self.limiter.inserted;
        let (ledgers, replay, limiter, lags) = (&mut self.ledgers, &mut self.replay, &mut self.limiter, &mut self.lags);
        self.net.experience.drain(64, &mut |h, v| {
            let n = v.len() as u64;
            if ledgers.arrive(h.sender.index, h.incarnation, h.seq, n) == Arrival::Duplicate {
                return;
            }
            replay.push_batch(v);
            limiter.inserted += n;
            if h.policy_version != NO_POLICY {
                let behind = limiter.updates.saturating_sub(h.policy_version) as f64;
                lags.add(behind);
            }
        })?;
        let ingested = self.limiter.inserted != before;
        if ingested {
            self.first_insert.get_or_insert((Instant::now(), before));
        }
        Ok(ingested)
    }

    /// The actors' episode statistics: the success window, `episodes.csv`.
    fn read_stats(&mut self) -> crate::error::Result<()> {
        let learning_starts = self.config.td3.learning_starts;
        let (ledgers, tracker, window, first, csv) =
            (&mut self.ledgers, &mut self.tracker, &mut self.window, &mut self.first_policy_success, &mut self.episodes_csv);
        let inserted = self.limiter.inserted;
        self.net.stats.drain(usize::MAX, &mut |m| {
            if let Body::Stats(s) = m.body {
                ledgers.entry(m.header.sender.index, m.header.incarnation);
                for e in s.episodes {
                    tracker.record(e.success);
                    if e.success && inserted > learning_starts && first.is_none() {
                        *first = Some(tracker.episodes);
                    }
                    window.record_return(e.episodic_return as f64);
                    let _ = writeln!(csv, "{},{},{},{},{}", tracker.episodes, inserted, e.episodic_return, e.length, e.success as u8);
                }
            }
        })?;
        Ok(())
    }

    /// Actors that join get the weights at once.
    fn read_joins(&mut self) -> crate::error::Result<()> {
        let (ledgers, wants_policy) = (&mut self.ledgers, &mut self.wants_policy);
        self.net.control_in.drain(usize::MAX, &mut |m| {
            if let Body::Control(Control::Join) = m.body {
                ledgers.entry(m.header.sender.index, m.header.incarnation).announced_at = None;
                *wants_policy = true;
            }
        })?;
        Ok(())
    }

    /// Drops the actors the transport no longer shows alive (or unheard for too long); their
    /// unused credits return to the pool.
    fn retire_the_dead(&mut self) -> crate::error::Result<()> {
        if self.last_liveliness.is_some_and(|t| t.elapsed() < LIVELINESS_EVERY) {
            return Ok(());
        }
        let alive: BTreeSet<String> = self.net.transport.alive(&self.teacher)?;
        let timeout = Duration::from_millis(self.config.system.peer_timeout_ms);
        for gone in self.ledgers.retire(|l| {
            let heard = l.last_heard.elapsed();
            heard > timeout || (heard > DEAD_AFTER && !alive.contains(&l.index.to_string()))
        }) {
            tracing::info!(actor = gone, "actor gone: its unused credits return to the pool");
        }
        self.last_liveliness = Some(Instant::now());
        Ok(())
    }

    /// Weights to joiners, and every `system.publish_every` updates.
    fn publish_if_due(&mut self) -> crate::error::Result<()> {
        let every = self.config.system.publish_every;
        if self.wants_policy || self.published_at.is_none_or(|v| self.limiter.updates >= v + every) {
            let td3 = &self.td3;
            let weights = PolicyWeights { version: td3.updates, shape: td3.shape, params: td3.actor.snapshot()?.to_flat() };
            count_failure(self.net.policy.send(Body::Policy(weights), td3.updates), &mut self.send_failures, "policy weights");
            self.published_at = Some(self.limiter.updates);
            self.wants_policy = false;
        }
        Ok(())
    }

    /// Credits, once the expected actors joined or the join grace is over.
    fn grant(&mut self) -> crate::error::Result<()> {
        let sys = &self.config.system;
        let assembled = self.ledgers.actors.len() >= self.opts.expected_actors as usize
            || self.started.elapsed() >= Duration::from_millis(sys.join_grace_ms);
        if assembled {
            let cap = sys.credits_per_actor();
            let chunk = (sys.batch_transitions as u64).min(cap);
            grant_credits(&mut self.ledgers, &self.limiter, cap, chunk, &mut *self.net.control_out, &mut self.send_failures);
        }
        Ok(())
    }

    /// One update, when the rate limiter allows it.
    fn update(&mut self) -> crate::error::Result<bool> {
        let batch_size = self.config.td3.batch_size;
        if self.limiter.updates_ready() == 0 || self.replay.len < batch_size {
            return Ok(false);
        }
        let batch = self.replay.sample(batch_size)?;
        self.first_update.get_or_insert((Instant::now(), self.td3.updates, self.limiter.inserted));
        let u = self.td3.update(&batch)?;
        self.window.record_update(&u);
        self.limiter.updates = self.td3.updates;
        Ok(true)
    }

    /// Evaluation on the validation set (the best policy kept).
    fn evaluate_if_due(&mut self) -> crate::error::Result<()> {
        if let Some(ev) = self.evaluator.as_mut().filter(|ev| ev.due(self.evaluated_at, self.limiter.inserted)) {
            self.window.record_eval(ev.evaluate(self.limiter.inserted, &self.td3.actor)?);
        }
        self.evaluated_at = self.limiter.inserted;
        Ok(())
    }

    /// A `progress.csv` row every `train.log_every` env steps, and at the end of the budget.
    fn log_if_due(&mut self) -> crate::error::Result<()> {
        let (limiter, from) = (&self.limiter, self.log_mark.env_steps);
        if !(crossed(self.config.train.log_every, from, limiter.inserted) || (limiter.finished() && from < limiter.inserted)) {
            return Ok(());
        }
        let (sps, ups) = self.log_mark.rates(limiter);
        let row = self.window.row(limiter.inserted, limiter.updates, self.tracker.episodes, self.tracker.recent_rate(), sps);
        let l = &self.ledgers;
        let (rejected, actors, failures) = (self.net.rejected(), l.actors.len(), self.send_failures);
        let lag = self.lags.log.mean();
        self.progress.write_row(&format!("{row},{ups:.1},{lag:.1},{},{},{rejected},{failures},{actors}", l.duplicates, l.gaps))?;
        self.episodes_csv.flush().context_of(|| format!("writing {}/episodes.csv", self.opts.out_dir.display()))?;
        self.window = Window::default();
        self.lags.log = LagMean::default();
        self.log_mark = Mark::now(&self.limiter);
        Ok(())
    }

    /// `status.json` every `system.status_every_ms`, and at the end of the budget.
    fn status_if_due(&mut self) -> crate::error::Result<()> {
        let done = self.limiter.finished();
        if self.status_mark.at.elapsed() < Duration::from_millis(self.config.system.status_every_ms) && !done {
            return Ok(());
        }
        let (env_steps_per_s, updates_per_s) = self.status_mark.rates(&self.limiter);
        let status = LearnerStatus {
            region: self.teacher.clone(),
            env_steps: self.limiter.inserted,
            total_timesteps: self.config.train.total_timesteps,
            updates: self.limiter.updates,
            episodes: self.tracker.episodes,
            env_steps_per_s,
            updates_per_s,
            recent_success_rate: self.tracker.recent_rate(),
            policy_lag: self.lags.status.mean(),
            actors_alive: self.ledgers.actors.len(),
            batches: self.ledgers.batches,
            duplicates: self.ledgers.duplicates,
            gaps: self.ledgers.gaps,
            rejected: self.net.rejected(),
            done,
        };
        status.write(&self.opts.out_dir)?;
        self.lags.status = LagMean::default();
        self.status_mark = Mark::now(&self.limiter);
        Ok(())
    }

    /// A checkpoint every `train.checkpoint_every` env steps (the last one is [`Learner::finish`]'s).
    fn checkpoint_if_due(&mut self) -> crate::error::Result<()> {
        if crossed(self.config.train.checkpoint_every, self.checkpointed_at, self.limiter.inserted) && !self.limiter.finished() {
            self.save()?;
            self.checkpointed_at = self.limiter.inserted;
        }
        Ok(())
    }

    fn save(&self) -> crate::error::Result<PathBuf> {
        let (td3, config) = (&self.td3, self.config);
        let state = TrainState::capture(td3, self.limiter.inserted, &self.tracker, self.first_policy_success, &self.explore_rng, config);
        let t = &config.train;
        let replay = t.save_replay.then_some(&self.replay);
        Ok(checkpoint::save(&checkpoint_dir(&self.opts.out_dir), td3, &state, replay, t.keep_checkpoints)?)
    }

    /// The final checkpoint, the actors told to stop (when the budget is spent), and the
    /// summary, also written (atomically) as `summary.json`.
    fn finish(mut self) -> crate::error::Result<LearnerSummary> {
        // Rates end here: the final checkpoint and the stop messages are not training.
        let rate =
            |first: Option<(Instant, u64)>, now: u64| first.map_or(0.0, |(t, n)| (now - n) as f64 / t.elapsed().as_secs_f64().max(1e-9));
        let env_steps_per_s = rate(self.first_insert, self.limiter.inserted);
        let updates_per_s = rate(self.first_update.map(|(t, u, _)| (t, u)), self.limiter.updates);
        let env_steps_per_s_training = rate(self.first_update.map(|(t, _, i)| (t, i)), self.limiter.inserted);
        let path = self.save()?;
        let finished = self.limiter.finished();
        if finished {
            // Stop is idempotent: sent a few times against loss (the supervisor also ends actors
            // whose learner has finished).
            for _ in 0..3 {
                count_failure(self.net.control_out.send(Body::Control(Control::Stop), self.td3.updates), &mut self.send_failures, "stop");
                std::thread::sleep(Duration::from_millis(50));
            }
        }
        let summary = LearnerSummary {
            region: self.teacher.clone(),
            env_steps: self.limiter.inserted,
            updates: self.limiter.updates,
            episodes: self.tracker.episodes,
            recent_success_rate: self.tracker.recent_rate(),
            wall_s: self.started.elapsed().as_secs_f64(),
            env_steps_per_s,
            updates_per_s,
            env_steps_per_s_training,
            mean_policy_lag: self.lags.run.mean(),
            batches: self.ledgers.batches,
            duplicates: self.ledgers.duplicates,
            gaps: self.ledgers.gaps,
            rejected: self.net.rejected(),
            send_failures: self.send_failures,
            finished,
            checkpoint: Some(path),
            best: self.evaluator.as_ref().and_then(Evaluator::best),
        };
        self.episodes_csv.flush().context_of(|| format!("writing {}/episodes.csv", self.opts.out_dir.display()))?;
        let json = serde_json::to_string_pretty(&summary).context_of(|| "the learner summary".into())?;
        geonav_common::atomic_file::write_atomic(&self.opts.out_dir.join("summary.json"), &[json.as_bytes()])
            .context_of(|| format!("writing {}/summary.json", self.opts.out_dir.display()))?;
        tracing::info!(?summary, "learner stopping");
        Ok(summary)
    }
}

/// Whether a multiple of `every` lies in `(from, to]`.
fn crossed(every: u64, from: u64, to: u64) -> bool {
    to / every > from / every
}

/// The limiter of a learner at `inserted` env steps with `updates` done. While its warm-up is
/// ahead (fresh, or resumed without a replay) the updates so far are the base of what comes
/// after it. Once past it (resumed with its replay) the run's own schedule goes on, counted
/// from its first warm-up: updates the learner still owed at its checkpoint (it may lag its
/// inserts by the band) are owed still, so a run killed again and again ends with exactly its
/// budget of updates, as one never killed.
fn limiter_for(config: &TeacherConfig, inserted: u64, updates: u64, warmup_until: u64, random_until: u64) -> RateLimiter {
    RateLimiter {
        inserted,
        updates,
        warmup_until,
        random_until: if inserted == 0 { random_until } else { 0 },
        updates_at_warmup: if warmup_until > inserted { updates } else { 0 },
        updates_per_step: config.td3.updates_per_step,
        band: config.system.rate_error_band,
        total: config.train.total_timesteps,
        train: config.system.updates,
    }
}

fn count_failure(r: Result<geonav_transport::Delivery, geonav_transport::TransportError>, failures: &mut u64, what: &str) {
    if let Err(e) = r {
        if *failures == 0 {
            tracing::warn!("sending {what} failed: {e} (further failures are only counted)");
        }
        *failures += 1;
    }
}

/// Tops every known actor up to `cap` outstanding credits within the limiter's allowance, in
/// grants of at least `chunk` (so batches stay full) unless the rest of the budget is smaller,
/// and (re)sends the grants that changed or are due for a resend.
fn grant_credits(ledgers: &mut Ledgers, limiter: &RateLimiter, cap: u64, chunk: u64, ctl: &mut dyn MessagePublisher, failures: &mut u64) {
    let mut position = limiter.inserted + ledgers.outstanding();
    let allowance = limiter.insert_allowance();
    for l in ledgers.actors.values_mut() {
        let room = cap.saturating_sub(l.outstanding()).min(allowance.saturating_sub(position));
        let last_of_budget = allowance >= limiter.total && room == allowance.saturating_sub(position);
        if room >= chunk || (room > 0 && last_of_budget) {
            let random = limiter.random_until.saturating_sub(position).min(room);
            if random > 0 {
                l.random_until = l.granted.max(l.received) + random;
            }
            l.granted = l.granted.max(l.received) + room;
            position += room;
        }
        let due = l.granted != l.announced || l.announced_acked != l.acked() || l.announced_at.is_none_or(|t| t.elapsed() >= REGRANT_EVERY);
        if due && l.granted > 0 {
            let msg = Body::Control(Control::Credits {
                actor: l.index,
                incarnation: l.incarnation,
                granted: l.granted,
                random_until: l.random_until,
                acked: l.acked(),
            });
            count_failure(ctl.send(msg, NO_POLICY), failures, "credits");
            l.announced = l.granted;
            l.announced_acked = l.acked();
            l.announced_at = Some(Instant::now());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geonav_common::Config;

    #[test]
    fn a_learner_resumed_with_its_replay_still_owes_the_updates_it_lagged_by() {
        let mut config = Config::default();
        config.td3.learning_starts = 500;
        config.train.total_timesteps = 10_000;
        // Resumed with the replay at 5000 env steps, 100 updates behind the schedule.
        let l = limiter_for(&config.teacher(None), 5000, 4400, 500, 500);
        assert_eq!(l.updates_ready(), 100);
        let mut l = RateLimiter { inserted: 10_000, updates: 9400, ..l };
        assert!(!l.finished());
        l.updates = 9500;
        assert!(l.finished(), "the budget: total - learning_starts updates");
        // Resumed without it: a new warm-up of 500 steps, nothing owed before it ends.
        let l = limiter_for(&config.teacher(None), 5000, 4400, 5500, 500);
        assert_eq!(l.updates_ready(), 0);
        assert_eq!(RateLimiter { inserted: 6000, ..l }.updates_ready(), 500);
    }
}
