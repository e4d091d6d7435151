//! The single-process training loop: the paper's serial TD3 (one env, one gradient update per
//! env step after `learning_starts` uniformly random steps). The reference the distributed
//! system must match.
//!
//! Outputs in the run directory: `config.toml`, `progress.csv` (a row every `train.log_every`
//! env steps, cleanrl's metric names), `episodes.csv` (a row per episode), `checkpoints/`.
//! Resuming (`resume = true`) continues from the newest usable checkpoint ([`crate::start`]);
//! the episode in flight at the checkpoint is dropped (a new one starts).
//!
//! The loop is [`SerialRun`]: one env step ([`SerialRun::act`]), the updates it allows
//! ([`SerialRun::update`]), then the evaluation, log and checkpoint that are due. A
//! [`TrainWatch`] ([`train_watched`]) sees each evaluation and log row and may stop the run
//! early; it then checkpoints the step it stopped at (`stopped_early` in the summary).

use std::collections::VecDeque;
use std::fs::{self, File};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use geonav_common::atomic_file::replace_file;
use geonav_common::config::TeacherConfig;
use geonav_common::error_context::Context;
use geonav_common::exploration;
use geonav_common::metrics::SuccessTracker;
use geonav_common::nn::policy::PolicySnapshot;
use geonav_common::seed_streams::SeedStreams;
use geonav_common::train_env::TrainEnv;
use indicatif::{ProgressBar, ProgressStyle};
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

use crate::checkpoint::{self, TrainState, checkpoint_dir};
use crate::evaluation::{Evaluation, Evaluator};
use crate::replay::ReplayBuffer;
use crate::start::{Start, start};
use crate::td3::Td3;
use crate::train_log::{EPISODE_COLUMNS, PROGRESS_COLUMNS, ProgressLog, Window, open_csv};
use crate::watch::{Next, TrainWatch, Unwatched};

/// How to run.
#[derive(Clone, Debug)]
pub struct TrainOptions {
    pub out_dir: PathBuf,
    pub resume: bool,
    /// Show a progress bar (on a terminal).
    pub progress: bool,
}

/// What a finished run reports.
#[derive(Clone, Debug, Serialize)]
pub struct TrainSummary {
    pub env_steps: u64,
    pub updates: u64,
    pub episodes: u64,
    pub first_success_episode: Option<u64>,
    /// The episode of the first success under the learned policy (after `learning_starts`;
    /// the random warm-up is the same for every reward mode, so this is what they differ in).
    pub first_policy_success_episode: Option<u64>,
    /// Success rate over the last `train.success_window` episodes, in [0, 1].
    pub recent_success_rate: f64,
    /// Mean return of the last `train.success_window` episodes.
    pub recent_return: f64,
    pub wall_s: f64,
    pub steps_per_s: f64,
    pub checkpoint: PathBuf,
    /// The best evaluation on the validation set (`best.safetensors`), if evaluated.
    pub best: Option<Evaluation>,
    /// Every evaluation on the validation set of this call, in order (a resumed run lists
    /// only its own).
    pub evaluations: Vec<Evaluation>,
    /// A watcher stopped the run before `train.total_timesteps` ([`train_watched`]).
    pub stopped_early: bool,
}

/// Trains TD3 on `env` with `config` (`[td3]`, `[train]`), writing into `opts.out_dir`.
pub fn train<E: TrainEnv>(env: &mut E, config: &TeacherConfig, opts: &TrainOptions) -> crate::error::Result<TrainSummary> {
    train_with(env, config, opts, None)
}

/// [`train`], evaluating the policy on a validation set on the evaluator's schedule and
/// keeping the best one (`train.eval_every`).
pub fn train_with<E: TrainEnv>(
    env: &mut E,
    config: &TeacherConfig,
    opts: &TrainOptions,
    evaluator: Option<&mut Evaluator>,
) -> crate::error::Result<TrainSummary> {
    train_watched(env, config, opts, evaluator, &mut Unwatched)
}

