//! `geonav chaos --run results/<run>`: faults against a running run (`geonav run` or this
//! host's `geonav up`), then one account. The faults: kill -9 an actor, kill -9 a learner,
//! pause a learner (SIGSTOP, 1-10 s, then SIGCONT), kill -9 the distiller.
//!
//! Without a plan it draws a seeded random mix (half actor kills, a quarter learner kills, a
//! quarter pauses; the distiller is left alone). With a plan (`--actor-kills N` and the like)
//! it injects exactly the planned faults, each drawn in seeded order with a weight of what is
//! left of its kind, among the processes that run at that moment. The teacher stage's faults
//! (actor and learner kills, pauses) are paced by the learners' progress: the share of them
//! injected never runs ahead of the learners' mean share of their TD3 updates done, so they
//! spread evenly over the stage's wall time (env steps would put a quarter of them into the
//! random warm-up, which takes seconds). `--until-done` keeps it going through every stage of the run, and checks
//! each teacher's budget at the end.
//!
//! After a kill it waits for the supervisor to start the process again (a new pid in
//! `processes.json`) and records how long that took. A fault only hits a process that has run
//! for `system.healthy_after_ms`: a fault on a healthy process, not a crash loop (which the
//! supervisor answers with a growing backoff, by design). Only processes whose command line
//! names the run (or its directory) are touched; a paused process is always resumed, also on
//! Ctrl-C.
//!
//! The batch counters are the learners' (`status.json`). A learner counts since its process
//! started, so the counters of a learner read just before chaos kills it are kept and added to
//! those of its later processes.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;
use geonav_common::Config;
use geonav_learner::distributed::LearnerSummary;
use geonav_learner::status::LearnerStatus;
use rand::{RngExt, SeedableRng};
use serde::Serialize;

use crate::run::PidsFile;
use crate::signals::stop_flag;

/// What `geonav chaos` is asked to do.
#[derive(Clone, Debug)]
pub struct ChaosOptions {
    /// The running run's directory (with its `processes.json`).
    pub run: PathBuf,
    /// How long to inject faults (it stops earlier when the run ends).
    pub minutes: f64,
    /// Seed of the fault sequence.
    pub seed: u64,
    /// Mean seconds between faults.
    pub every_s: f64,
    /// Keep going through every stage until the run ends, then check each teacher's budget.
    pub until_done: bool,
    /// A fault plan instead of the random mix (kinds not named are not injected).
    pub plan: FaultPlan,
    /// Least seconds between two distiller kills.
    pub distiller_every_s: f64,
    /// The run directory whose learners' progress paces a plan (default: `run`).
    pub progress_from: Option<PathBuf>,
    /// Print the account as one JSON object.
    pub json: bool,
}

/// Planned faults of each kind; all `None`: the random mix.
#[derive(Clone, Copy, Debug, Default)]
pub struct FaultPlan {
    pub actor_kills: Option<u64>,
    pub learner_kills: Option<u64>,
    pub learner_pauses: Option<u64>,
    pub distiller_kills: Option<u64>,
}

/// What a chaos session did and what the learners counted meanwhile.
#[derive(Debug, Default, Serialize)]
pub struct Account {
    pub faults_injected: u64,
    pub actor_kills: u64,
    pub learner_kills: u64,
    pub learner_pauses: u64,
    pub distiller_kills: u64,
    /// Planned faults never injected (the stage they need was over first).
    pub planned_not_injected: u64,
    /// Batches the learners know were sent: ingested + lost.
    pub batches_produced: u64,
    /// Fresh batches taken in, over every learner process.
    pub batches_ingested: u64,
    /// Batches missing at the learners still running at the end (skipped and never sent
    /// again).
    pub batches_lost: u64,
    /// Batches a learner was still waiting for when chaos killed it: they went with it (its
    /// next process resumes from its checkpoint, and its actors step afresh for it).
    pub gaps_at_learner_kills: u64,
    /// Copies that arrived twice and were dropped (never counted twice).
    pub duplicates_dropped: u64,
    /// Time from a kill to the supervisor's restart, ms: median, 99th percentile, longest.
    pub restart_ms_p50: u64,
    pub restart_ms_p99: u64,
    pub max_restart_ms: u64,
    /// Restarts that did not happen within 30 s.
    pub restarts_missing: u64,
    /// Each teacher's budget at the end (with `--until-done`).
    pub teachers: Vec<TeacherBudget>,
}

