//! `geonav chaos --run results/<run>`: a seeded random mix of faults against a running run
//! (`geonav run` or this host's `geonav up`), then one account line. The faults: kill -9 an
//! actor, kill -9 a learner, pause a learner (SIGSTOP, 1-10 s, then SIGCONT). After a kill it
//! waits for the supervisor to start the process again (a new pid in `processes.json`) and
//! records how long that took. Only processes whose command line names the run are touched; a
//! paused process is always resumed, also on Ctrl-C.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;
use geonav_learner::status::LearnerStatus;
use rand::{RngExt, SeedableRng};
use serde::Serialize;

use crate::cli::ChaosArgs;
use crate::signals::stop_flag;

/// What a chaos session did and what the learners counted meanwhile.
#[derive(Debug, Default, Serialize)]
pub struct Account {
    pub faults_injected: u64,
    pub actor_kills: u64,
    pub learner_kills: u64,
    pub learner_pauses: u64,
    /// Batches the learners know were sent: ingested + lost.
    pub batches_produced: u64,
    pub batches_ingested: u64,
    /// Batches missing at the learners (skipped and never sent again).
    pub batches_lost: u64,
    /// Copies that arrived twice and were dropped (never counted twice).
    pub duplicates_dropped: u64,
    /// Longest time from a kill to the supervisor's restart, ms.
    pub max_restart_ms: u64,
    /// Restarts that did not happen within 30 s.
    pub restarts_missing: u64,
}

impl std::fmt::Display for Account {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "faults injected {}, batches produced {}, ingested {}, lost {}, duplicates {}, max restart ms {}",
            self.faults_injected,
            self.batches_produced,
            self.batches_ingested,
            self.batches_lost,
            self.duplicates_dropped,
            self.max_restart_ms
        )
    }
}

/// One kind of fault.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Fault {
    KillActor,
    KillLearner,
    PauseLearner,
}

impl Fault {
    /// Half the faults kill an actor, a quarter kill a learner, a quarter pause one.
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

    /// The prefix of the process names it picks from.
    fn target(self) -> &'static str {
        if self == Fault::KillActor { "actor-" } else { "learner-" }
    }
}

fn processes(run_dir: &Path) -> BTreeMap<String, u32> {
    std::fs::read(run_dir.join("processes.json")).ok().and_then(|b| serde_json::from_slice(&b).ok()).unwrap_or_default()
}

/// Whether `pid` runs geonav for this run (its command line names the run): pids in
/// `processes.json` may be stale, and a reused pid must never be signalled.
fn belongs_to(pid: u32, run: &str) -> bool {
    std::fs::read(format!("/proc/{pid}/cmdline")).is_ok_and(|c| c.split(|b| *b == 0).any(|arg| arg == run.as_bytes()))
}

fn send(pid: u32, signal: libc::c_int) -> bool {
    // SAFETY: kill(2) on a pid checked by `belongs_to` just before.
    unsafe { libc::kill(pid as libc::pid_t, signal) == 0 }
}