/// [`train_with`], telling `watch` of every evaluation and log row; when it answers
/// [`Next::Stop`] the run checkpoints that step and ends (`stopped_early`).
pub fn train_watched<E: TrainEnv>(
    env: &mut E,
    config: &TeacherConfig,
    opts: &TrainOptions,
    mut evaluator: Option<&mut Evaluator>,
    watch: &mut dyn TrainWatch,
) -> crate::error::Result<TrainSummary> {
    fs::create_dir_all(&opts.out_dir).context_of(|| format!("creating {}", opts.out_dir.display()))?;
    replace_file(&opts.out_dir.join("config.toml"), config.to_toml().as_bytes())?;
    let begin = start(config, env.obs_dim(), env.act_dim(), &checkpoint_dir(&opts.out_dir), opts.resume)?;
    let mut run = SerialRun::new(config, opts, begin)?;
    let first_episode = SeedStreams::new(config.train.seed).training_episode(run.tracker.episodes);
    env.reset(Some(first_episode), &mut run.obs)?;
    let mut next = Next::Continue;
    while run.env_steps < config.train.total_timesteps && next == Next::Continue {
        run.act(env)?;
        run.update()?;
        if let Some(ev) = evaluator.as_deref_mut().filter(|ev| ev.due(run.env_steps - 1, run.env_steps)) {
            let e = ev.evaluate(run.env_steps, &run.td3.actor)?;
            run.window.record_eval(e);
            run.evaluations.push(e);
            next = watch.evaluated(&e);
        }
        if run.log_if_due(next == Next::Stop)? && next == Next::Continue {
            next = watch.logged(run.env_steps);
        }
        run.checkpoint_if_due(next == Next::Stop)?;
    }
    run.finish(evaluator.and_then(|ev| ev.best()), next == Next::Stop)
}

/// The state of the serial loop between env steps.
struct SerialRun<'a> {
    config: &'a TeacherConfig,
    opts: &'a TrainOptions,
    td3: Td3,
    replay: ReplayBuffer,
    explore_rng: Pcg64Mcg,
    tracker: SuccessTracker,
    first_policy_success: Option<u64>,
    env_steps: u64,
    warmup_until: u64,
    /// The actor the env steps with (refreshed after every actor update).
    policy: PolicySnapshot,
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    action: Vec<f32>,
    episode: (f64, u64),
    recent_returns: VecDeque<f64>,
    window: Window,
    progress: ProgressLog,
    episodes_csv: File,
    bar: ProgressBar,
    started: Instant,
    last_log: (Instant, u64),
    last_checkpoint: Option<PathBuf>,
    evaluations: Vec<Evaluation>,
}