/// A teacher's counters at the end of the run, against its budget.
#[derive(Debug, Serialize)]
pub struct TeacherBudget {
    pub teacher: String,
    pub finished: bool,
    pub env_steps: u64,
    pub total_timesteps: u64,
    pub updates: u64,
    /// `(total_timesteps - td3.learning_starts) * td3.updates_per_step`: what a learner that
    /// always resumes with its replay (`train.save_replay`) does; without the replay each
    /// restart adds a warm-up without updates.
    pub updates_expected: u64,
}

impl std::fmt::Display for Account {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "faults injected {}, batches produced {}, ingested {}, lost {}, duplicates {}, max restart ms {}",
            self.faults_injected,
            self.batches_produced,
            self.batches_ingested,
            self.batches_lost,
            self.duplicates_dropped,
            self.max_restart_ms
        )?;
        write!(
            f,
            "({} actor kills, {} learner kills, {} learner pauses, {} distiller kills, {} planned not injected; \
             restart ms p50 {} p99 {}, restarts missing {}; gaps at learner kills {})",
            self.actor_kills,
            self.learner_kills,
            self.learner_pauses,
            self.distiller_kills,
            self.planned_not_injected,
            self.restart_ms_p50,
            self.restart_ms_p99,
            self.restarts_missing,
            self.gaps_at_learner_kills
        )?;
        for t in &self.teachers {
            write!(
                f,
                "\nteacher {}: {}, env steps {}/{}, updates {}/{}",
                t.teacher,
                if t.finished { "finished" } else { "NOT finished" },
                t.env_steps,
                t.total_timesteps,
                t.updates,
                t.updates_expected
            )?;
        }
        Ok(())
    }
}

/// One kind of fault.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Fault {
    KillActor,
    KillLearner,
    PauseLearner,
    KillDistiller,
}

impl Fault {
    /// The random mix: half the faults kill an actor, a quarter kill a learner, a quarter pause
    /// one.
    fn draw(rng: &mut rand_pcg::Pcg64Mcg) -> Self {
        let roll: f64 = rng.random();
        if roll < 0.5 {
            Fault::KillActor
        } else if roll < 0.75 {
            Fault::KillLearner
        } else {
            Fault::PauseLearner
        }
    }

    /// Whether it hits the process called `name`.
    fn hits(self, name: &str) -> bool {
        match self {
            Fault::KillActor => name.starts_with("actor-"),
            Fault::KillLearner | Fault::PauseLearner => name.starts_with("learner-"),
            Fault::KillDistiller => name == "distiller",
        }
    }
}

/// The planned faults still to inject, or none (the random mix).
/// The TD3 updates a learner of `config` does over its budget: `td3.updates_per_step` for
/// every env step after the warm-up (`td3.learning_starts`).
fn update_budget(config: &Config) -> u64 {
    config.train.total_timesteps.saturating_sub(config.td3.learning_starts) * config.td3.updates_per_step
}

fn plan_of(plan: &FaultPlan) -> Option<BTreeMap<Fault, u64>> {
    let kinds = [
        (Fault::KillActor, plan.actor_kills),
        (Fault::KillLearner, plan.learner_kills),
        (Fault::PauseLearner, plan.learner_pauses),
        (Fault::KillDistiller, plan.distiller_kills),
    ];
    kinds.iter().any(|(_, n)| n.is_some()).then(|| kinds.iter().map(|&(f, n)| (f, n.unwrap_or(0))).collect())
}

/// Whether `pid` runs geonav for this run (an argument is the run's name, or a path ending in
/// it): pids in `processes.json` may be stale, and a reused pid must never be signalled.
fn belongs_to(pid: u32, run: &str) -> bool {
    std::fs::read(format!("/proc/{pid}/cmdline")).is_ok_and(|c| {
        c.split(|b| *b == 0).filter_map(|arg| std::str::from_utf8(arg).ok()).any(|arg| arg == run || Path::new(arg).ends_with(run))
    })
}

fn send(pid: u32, signal: libc::c_int) -> bool {
    // SAFETY: kill(2) on a pid checked by `belongs_to` just before.
    unsafe { libc::kill(pid as libc::pid_t, signal) == 0 }
}