pub fn run(args: ChaosArgs) -> anyhow::Result<()> {
    let run_dir = args.run.canonicalize().with_context(|| format!("--run {}", args.run.display()))?;
    anyhow::ensure!(
        run_dir.join("processes.json").exists(),
        "{}: no processes.json (is `geonav run` or `geonav up` running there?)",
        run_dir.display()
    );
    anyhow::ensure!(args.minutes > 0.0 && args.minutes.is_finite(), "--minutes must be positive, got {}", args.minutes);
    anyhow::ensure!(args.every_s > 0.0 && args.every_s.is_finite(), "--every-s must be positive, got {}", args.every_s);
    let run = run_dir.file_name().and_then(|n| n.to_str()).context("the run directory has no name")?.to_string();
    let stop = stop_flag()?;
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(args.seed);
    let deadline = Instant::now() + Duration::from_secs_f64(args.minutes * 60.0);
    let mut account = Account::default();
    while Instant::now() < deadline && !stop.load(Ordering::Relaxed) {
        let procs = processes(&run_dir);
        if procs.is_empty() || run_dir.join("run_summary.json").exists() {
            tracing::info!("no process left: the run is over");
            break;
        }
        let fault = Fault::draw(&mut rng);
        let names: Vec<&String> = procs.keys().filter(|n| n.starts_with(fault.target())).collect();
        if names.is_empty() {
            continue;
        }
        let name = names[rng.random_range(0..names.len())].clone();
        let pid = procs[&name];
        if !belongs_to(pid, &run) {
            std::thread::sleep(Duration::from_millis(100));
            continue;
        }
        let injected = match fault {
            Fault::PauseLearner => pause(&name, pid, Duration::from_millis(rng.random_range(1000..=10_000)), &stop, &mut account),
            Fault::KillActor | Fault::KillLearner => kill_and_await_restart(&run_dir, &name, pid, fault, &mut account),
        };
        if !injected {
            continue;
        }
        account.faults_injected += 1;
        sleep_unless_stopped(Duration::from_secs_f64(args.every_s * rng.random_range(0.5..1.5)), &stop);
    }
    count_batches(&run_dir, &mut account)?;
    if args.json {
        println!("{}", serde_json::to_string(&account)?);
    } else {
        println!("{account}");
        println!(
            "({} actor kills, {} learner kills, {} learner pauses; restarts missing: {}; the learners' counters cover their current processes)",
            account.actor_kills, account.learner_kills, account.learner_pauses, account.restarts_missing
        );
    }
    Ok(())
}

/// kill -9 of `name` and the wait (up to 30 s) for the supervisor to restart it under a new
/// pid; false when the signal could not be sent.
fn kill_and_await_restart(run_dir: &Path, name: &str, pid: u32, fault: Fault, account: &mut Account) -> bool {
    if !send(pid, libc::SIGKILL) {
        return false;
    }
    tracing::info!(process = %name, pid, "kill -9");
    if fault == Fault::KillActor {
        account.actor_kills += 1
    } else {
        account.learner_kills += 1
    }
    let t = Instant::now();
    loop {
        let now = processes(run_dir);
        if now.get(name).is_some_and(|p| *p != pid) {
            account.max_restart_ms = account.max_restart_ms.max(t.elapsed().as_millis() as u64);
            return true;
        }
        if now.is_empty() {
            return true;
        }
        if t.elapsed() > Duration::from_secs(30) {
            account.restarts_missing += 1;
            tracing::warn!(process = %name, "not restarted within 30 s");
            return true;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// SIGSTOP of `name` for `pause` (shorter if stopped), then SIGCONT; false when the signal
/// could not be sent.
fn pause(name: &str, pid: u32, pause: Duration, stop: &AtomicBool, account: &mut Account) -> bool {
    if !send(pid, libc::SIGSTOP) {
        return false;
    }
    tracing::info!(process = %name, pid, pause_ms = pause.as_millis() as u64, "SIGSTOP");
    account.learner_pauses += 1;
    sleep_unless_stopped(pause, stop);
    send(pid, libc::SIGCONT);
    true
}

fn sleep_unless_stopped(span: Duration, stop: &AtomicBool) {
    let t = Instant::now();
    while t.elapsed() < span && !stop.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The learners' batch counters (from their `status.json`) into the account.
fn count_batches(run_dir: &Path, account: &mut Account) -> anyhow::Result<()> {
    for entry in std::fs::read_dir(run_dir)?.flatten() {
        if let Some(s) = LearnerStatus::read(&entry.path()) {
            account.batches_ingested += s.batches;
            account.batches_lost += s.gaps;
            account.duplicates_dropped += s.duplicates;
        }
    }
    account.batches_produced = account.batches_ingested + account.batches_lost;
    Ok(())
}