impl<'a> SerialRun<'a> {
    fn new(config: &'a TeacherConfig, opts: &'a TrainOptions, s: Start) -> crate::error::Result<Self> {
        let (t, obs_dim) = (&config.train, s.td3.shape.obs_dim);
        let resumed_at = s.resumed.then_some(s.env_steps);
        let progress = ProgressLog::open(&opts.out_dir, &PROGRESS_COLUMNS, resumed_at, config.train.tensorboard)?;
        let episodes_csv = open_csv(&opts.out_dir.join("episodes.csv"), &EPISODE_COLUMNS, resumed_at)?;
        let bar = if opts.progress { ProgressBar::new(t.total_timesteps) } else { ProgressBar::hidden() };
        bar.set_style(
            ProgressStyle::with_template("{elapsed_precise} [{wide_bar}] {pos}/{len} steps {per_sec} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_position(s.env_steps);
        Ok(Self {
            config,
            opts,
            policy: s.td3.actor.snapshot()?,
            action: vec![0.0; s.td3.shape.act_dim],
            td3: s.td3,
            replay: s.replay,
            explore_rng: s.explore_rng,
            tracker: s.tracker,
            first_policy_success: s.first_policy_success,
            env_steps: s.env_steps,
            warmup_until: s.warmup_until,
            obs: vec![0.0; obs_dim],
            next_obs: vec![0.0; obs_dim],
            episode: (0.0, 0),
            recent_returns: VecDeque::with_capacity(t.success_window),
            window: Window::default(),
            progress,
            episodes_csv,
            bar,
            started: Instant::now(),
            last_log: (Instant::now(), s.env_steps),
            last_checkpoint: None,
            evaluations: Vec::new(),
        })
    }

    /// One env step with the warm-up's random action or the noisy policy; the transition
    /// into the replay, and at an episode's end its statistics and a reset.
    fn act<E: TrainEnv>(&mut self, env: &mut E) -> crate::error::Result<()> {
        let c = &self.config.td3;
        if self.env_steps < c.learning_starts {
            exploration::random_action(&mut self.action, &mut self.explore_rng);
        } else {
            self.policy.act_into(&self.obs, &mut self.action);
            exploration::add_noise(&mut self.action, c.exploration_noise, &mut self.explore_rng);
        }
        let s = env.step(&self.action, &mut self.next_obs);
        self.replay.push(&self.obs, &self.action, s.reward, &self.next_obs, s.terminated);
        self.episode.0 += s.reward as f64;
        self.episode.1 += 1;
        self.env_steps += 1;
        std::mem::swap(&mut self.obs, &mut self.next_obs);
        if s.terminated || s.truncated {
            self.end_episode(s.success)?;
            env.reset(None, &mut self.obs)?;
        }
        Ok(())
    }

    fn end_episode(&mut self, success: bool) -> crate::error::Result<()> {
        let (ep_return, ep_len) = std::mem::take(&mut self.episode);
        self.tracker.record(success);
        if success && self.env_steps > self.config.td3.learning_starts && self.first_policy_success.is_none() {
            self.first_policy_success = Some(self.tracker.episodes);
        }
        if self.recent_returns.len() == self.config.train.success_window {
            self.recent_returns.pop_front();
        }
        self.recent_returns.push_back(ep_return);
        self.window.record_return(ep_return);
        writeln!(self.episodes_csv, "{},{},{},{},{}", self.tracker.episodes, self.env_steps, ep_return, ep_len, success as u8)
            .context_of(|| format!("writing {}/episodes.csv", self.opts.out_dir.display()))?;
        Ok(())
    }

    /// `td3.updates_per_step` updates once the warm-up is over.
    fn update(&mut self) -> crate::error::Result<()> {
        let c = &self.config.td3;
        if self.env_steps <= self.warmup_until || self.replay.len < c.batch_size {
            return Ok(());
        }
        for _ in 0..c.updates_per_step {
            let batch = self.replay.sample(c.batch_size)?;
            let u = self.td3.update(&batch)?;
            self.window.record_update(&u);
            if u.actor_loss.is_some() {
                self.policy = self.td3.actor.snapshot()?;
            }
        }
        Ok(())
    }

    /// Writes a row of `progress.csv` when one is due (or `now`); whether it did.
    fn log_if_due(&mut self, now: bool) -> crate::error::Result<bool> {
        let t = &self.config.train;
        if !(now || self.env_steps.is_multiple_of(t.log_every) || self.env_steps == t.total_timesteps) {
            return Ok(false);
        }
        let (log_t, log_step) = self.last_log;
        let sps = (self.env_steps - log_step) as f64 / log_t.elapsed().as_secs_f64().max(1e-9);
        let row = self.window.row(self.env_steps, self.td3.updates, self.tracker.episodes, self.tracker.recent_rate(), sps);
        self.progress.write_row(&row)?;
        self.episodes_csv.flush().context_of(|| format!("writing {}/episodes.csv", self.opts.out_dir.display()))?;
        self.window = Window::default();
        self.last_log = (Instant::now(), self.env_steps);
        self.bar.set_position(self.env_steps);
        self.bar.set_message(format!(
            "SR(last {}) {:.0} per mille, {} episodes",
            t.success_window,
            1000.0 * self.tracker.recent_rate(),
            self.tracker.episodes
        ));
        Ok(true)
    }

    /// A checkpoint every `train.checkpoint_every` steps, at the end, and when `now`.
    fn checkpoint_if_due(&mut self, now: bool) -> crate::error::Result<()> {
        let t = &self.config.train;
        if now || self.env_steps.is_multiple_of(t.checkpoint_every) || self.env_steps == t.total_timesteps {
            let state =
                TrainState::capture(&self.td3, self.env_steps, &self.tracker, self.first_policy_success, &self.explore_rng, self.config);
            let dir = checkpoint_dir(&self.opts.out_dir);
            self.last_checkpoint =
                Some(checkpoint::save(&dir, &self.td3, &state, t.save_replay.then_some(&self.replay), t.keep_checkpoints)?);
        }
        Ok(())
    }

    /// The summary, also written (atomically) as `summary.json`.
    fn finish(self, best: Option<Evaluation>, stopped_early: bool) -> crate::error::Result<TrainSummary> {
        self.bar.finish_and_clear();
        let wall_s = self.started.elapsed().as_secs_f64();
        let returns = &self.recent_returns;
        let summary = TrainSummary {
            env_steps: self.env_steps,
            updates: self.td3.updates,
            episodes: self.tracker.episodes,
            first_success_episode: self.tracker.first_success_episode,
            first_policy_success_episode: self.first_policy_success,
            recent_success_rate: self.tracker.recent_rate(),
            recent_return: if returns.is_empty() { 0.0 } else { returns.iter().sum::<f64>() / returns.len() as f64 },
            wall_s,
            steps_per_s: self.env_steps as f64 / wall_s.max(1e-9),
            checkpoint: self.last_checkpoint.unwrap_or_else(|| checkpoint_dir(&self.opts.out_dir)),
            best,
            evaluations: self.evaluations,
            stopped_early,
        };
        let path = self.opts.out_dir.join("summary.json");
        geonav_common::atomic_file::write_atomic(
            &path,
            &[serde_json::to_string_pretty(&summary).context_of(|| "the training summary".into())?.as_bytes()],
        )
        .context_of(|| format!("writing {}", path.display()))?;
        Ok(summary)
    }
}