/// A chaos session against one run directory.
struct Chaos {
    run_dir: PathBuf,
    run: String,
    rng: rand_pcg::Pcg64Mcg,
    stop: std::sync::Arc<AtomicBool>,
    plan: Option<BTreeMap<Fault, u64>>,
    /// When each (process, pid) was first seen running.
    first_seen: HashMap<(String, u32), Instant>,
    healthy_after: Duration,
    distiller_every: Duration,
    last_distiller_kill: Option<Instant>,
    restart_ms: Vec<u64>,
    /// Where the learners' `status.json` files that pace the plan are.
    progress_dir: PathBuf,
    /// Teacher-stage faults of the plan at the start.
    teacher_faults_planned: u64,
    /// The TD3 updates each learner does over its budget (what paces the plan).
    update_budget: u64,
    /// The counters of killed learner processes, as last written.
    retired: LearnerStatus,
    account: Account,
}

impl Chaos {
    /// The next fault and its target (name, pid), if any process may be hit now.
    fn next_fault(&mut self) -> Option<(Fault, String, u32)> {
        let procs = PidsFile::read(&self.run_dir);
        let now = Instant::now();
        for (name, pid) in &procs {
            self.first_seen.entry((name.clone(), *pid)).or_insert(now);
        }
        let healthy: Vec<(&String, u32)> = procs
            .iter()
            .filter(|(name, pid)| now.duration_since(self.first_seen[&((*name).clone(), **pid)]) >= self.healthy_after)
            .map(|(n, p)| (n, *p))
            .collect();
        let distiller_rested = self.last_distiller_kill.is_none_or(|t| t.elapsed() >= self.distiller_every);
        let teacher_stage_due = self.teacher_stage_due();
        let possible = |f: Fault| {
            healthy.iter().any(|(n, _)| f.hits(n)) && if f == Fault::KillDistiller { distiller_rested } else { teacher_stage_due }
        };
        let fault = match &self.plan {
            None => Some(Fault::draw(&mut self.rng)).filter(|f| possible(*f))?,
            Some(plan) => {
                let open: Vec<(Fault, u64)> = plan.iter().filter(|(f, n)| **n > 0 && possible(**f)).map(|(f, n)| (*f, *n)).collect();
                let mut roll = self.rng.random_range(0..open.iter().map(|(_, n)| n).sum::<u64>().max(1));
                open.iter()
                    .find(|(_, n)| {
                        let hit = roll < *n;
                        roll = roll.saturating_sub(*n);
                        hit
                    })?
                    .0
            }
        };
        let targets: Vec<&(&String, u32)> = healthy.iter().filter(|(n, _)| fault.hits(n)).collect();
        let (name, pid) = targets[self.rng.random_range(0..targets.len())];
        belongs_to(*pid, &self.run).then(|| (fault, (*name).clone(), *pid))
    }

    /// Whether a teacher-stage fault of the plan is due: the share of them injected is not
    /// ahead of the learners' mean share of their budget done (always, without a plan or
    /// without learner status).
    fn teacher_stage_due(&self) -> bool {
        let Some(plan) = &self.plan else { return true };
        if self.teacher_faults_planned == 0 {
            return true;
        }
        let left: u64 = plan.iter().filter(|(f, _)| **f != Fault::KillDistiller).map(|(_, n)| n).sum();
        let injected = (self.teacher_faults_planned - left) as f64;
        let statuses: Vec<LearnerStatus> = std::fs::read_dir(&self.progress_dir)
            .map(|d| d.flatten().filter_map(|e| LearnerStatus::read(&e.path())).collect())
            .unwrap_or_default();
        if statuses.is_empty() {
            return true;
        }
        let done =
            statuses.iter().map(|s| (s.updates as f64 / self.update_budget.max(1) as f64).min(1.0)).sum::<f64>() / statuses.len() as f64;
        injected < done * self.teacher_faults_planned as f64
    }

    fn plan_spent(&self) -> bool {
        self.plan.as_ref().is_some_and(|p| p.values().all(|n| *n == 0))
    }

    /// Injects `fault` into `name`; false when the signal could not be sent.
    fn inject(&mut self, fault: Fault, name: &str, pid: u32) -> bool {
        let injected = match fault {
            Fault::PauseLearner => {
                let pause = Duration::from_millis(self.rng.random_range(1000..=10_000));
                self.pause(name, pid, pause)
            }
            Fault::KillActor | Fault::KillLearner | Fault::KillDistiller => self.kill_and_await_restart(name, pid, fault),
        };
        if injected {
            let a = &mut self.account;
            a.faults_injected += 1;
            *match fault {
                Fault::KillActor => &mut a.actor_kills,
                Fault::KillLearner => &mut a.learner_kills,
                Fault::PauseLearner => &mut a.learner_pauses,
                Fault::KillDistiller => &mut a.distiller_kills,
            } += 1;
            if let Some(n) = self.plan.as_mut().and_then(|p| p.get_mut(&fault)) {
                *n -= 1;
            }
        }
        injected
    }

