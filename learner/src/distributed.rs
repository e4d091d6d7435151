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
use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;
use geonav_common::metrics::SuccessTracker;
use geonav_common::task::derive_seed;
use geonav_common::wire::codec::Expectation;
use geonav_common::wire::keys::Channel;
use geonav_common::wire::message::{Body, Control, NO_POLICY, PolicyWeights, Role};
use geonav_common::{Config, World};
use geonav_transport::{ExperienceSubscriber, Identity, MessagePublisher, MessageSubscriber, Transport, connect};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::Td3;
use crate::checkpoint::{self, TrainState, checkpoint_dir};
use crate::evaluation::Evaluator;
use crate::ledger::{Arrival, Ledgers};
use crate::rate_limiter::RateLimiter;
use crate::replay::ReplayBuffer;
use crate::status::LearnerStatus;
use crate::train_log::{EPISODE_COLUMNS, PROGRESS_COLUMNS, SYSTEM_COLUMNS, Window, open_csv};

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

/// Counters over one log or status interval.
#[derive(Default)]
struct Interval {
    lag_sum: f64,
    lag_n: u64,
}

/// Runs the learner of `opts.region` until its budget is spent or `stop` is raised.
pub fn run_learner(config: &Config, opts: &LearnerOptions, stop: &AtomicBool) -> anyhow::Result<LearnerSummary> {
    let config = &config.for_teacher(opts.reward);
    // The key-space segment and the summary's name: the region, or `<region>-<reward>`.
    let teacher = geonav_common::config::teacher_id(&opts.region, opts.reward);
    let c = &config.td3;
    let t = &config.train;
    let sys = &config.system;
    std::fs::create_dir_all(&opts.out_dir).with_context(|| format!("creating {}", opts.out_dir.display()))?;
    std::fs::write(opts.out_dir.join("config.toml"), config.to_toml())?;
    let world = World::new(config.clone())?;
    let obs_dim = world.env_spec(&opts.region)?.obs_dim();
    let act_dim = 2;
    let ckpt_dir = checkpoint_dir(&opts.out_dir);

    let mut tracker = SuccessTracker::new(t.success_window);
    let mut first_policy_success = None;
    let resume = opts.resume && !checkpoint::list(&ckpt_dir).is_empty();
    let (mut td3, mut replay, mut limiter) = if resume {
        let loaded = checkpoint::load_latest(&ckpt_dir).context("resuming")?;
        anyhow::ensure!(
            loaded.state.shape.obs_dim == obs_dim,
            "checkpoint {} has obs_dim {}, region {} has {obs_dim}",
            loaded.path.display(),
            loaded.state.shape.obs_dim,
            opts.region
        );
        tracing::info!(path = %loaded.path.display(), env_steps = loaded.state.env_steps, "resuming");
        let mut td3 = loaded.td3;
        td3.cfg = c.clone();
        tracker.episodes = loaded.state.episodes;
        tracker.first_success_episode = loaded.state.first_success_episode;
        first_policy_success = loaded.state.first_policy_success_episode;
        for s in &loaded.state.recent_successes {
            tracker.record_window_only(*s);
        }
        let steps = loaded.state.env_steps;
        let (replay, warmup_until) = match loaded.replay {
            Some(rb) => (rb, steps),
            None => (ReplayBuffer::new(obs_dim, act_dim, c.buffer_size, derive_seed(t.seed, 2 + steps)), steps + c.learning_starts),
        };
        let limiter = limiter_for(config, steps, td3.updates, warmup_until, c.learning_starts);
        (td3, replay, limiter)
    } else {
        let td3 = Td3::new(c, obs_dim, act_dim, derive_seed(t.seed, 1))?;
        let replay = ReplayBuffer::new(obs_dim, act_dim, c.buffer_size, derive_seed(t.seed, 2));
        (td3, replay, limiter_for(config, 0, 0, c.learning_starts, c.learning_starts))
    };
    let explore_rng = Pcg64Mcg::seed_from_u64(derive_seed(t.seed, 3));
    let mut evaluator = Evaluator::new(&world, &opts.region, config, &opts.out_dir, resume)?;
    let mut progress_csv = open_csv(&opts.out_dir.join("progress.csv"), &[&PROGRESS_COLUMNS[..], &SYSTEM_COLUMNS[..]].concat(), resume)?;
    let mut episodes_csv = open_csv(&opts.out_dir.join("episodes.csv"), &EPISODE_COLUMNS, resume)?;

    let identity = Identity::new(&opts.run, Role::Learner, &teacher, 0)?;
    let run_id = identity.run_id;
    let incarnation = identity.incarnation;
    let mut transport: Box<dyn Transport> = connect(&config.transport, identity)?;
    let expect = Expectation { run_id, region: Some(teacher.clone()), obs_dim, act_dim, policy: td3.shape };
    let mut exp_sub = transport.experience_subscriber(expect.clone())?;
    let mut stats_sub = transport.subscriber(Channel::Stats, expect.clone())?;
    let mut ctl_sub = transport.subscriber(Channel::Ctl, expect.clone())?;
    let mut ctl_pub = transport.publisher(Channel::Ctl, &teacher)?;
    let mut policy_pub = transport.publisher(Channel::Policy, &teacher)?;
    tracing::info!(teacher = %teacher, incarnation = format!("{incarnation:016x}"), backend = ?transport.backend(), env_steps = limiter.inserted, "learner up");

    let cap = sys.credits_per_actor();
    let mut ledgers = Ledgers::default();
    let mut window = Window::default();
    let mut interval = Interval::default();
    let mut status_interval = Interval::default();
    let (mut lag_total, mut lag_count) = (0.0f64, 0u64);
    let mut send_failures = 0u64;
    let mut last_liveliness: Option<Instant> = None;
    let mut published_at: Option<u64> = None;
    let mut wants_policy = false;
    let start = Instant::now();
    let start_steps = limiter.inserted;
    let mut first_insert: Option<(Instant, u64)> = None;
    let mut first_update: Option<(Instant, u64, u64)> = None;
    let (mut log_t, mut log_steps, mut log_updates) = (Instant::now(), limiter.inserted, limiter.updates);
    let (mut status_t, mut status_steps, mut status_updates) = (Instant::now(), limiter.inserted, limiter.updates);
    let status_every = Duration::from_millis(sys.status_every_ms);
    let join_grace = Duration::from_millis(sys.join_grace_ms);
    let mut last_checkpoint = None;
    let mut evaluated_at = limiter.inserted;
    limiter.updates = td3.updates;

    loop {
        let mut busy = false;
        if stop.load(Ordering::Relaxed) {
            tracing::info!("stop requested: checkpointing and leaving");
            break;
        }
        // Experience: dedup, insert.
        let before = limiter.inserted;
        let mut inserted_batch = |h: &geonav_common::wire::message::Header, v: &geonav_common::wire::message::ExperienceView<'_>| {
            let n = v.len() as u64;
            if ledgers.arrive(h.sender.index, h.incarnation, h.seq, n) == Arrival::Duplicate {
                return;
            }
            replay.push_batch(v);
            limiter.inserted += n;
            if h.policy_version != NO_POLICY {
                let lag = limiter.updates.saturating_sub(h.policy_version) as f64;
                interval.lag_sum += lag;
                interval.lag_n += 1;
                status_interval.lag_sum += lag;
                status_interval.lag_n += 1;
                lag_total += lag;
                lag_count += 1;
            }
        };
        exp_sub.drain(64, &mut inserted_batch)?;
        if limiter.inserted != before {
            busy = true;
            first_insert.get_or_insert((Instant::now(), before));
        }

        // Episode statistics and joins.
        stats_sub.drain(usize::MAX, &mut |m| {
            if let Body::Stats(s) = m.body {
                ledgers.entry(m.header.sender.index, m.header.incarnation);
                for e in s.episodes {
                    tracker.record(e.success);
                    if e.success && limiter.inserted > config.td3.learning_starts && first_policy_success.is_none() {
                        first_policy_success = Some(tracker.episodes);
                    }
                    window.record_return(e.episodic_return as f64);
                    let _ = writeln!(
                        episodes_csv,
                        "{},{},{},{},{}",
                        tracker.episodes, limiter.inserted, e.episodic_return, e.length, e.success as u8
                    );
                }
            }
        })?;
        ctl_sub.drain(usize::MAX, &mut |m| {
            if let Body::Control(Control::Join) = m.body {
                let l = ledgers.entry(m.header.sender.index, m.header.incarnation);
                l.announced_at = None;
                wants_policy = true;
            }
        })?;

        // Who is alive.
        if last_liveliness.is_none_or(|t| t.elapsed() >= LIVELINESS_EVERY) {
            let alive: BTreeSet<String> = transport.alive(&teacher)?;
            let timeout = Duration::from_millis(sys.peer_timeout_ms);
            for gone in ledgers.retire(|l| {
                let heard = l.last_heard.elapsed();
                heard > timeout || (heard > DEAD_AFTER && !alive.contains(&l.index.to_string()))
            }) {
                tracing::info!(actor = gone, "actor gone: its unused credits return to the pool");
            }
            last_liveliness = Some(Instant::now());
        }

        // Weights: to joiners, and every `publish_every` updates.
        if wants_policy || published_at.is_none_or(|v| limiter.updates >= v + sys.publish_every) {
            let weights = PolicyWeights { version: td3.updates, shape: td3.shape, params: td3.actor.snapshot()?.to_flat() };
            count_failure(policy_pub.send(Body::Policy(weights), td3.updates), &mut send_failures, "policy weights");
            published_at = Some(limiter.updates);
            wants_policy = false;
        }

        // Credits.
        let assembled = ledgers.actors.len() >= opts.expected_actors as usize || start.elapsed() >= join_grace;
        if assembled {
            grant_credits(&mut ledgers, &limiter, cap, (sys.batch_transitions as u64).min(cap), &mut *ctl_pub, &mut send_failures);
        }

        // Updates.
        if limiter.updates_ready() > 0 && replay.len >= c.batch_size {
            let batch = replay.sample(c.batch_size)?;
            first_update.get_or_insert((Instant::now(), td3.updates, limiter.inserted));
            let u = td3.update(&batch)?;
            window.record_update(&u);
            limiter.updates = td3.updates;
            busy = true;
        }

        // Evaluation on the validation set (the best policy kept).
        if let Some(ev) = evaluator.as_mut().filter(|ev| ev.due(evaluated_at, limiter.inserted)) {
            window.record_eval(ev.evaluate(limiter.inserted, &td3.actor)?);
        }
        evaluated_at = limiter.inserted;

        // Logs, status, checkpoints.
        let crossed = |every: u64, from: u64, to: u64| to / every > from / every;
        let now_done = limiter.finished();
        if crossed(t.log_every, log_steps, limiter.inserted) || (now_done && log_steps < limiter.inserted) {
            let dt = log_t.elapsed().as_secs_f64().max(1e-9);
            let sps = (limiter.inserted - log_steps) as f64 / dt;
            let ups = (limiter.updates - log_updates) as f64 / dt;
            let lag = if interval.lag_n == 0 { 0.0 } else { interval.lag_sum / interval.lag_n as f64 };
            writeln!(
                progress_csv,
                "{},{ups:.1},{lag:.1},{},{},{},{send_failures},{}",
                window.row(limiter.inserted, limiter.updates, tracker.episodes, tracker.recent_rate(), sps),
                ledgers.duplicates,
                ledgers.gaps,
                rejected(&*exp_sub, &[&*stats_sub, &*ctl_sub]),
                ledgers.actors.len()
            )?;
            progress_csv.flush()?;
            episodes_csv.flush()?;
            window = Window::default();
            interval = Interval::default();
            (log_t, log_steps, log_updates) = (Instant::now(), limiter.inserted, limiter.updates);
        }
        if status_t.elapsed() >= status_every || now_done {
            let dt = status_t.elapsed().as_secs_f64().max(1e-9);
            let status = LearnerStatus {
                region: teacher.clone(),
                env_steps: limiter.inserted,
                total_timesteps: t.total_timesteps,
                updates: limiter.updates,
                episodes: tracker.episodes,
                env_steps_per_s: (limiter.inserted - status_steps) as f64 / dt,
                updates_per_s: (limiter.updates - status_updates) as f64 / dt,
                recent_success_rate: tracker.recent_rate(),
                policy_lag: if status_interval.lag_n == 0 { 0.0 } else { status_interval.lag_sum / status_interval.lag_n as f64 },
                actors_alive: ledgers.actors.len(),
                batches: ledgers.batches,
                duplicates: ledgers.duplicates,
                gaps: ledgers.gaps,
                rejected: rejected(&*exp_sub, &[&*stats_sub, &*ctl_sub]),
                done: now_done,
            };
            status.write(&opts.out_dir)?;
            status_interval = Interval::default();
            (status_t, status_steps, status_updates) = (Instant::now(), limiter.inserted, limiter.updates);
        }
        if crossed(t.checkpoint_every, last_checkpoint_steps(&last_checkpoint, start_steps), limiter.inserted) && !now_done {
            last_checkpoint =
                Some((limiter.inserted, save(&td3, &replay, &limiter, &tracker, first_policy_success, &explore_rng, config, &ckpt_dir)?));
        }
        if now_done {
            tracing::info!(env_steps = limiter.inserted, updates = limiter.updates, "budget spent: stopping the actors");
            break;
        }
        if !busy {
            std::thread::sleep(Duration::from_micros(200));
        }
    }
    // Rates end here: the final checkpoint and the stop messages are not training.
    let rate = |first: Option<(Instant, u64)>, now: u64| first.map_or(0.0, |(t, n)| (now - n) as f64 / t.elapsed().as_secs_f64().max(1e-9));
    let env_steps_per_s = rate(first_insert, limiter.inserted);
    let updates_per_s = rate(first_update.map(|(t, u, _)| (t, u)), limiter.updates);
    let env_steps_per_s_training = rate(first_update.map(|(t, _, i)| (t, i)), limiter.inserted);
    let path = save(&td3, &replay, &limiter, &tracker, first_policy_success, &explore_rng, config, &ckpt_dir)?;
    let finished = limiter.finished();
    if finished {
        // Stop is idempotent: sent a few times against loss (the supervisor also ends actors
        // whose learner has finished).
        for _ in 0..3 {
            count_failure(ctl_pub.send(Body::Control(Control::Stop), td3.updates), &mut send_failures, "stop");
            std::thread::sleep(Duration::from_millis(50));
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    let summary = LearnerSummary {
        region: teacher.clone(),
        env_steps: limiter.inserted,
        updates: limiter.updates,
        episodes: tracker.episodes,
        recent_success_rate: tracker.recent_rate(),
        wall_s,
        env_steps_per_s,
        updates_per_s,
        env_steps_per_s_training,
        mean_policy_lag: if lag_count == 0 { 0.0 } else { lag_total / lag_count as f64 },
        batches: ledgers.batches,
        duplicates: ledgers.duplicates,
        gaps: ledgers.gaps,
        rejected: rejected(&*exp_sub, &[&*stats_sub, &*ctl_sub]),
        send_failures,
        finished,
        checkpoint: Some(path),
        best: evaluator.as_ref().and_then(Evaluator::best),
    };
    progress_csv.flush()?;
    episodes_csv.flush()?;
    geonav_common::atomic_file::write_atomic(&opts.out_dir.join("summary.json"), &[serde_json::to_string_pretty(&summary)?.as_bytes()])?;
    tracing::info!(?summary, "learner stopping");
    Ok(summary)
}

/// Messages the learner's subscribers refused, over all of them.
fn rejected(exp: &dyn ExperienceSubscriber, others: &[&dyn MessageSubscriber]) -> u64 {
    exp.rejects().total() + others.iter().map(|s| s.rejects().total()).sum::<u64>()
}

fn limiter_for(config: &Config, inserted: u64, updates: u64, warmup_until: u64, random_until: u64) -> RateLimiter {
    RateLimiter {
        inserted,
        updates,
        warmup_until,
        random_until: if inserted == 0 { random_until } else { 0 },
        updates_at_warmup: updates,
        updates_per_step: config.td3.updates_per_step,
        band: config.system.rate_error_band,
        total: config.train.total_timesteps,
        train: config.system.updates,
    }
}

fn last_checkpoint_steps(last: &Option<(u64, PathBuf)>, start: u64) -> u64 {
    last.as_ref().map_or(start, |(s, _)| *s)
}

#[allow(clippy::too_many_arguments)]
fn save(
    td3: &Td3,
    replay: &ReplayBuffer,
    limiter: &RateLimiter,
    tracker: &SuccessTracker,
    first_policy_success: Option<u64>,
    explore_rng: &Pcg64Mcg,
    config: &Config,
    dir: &std::path::Path,
) -> anyhow::Result<PathBuf> {
    let state = TrainState::capture(td3, limiter.inserted, tracker, first_policy_success, explore_rng, config);
    Ok(checkpoint::save(dir, td3, &state, config.train.save_replay.then_some(replay), config.train.keep_checkpoints)?)
}

fn count_failure(r: Result<usize, geonav_transport::TransportError>, failures: &mut u64, what: &str) {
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