    /// kill -9 of `name` and the wait (up to 30 s) for the supervisor to restart it under a
    /// new pid; false when the signal could not be sent.
    fn kill_and_await_restart(&mut self, name: &str, pid: u32, fault: Fault) -> bool {
        let status_dir = name.strip_prefix("learner-").map(|teacher| self.run_dir.join(teacher));
        let last_status = status_dir.as_deref().and_then(LearnerStatus::read);
        if !send(pid, libc::SIGKILL) {
            return false;
        }
        tracing::info!(process = %name, pid, "kill -9");
        if fault == Fault::KillDistiller {
            self.last_distiller_kill = Some(Instant::now());
        }
        if let Some(s) = last_status {
            self.retired.batches += s.batches;
            self.retired.duplicates += s.duplicates;
            self.account.gaps_at_learner_kills += s.gaps;
        }
        let t = Instant::now();
        loop {
            let now = PidsFile::read(&self.run_dir);
            if now.get(name).is_some_and(|p| *p != pid) {
                self.restart_ms.push(t.elapsed().as_millis() as u64);
                return true;
            }
            if now.is_empty() || self.run_over() {
                return true;
            }
            if t.elapsed() > Duration::from_secs(30) {
                self.account.restarts_missing += 1;
                tracing::warn!(process = %name, "not restarted within 30 s");
                return true;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// SIGSTOP of `name` for `pause` (shorter if stopped), then SIGCONT; false when the signal
    /// could not be sent.
    fn pause(&mut self, name: &str, pid: u32, pause: Duration) -> bool {
        if !send(pid, libc::SIGSTOP) {
            return false;
        }
        tracing::info!(process = %name, pid, pause_ms = pause.as_millis() as u64, "SIGSTOP");
        self.sleep(pause);
        send(pid, libc::SIGCONT);
        true
    }

    fn sleep(&self, span: Duration) {
        let t = Instant::now();
        while t.elapsed() < span && !self.stopped() {
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// The run has written its summary: every stage on this host is over.
    fn run_over(&self) -> bool {
        self.run_dir.join("run_summary.json").exists()
    }

    /// The account: the learners' counters and, once the run is over, each teacher's budget.
    fn finish(mut self, config: &Config) -> anyhow::Result<Account> {
        let mut a = std::mem::take(&mut self.account);
        a.batches_ingested = self.retired.batches;
        a.duplicates_dropped = self.retired.duplicates;
        let over = self.run_over();
        for entry in std::fs::read_dir(&self.run_dir)?.flatten() {
            let Some(s) = LearnerStatus::read(&entry.path()) else { continue };
            a.batches_ingested += s.batches;
            a.batches_lost += s.gaps;
            a.duplicates_dropped += s.duplicates;
            if over && let Ok(bytes) = std::fs::read(entry.path().join("summary.json")) {
                let l: LearnerSummary =
                    serde_json::from_slice(&bytes).with_context(|| format!("reading {}", entry.path().join("summary.json").display()))?;
                let t = &config.td3;
                a.teachers.push(TeacherBudget {
                    teacher: entry.file_name().to_string_lossy().into_owned(),
                    finished: l.finished,
                    env_steps: l.env_steps,
                    total_timesteps: s.total_timesteps,
                    updates: l.updates,
                    updates_expected: s.total_timesteps.saturating_sub(t.learning_starts) * t.updates_per_step,
                });
            }
        }
        a.teachers.sort_by(|x, y| x.teacher.cmp(&y.teacher));
        a.batches_produced = a.batches_ingested + a.batches_lost;
        a.planned_not_injected = self.plan.as_ref().map_or(0, |p| p.values().sum());
        self.restart_ms.sort_unstable();
        a.restart_ms_p50 = nearest_rank(&self.restart_ms, 0.50);
        a.restart_ms_p99 = nearest_rank(&self.restart_ms, 0.99);
        a.max_restart_ms = self.restart_ms.last().copied().unwrap_or(0);
        Ok(a)
    }
}

/// The `q` quantile of sorted `xs` by the nearest-rank method (0 for none).
fn nearest_rank(xs: &[u64], q: f64) -> u64 {
    if xs.is_empty() {
        return 0;
    }
    let rank = (q * xs.len() as f64).ceil() as usize;
    xs[rank.clamp(1, xs.len()) - 1]
}

/// `geonav chaos`: faults against a running run, then the account.
pub fn run(args: ChaosOptions) -> anyhow::Result<()> {
    let run_dir = args.run.canonicalize().with_context(|| format!("--run {}", args.run.display()))?;
    anyhow::ensure!(
        run_dir.join("processes.json").exists(),
        "{}: no processes.json (is `geonav run` or `geonav up` running there?)",
        run_dir.display()
    );
    for (flag, v) in [("--minutes", args.minutes), ("--every-s", args.every_s), ("--distiller-every-s", args.distiller_every_s)] {
        anyhow::ensure!(v > 0.0 && v.is_finite(), "{flag} must be positive, got {v}");
    }
    let config_path = run_dir.join("config.toml");
    let config = Config::load(Some(&config_path), &[]).with_context(|| format!("reading {}", config_path.display()))?;
    let run = run_dir.file_name().and_then(|n| n.to_str()).context("the run directory has no name")?.to_string();
    let plan = plan_of(&args.plan);
    let teacher_faults_planned = plan.as_ref().map_or(0, |p| p.iter().filter(|(f, _)| **f != Fault::KillDistiller).map(|(_, n)| n).sum());
    let progress_dir = match &args.progress_from {
        Some(d) => d.canonicalize().with_context(|| format!("--progress-from {}", d.display()))?,
        None => run_dir.clone(),
    };
    let mut chaos = Chaos {
        run_dir,
        run,
        progress_dir,
        teacher_faults_planned,
        update_budget: update_budget(&config),
        rng: rand_pcg::Pcg64Mcg::seed_from_u64(args.seed),
        stop: stop_flag()?,
        plan,
        first_seen: HashMap::new(),
        healthy_after: Duration::from_millis(config.system.healthy_after_ms + 500),
        distiller_every: Duration::from_secs_f64(args.distiller_every_s),
        last_distiller_kill: None,
        restart_ms: Vec::new(),
        retired: LearnerStatus::default(),
        account: Account::default(),
    };
    let deadline = Instant::now() + Duration::from_secs_f64(args.minutes * 60.0);
    while !chaos.stopped() && !chaos.run_over() && (args.until_done || Instant::now() < deadline) {
        if !args.until_done && (PidsFile::read(&chaos.run_dir).is_empty() || chaos.plan_spent()) {
            tracing::info!("no process left or nothing left to inject");
            break;
        }
        match chaos.next_fault() {
            Some((fault, name, pid)) if !chaos.plan_spent() && chaos.inject(fault, &name, pid) => {
                let gap = args.every_s * chaos.rng.random_range(0.5..1.5);
                chaos.sleep(Duration::from_secs_f64(gap));
            }
            _ => chaos.sleep(Duration::from_millis(100)),
        }
    }
    let account = chaos.finish(&config)?;
    if args.json {
        println!("{}", serde_json::to_string(&account)?);
    } else {
        println!("{account}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_quantiles() {
        let xs: Vec<u64> = (1..=100).collect();
        assert_eq!((nearest_rank(&xs, 0.5), nearest_rank(&xs, 0.99), nearest_rank(&xs, 1.0)), (50, 99, 100));
        assert_eq!((nearest_rank(&[7], 0.99), nearest_rank(&[], 0.5)), (7, 0));
    }

    #[test]
    fn the_update_budget_is_every_step_after_the_warm_up() {
        let mut config = Config::default();
        (config.train.total_timesteps, config.td3.learning_starts, config.td3.updates_per_step) = (40_000, 10_000, 1);
        assert_eq!(update_budget(&config), 30_000);
        config.td3.updates_per_step = 2;
        assert_eq!(update_budget(&config), 60_000);
    }

    #[test]
    fn a_plan_names_only_its_kinds() {
        let plan = plan_of(&FaultPlan { actor_kills: Some(3), distiller_kills: Some(1), ..FaultPlan::default() }).unwrap();
        assert_eq!(plan.values().copied().collect::<Vec<_>>(), vec![3, 0, 0, 1]);
        assert!(plan_of(&FaultPlan::default()).is_none());
    }

    #[test]
    fn a_process_belongs_to_a_run_named_in_its_arguments() {
        let me = std::process::id();
        let argv: Vec<String> = std::env::args().collect();
        let own = Path::new(&argv[0]).file_name().unwrap().to_str().unwrap().to_string();
        assert!(belongs_to(me, &own));
        assert!(!belongs_to(me, "no-such-run-name-anywhere"));
    }
}
