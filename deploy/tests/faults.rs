//! Fault injection on one host, with real processes and real signals: actors killed again and
//! again, a learner paused for 30 s, kill -9 during checkpoint writes, corrupt and hostile
//! checkpoints, the distiller killed mid-run. Each test checks the guarantee it names and
//! prints one account line:
//! `faults injected N, batches produced P, ingested I, lost L, duplicates D, max restart ms R`.
//! (Malformed traffic: `transport/tests/hostile.rs`; partitions: `tests/hosts.rs`.)

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Child, Output, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};

mod common;
use common::{geonav, json, last_json_line, log_field, ok, pid_of, restart_ms, smoke_config, try_json, wait_for};
use serde_json::Value;

/// One test at a time: they count the machine's iceoryx2 resources and share its two cores.
static SERIAL: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

fn signal(pid: u64, sig: libc::c_int) {
    // SAFETY: kill(2) on a pid of a process this test started (or its supervisor did).
    assert_eq!(unsafe { libc::kill(pid as libc::pid_t, sig) }, 0, "signal {sig} to {pid}");
}

fn env_steps(run_dir: &Path) -> u64 {
    try_json(&run_dir.join("A/status.json")).and_then(|v| v["env_steps"].as_u64()).unwrap_or(0)
}

/// iceoryx2's shared-memory files and its node and service entries on this machine.
fn iceoryx_resources() -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for dir in ["/dev/shm", "/tmp/iceoryx2/nodes", "/tmp/iceoryx2/services"] {
        for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if dir != "/dev/shm" || name.starts_with("iox2_") {
                out.insert(format!("{dir}/{name}"));
            }
        }
    }
    out
}

/// A one-region smoke run over `transport` with two actors and `total` env steps.
fn spawn_run(results: &Path, name: &str, transport: &str, total: u64, extra: &[&str]) -> Child {
    geonav()
        .args(["run", "--preset", "smoke", "--results", results.to_str().unwrap(), "--name", name, "--transport", transport, "--json"])
        .args([
            "--set",
            "system.regions=[\"A\"]",
            "--set",
            "system.actors_per_region=2",
            "--set",
            &format!("train.total_timesteps={total}"),
        ])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Starts a run (as [`spawn_run`]) and waits until its learner has passed `steps` env steps;
/// returns the run's supervisor and its directory.
fn start_training(results: &Path, name: &str, transport: &str, total: u64, extra: &[&str], steps: u64) -> (Child, PathBuf) {
    let child = spawn_run(results, name, transport, total, extra);
    let run_dir = results.join(name);
    wait_for(Duration::from_secs(120), "training under way", || env_steps(&run_dir) > steps);
    (child, run_dir)
}

/// An env-step budget for a run of `extra` that lasts at least `seconds` on this machine:
/// `base`, or more where the learner trains fast enough to spend `base` sooner (a fault
/// schedule must fit in the run on the fastest machine as on the slowest). A first run of the
/// same setting, stopped with SIGINT as Ctrl-C would, measures the pace over two seconds.
fn budget_lasting(results: &Path, transport: &str, base: u64, extra: &[&str], seconds: f64) -> u64 {
    let (child, run_dir) = start_training(results, "pace", transport, base, extra, 2000);
    let (first, since) = (env_steps(&run_dir), Instant::now());
    std::thread::sleep(Duration::from_secs(2));
    let per_s = env_steps(&run_dir).saturating_sub(first) as f64 / since.elapsed().as_secs_f64();
    signal(u64::from(child.id()), libc::SIGINT);
    // An interrupted run exits with a failure by design; only its pace counts here.
    let _ = child.wait_with_output();
    base.max((per_s * seconds / 1000.0).ceil() as u64 * 1000)
}

#[test]
fn an_actor_killed_again_and_again_is_restarted_quickly_and_nothing_counts_twice() {
    let _serial = serial();
    let dir = common::RunDir::new();
    // Long enough that the last incarnation trains for a while before the budget is spent:
    // five kills take some 20 s.
    let total = budget_lasting(dir.path(), "ipc", 100_000, &[], 45.0);
    let baseline = iceoryx_resources();
    let (child, run_dir) = start_training(dir.path(), "kill-actor", "ipc", total, &[], 2000);
    let mut restart_times = Vec::new();
    let kills = 5;
    for _ in 0..kills {
        let old = pid_of(&run_dir, "actor-A-1").unwrap();
        signal(old, libc::SIGKILL);
        restart_times.push(restart_ms(&run_dir, "actor-A-1", old));
        // Let it join (the learner takes it as a new incarnation) and work before the next
        // kill, and stay past healthy_after_ms.
        let joined = restart_times.len();
        wait_for(Duration::from_secs(60), "the restarted actor to join", || {
            std::fs::read_to_string(run_dir.join("logs/learner-A.log"))
                .is_ok_and(|l| l.matches("a new incarnation of actor 1").count() >= joined)
        });
        std::thread::sleep(Duration::from_millis(2500));
    }
    let out = ok(child.wait_with_output().unwrap());
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    let restarts: Vec<(String, u64)> = serde_json::from_value(summary["restarts"].clone()).unwrap();
    assert!(restarts.contains(&("actor-A-1".into(), kills)) && restarts.contains(&("learner-A".into(), 0)), "{restarts:?}");
    let s = json(&run_dir.join("A/summary.json"));
    assert_eq!((s["finished"].as_bool(), s["env_steps"].as_u64(), s["duplicates"].as_u64()), (Some(true), Some(total), Some(0)), "{s}");
    // The last incarnation got the current weights and was stopped by the learner.
    let a = last_json_line(&run_dir.join("logs/actor-A-1.log"));
    assert!(a["policies_received"].as_u64().unwrap() >= 1 && a["stopped_by_learner"] == true, "{a}");
    let log = std::fs::read_to_string(run_dir.join("logs/learner-A.log")).unwrap();
    assert_eq!(log.matches("a new incarnation of actor 1").count() as u64, kills, "{log}");
    // Each life flies tasks of its own: only the first is seeded by train.seed, every restart
    // is `--restarted` and starts on another task (not its predecessors' first task again).
    let lives: Vec<(bool, String)> = std::fs::read_to_string(run_dir.join("logs/actor-A-1.log"))
        .unwrap()
        .lines()
        .filter(|l| l.contains("actor up"))
        .map(|l| (l.contains("restarted=true"), log_field(l, "first_task")))
        .collect();
    assert_eq!(lives.len() as u64, kills + 1, "{lives:?}");
    assert!(!lives[0].0 && lives[1..].iter().all(|(restarted, _)| *restarted), "{lives:?}");
    let first_tasks: std::collections::BTreeSet<&String> = lives.iter().map(|(_, t)| t).collect();
    assert_eq!(first_tasks.len(), lives.len(), "a life flew its predecessor's first task again: {lives:?}");
    // Every shared-memory resource of the run is gone again.
    assert_eq!(iceoryx_resources(), baseline, "iceoryx2 resources left behind");
    let (ingested, lost) = (s["batches"].as_u64().unwrap(), s["gaps"].as_u64().unwrap());
    println!(
        "faults injected {kills}, batches produced {}, ingested {ingested}, lost {lost}, duplicates {}, max restart ms {}",
        ingested + lost,
        s["duplicates"],
        restart_times.iter().max().unwrap()
    );
}

#[test]
fn a_learner_paused_for_30_s_holds_its_actors_and_nothing_is_dropped() {
    let _serial = serial();
    for transport in ["ipc", "zenoh"] {
        let dir = common::RunDir::new();
        let total = 8000;
        let (child, run_dir) = start_training(dir.path(), "pause", transport, total, &[], 2000);
        let learner = pid_of(&run_dir, "learner-A").unwrap();
        signal(learner, libc::SIGSTOP);
        std::thread::sleep(Duration::from_secs(30));
        signal(learner, libc::SIGCONT);
        let out = ok(child.wait_with_output().unwrap());
        let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
        let restarts: Vec<(String, u64)> = serde_json::from_value(summary["restarts"].clone()).unwrap();
        assert!(restarts.iter().all(|(_, n)| *n == 0), "nothing crashed: {restarts:?}");
        let s = json(&run_dir.join("A/summary.json"));
        assert_eq!(
            (s["env_steps"].as_u64(), s["gaps"].as_u64(), s["rejected"].as_u64()),
            (Some(total), Some(0), Some(0)),
            "{transport}: {s}"
        );
        // Shared memory never sends a batch twice. Over zenoh an actor sends its unacknowledged
        // batches again after 2 s without progress (it cannot tell a paused learner from a
        // broken link); the learner drops the copies it already has (`duplicates`), and counts
        // each batch once (checked below).
        if transport == "ipc" {
            assert_eq!(s["duplicates"].as_u64(), Some(0), "{s}");
        }
        // Flow control held the actors: together they stepped exactly what was granted, and
        // sent every batch.
        let mut stepped = 0;
        let mut produced = 0;
        for i in 0..2 {
            let a = last_json_line(&run_dir.join(format!("logs/actor-A-{i}.log")));
            assert_eq!((a["send_failures"].as_u64(), a["unreceived_batches"].as_u64()), (Some(0), Some(0)), "{transport} actor {i}: {a}");
            stepped += a["env_steps"].as_u64().unwrap();
            produced += a["batches"].as_u64().unwrap();
        }
        assert_eq!(stepped, total, "{transport}");
        assert_eq!(s["batches"].as_u64(), Some(produced), "{transport}: every batch sent was taken in exactly once: {s}");
        // The samples-per-insert ratio is back in its band: one update per env step after the
        // smoke preset's 500-step warm-up, as without the pause.
        assert_eq!(s["updates"].as_u64(), Some(total - 500), "{transport}: {s}");
        println!(
            "{transport}: faults injected 1, batches produced {produced}, ingested {}, lost {}, duplicates 0, max restart ms 0 (copies sent again and dropped: {})",
            s["batches"], s["gaps"], s["duplicates"]
        );
    }
}

#[test]
fn a_stopped_actor_never_stalls_its_learner() {
    let _serial = serial();
    for transport in ["ipc", "zenoh"] {
        let dir = common::RunDir::new();
        // Long enough that actor 1 is stopped while the budget is still being spent: the smoke
        // preset's learner can spend 8000 env steps within a second of the 1000th.
        let total = budget_lasting(dir.path(), transport, 8000, &[], 20.0);
        let (child, run_dir) = start_training(dir.path(), "stop-actor", transport, total, &[], 1000);
        let actor = pid_of(&run_dir, "actor-A-1").unwrap();
        signal(actor, libc::SIGSTOP);
        let at_stop = env_steps(&run_dir);
        // The other actor carries on alone. The learner keeps sending weights and credits to a
        // process that reads nothing: if a send waited for the stopped actor's full queue (up
        // to `send_timeout_ms` each time), the budget would take many minutes.
        let done = |d: &Path| try_json(&d.join("A/status.json")).is_some_and(|s| s["done"] == true);
        wait_for(Duration::from_secs(180), &format!("the learner spending its budget ({transport}) with actor 1 stopped"), || {
            done(&run_dir)
        });
        signal(actor, libc::SIGCONT);
        let out = ok(child.wait_with_output().unwrap());
        let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
        let restarts: Vec<(String, u64)> = serde_json::from_value(summary["restarts"].clone()).unwrap();
        assert!(restarts.iter().all(|(_, n)| *n == 0), "nothing crashed: {restarts:?}");
        let s = json(&run_dir.join("A/summary.json"));
        assert_eq!(
            (s["finished"].as_bool(), s["gaps"].as_u64(), s["rejected"].as_u64()),
            (Some(true), Some(0), Some(0)),
            "{transport}: {s}"
        );
        let a0 = last_json_line(&run_dir.join("logs/actor-A-0.log"));
        println!(
            "{transport}: faults injected 1, batches produced {}, ingested {}, lost {}, duplicates 0, max restart ms 0 (env steps {at_stop} when actor 1 was stopped, {} at the end; the learner's send failures {})",
            s["batches"].as_u64().unwrap() + s["gaps"].as_u64().unwrap(),
            s["batches"],
            s["gaps"],
            s["env_steps"],
            s["send_failures"]
        );
        assert!(a0["env_steps"].as_u64().unwrap() > at_stop / 2, "actor 0 did the work: {a0}");
    }
}

/// The smoke preset as a config file (the tests run in `deploy/`).
/// The newest checkpoint in `dir` that was written whole (its name; temp files and replays
/// are not checkpoints).
fn newest_complete_checkpoint(dir: &Path) -> Option<String> {
    let names = std::fs::read_dir(dir).ok()?.flatten().map(|e| e.file_name().to_string_lossy().into_owned());
    names.filter(|n| n.starts_with("step-") && n.ends_with(".safetensors") && !n.contains(".replay.") && !n.contains(".tmp.")).max()
}

/// The pids of the writers of the unfinished checkpoint writes in `dir` (`step-N.tmp.PID`,
/// `step-N.replay.tmp.PID`).
fn unfinished_writers(dir: &Path) -> BTreeSet<u32> {
    let names = std::fs::read_dir(dir).into_iter().flatten().flatten().map(|e| e.file_name().to_string_lossy().into_owned());
    names.filter_map(|n| geonav_common::atomic_file::writer_pid(&n)).collect()
}

/// After kill `k` of `pid`, which wrote a checkpoint before it died: what earlier killed
/// processes left half-written is gone (each save removes it), so only `pid`'s own can remain.
fn assert_only_the_last_write_is_left(dir: &Path, pid: u32, k: u32) {
    let left = unfinished_writers(dir);
    assert!(left.iter().all(|&p| p == pid), "kill {k}: unfinished writes of earlier processes left in {}: {left:?}", dir.display());
}

/// What a child writes into a pipe, read by a thread as it comes.
struct Captured {
    bytes: std::sync::Arc<Mutex<Vec<u8>>>,
    reader: std::thread::JoinHandle<()>,
}

impl Captured {
    fn start(mut pipe: impl std::io::Read + Send + 'static) -> Self {
        let bytes = std::sync::Arc::new(Mutex::new(Vec::new()));
        let sink = bytes.clone();
        let reader = std::thread::spawn(move || {
            let mut chunk = [0u8; 4096];
            while let Ok(n @ 1..) = pipe.read(&mut chunk) {
                sink.lock().unwrap().extend_from_slice(&chunk[..n]);
            }
        });
        Self { bytes, reader }
    }

    fn contains(&self, text: &str) -> bool {
        String::from_utf8_lossy(&self.bytes.lock().unwrap()).contains(text)
    }

    /// Everything, once the child has closed the pipe (exited).
    fn finish(self) -> String {
        self.reader.join().unwrap();
        String::from_utf8_lossy(&self.bytes.lock().unwrap()).into_owned()
    }
}

fn eval_newest(out: &Path) -> Output {
    geonav()
        .args([
            "--config",
            smoke_config().to_str().unwrap(),
            "eval",
            "--policy",
            out.to_str().unwrap(),
            "--suite",
            "A",
            "--tasks",
            "5",
            "--json",
        ])
        .output()
        .unwrap()
}

#[test]
fn a_stray_sigterm_to_one_learner_or_actor_is_not_its_end() {
    let _serial = serial();
    let dir = common::RunDir::new();
    let total = 60_000; // at about 3000 env steps/s (smoke), longer than both faults and their restarts
    let (child, run_dir) = start_training(dir.path(), "stray-sigterm", "ipc", total, &["--set", "train.checkpoint_every=2000"], 2000);
    // SIGTERM to the learner alone: it stops cleanly at a checkpoint and exits "interrupted",
    // and its supervisor starts it again (before, it counted as finished and the run went on
    // with an unfinished teacher).
    for process in ["learner-A", "actor-A-0"] {
        let old = pid_of(&run_dir, process).unwrap();
        signal(old, libc::SIGTERM);
        restart_ms(&run_dir, process, old);
        std::thread::sleep(Duration::from_millis(2500));
    }
    let out = ok(child.wait_with_output().unwrap());
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["ending"], "Finished", "{summary}");
    let restarts: Vec<(String, u64)> = serde_json::from_value(summary["restarts"].clone()).unwrap();
    assert!(restarts.contains(&("learner-A".into(), 1)) && restarts.contains(&("actor-A-0".into(), 1)), "{restarts:?}");
    let s = json(&run_dir.join("A/summary.json"));
    assert_eq!((s["finished"].as_bool(), s["env_steps"].as_u64(), s["gaps"].as_u64()), (Some(true), Some(total), Some(0)), "{s}");
    let log = std::fs::read_to_string(run_dir.join("logs/learner-A.log")).unwrap();
    assert!(log.contains("interrupted: the learner was stopped by a signal") && log.contains("resuming"), "{log}");
    println!(
        "faults injected 2, batches produced -, ingested {}, lost {}, duplicates {}, max restart ms -",
        s["batches"], s["gaps"], s["duplicates"]
    );
}

#[test]
fn kill_9_during_checkpoint_writes_always_leaves_a_loadable_checkpoint() {
    let _serial = serial();
    let dir = common::RunDir::new();
    let out = dir.path().join("train");
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
    let train = |resume: bool| {
        let mut c = geonav();
        c.args(["--config", smoke_config().to_str().unwrap(), "--set", "train.checkpoint_every=100", "--set", "train.keep_checkpoints=3"]);
        c.args(["--set", "train.save_replay=true"]);
        c.args(["train", "--region", "A", "--steps", "1000000", "--eval-tasks", "0", "--json", "--out", out.to_str().unwrap()]);
        if resume {
            c.arg("--resume");
        }
        c.stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap()
    };
    // GEONAV_CHECKPOINT_KILLS=200 for the long version (docs/system.md).
    let kills: u32 = std::env::var("GEONAV_CHECKPOINT_KILLS").ok().and_then(|v| v.parse().ok()).unwrap_or(30);
    for k in 0..kills {
        let newest_before = newest_complete_checkpoint(&out.join("checkpoints"));
        let mut child = train(k > 0);
        let err = Captured::start(child.stderr.take().unwrap());
        // Kill at a random moment once the process trains (the first checkpoint exists, or it
        // has said which one it resumed from; on a loaded machine start-up alone can outlast
        // the delay): checkpoints are written every 100 steps, so many kills land inside a write.
        wait_for(Duration::from_secs(60), "a checkpoint, or a resume", || match &newest_before {
            None => std::fs::read_dir(out.join("checkpoints")).is_ok_and(|d| d.count() > 0),
            Some(_) => err.contains("resuming"),
        });
        std::thread::sleep(Duration::from_millis(rng.random_range(50..1500)));
        signal(child.id() as u64, libc::SIGKILL);
        child.wait().unwrap();
        let err = err.finish();
        if newest_complete_checkpoint(&out.join("checkpoints")) > newest_before {
            assert_only_the_last_write_is_left(&out.join("checkpoints"), child.id(), k);
        }
        if let Some(newest) = newest_before {
            let resumed = err.lines().find(|l| l.contains("resuming")).unwrap_or_else(|| panic!("kill {k}: no resume logged:\n{err}"));
            assert!(resumed.contains(&newest), "kill {k}: not resumed from the newest complete checkpoint {newest}: {resumed}");
        }
        let e = eval_newest(&out);
        assert!(e.status.success(), "after kill {k} no checkpoint loads: {}", String::from_utf8_lossy(&e.stderr));
    }
    // A corrupt newest checkpoint and a hostile one (a header length of 2^64-1) are refused by
    // name, and the previous one is used.
    let ckpts = out.join("checkpoints");
    let newest = ckpts.join(newest_complete_checkpoint(&ckpts).expect("checkpoints were written"));
    let bytes = std::fs::read(&newest).unwrap();
    std::fs::write(&newest, &bytes[..bytes.len() / 2]).unwrap();
    let mut hostile = u64::MAX.to_le_bytes().to_vec();
    hostile.extend_from_slice(b"{\"__metadata__\":{}}");
    std::fs::write(ckpts.join("step-999999999999.safetensors"), hostile).unwrap();
    let e = eval_newest(&out);
    let stderr = String::from_utf8_lossy(&e.stderr);
    assert!(e.status.success(), "the previous checkpoint is used: {stderr}");
    assert!(
        stderr.contains("step-999999999999") && stderr.contains(newest.file_name().unwrap().to_str().unwrap()),
        "both refusals are named: {stderr}"
    );
    // Training resumes from it, too.
    let mut child = train(true);
    let hostile_name = std::ffi::OsString::from("step-999999999999.safetensors");
    wait_for(Duration::from_secs(60), "training to resume and write newer checkpoints", || {
        // A kill inside a write can leave a temp file (`step-N.tmp.PID`), which sorts after
        // `step-N.safetensors`: only complete checkpoints count.
        std::fs::read_dir(&ckpts).unwrap().flatten().any(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            e.file_name().as_os_str() > newest.file_name().unwrap()
                && e.file_name() != hostile_name
                && name.ends_with(".safetensors")
                && !name.contains(".replay.")
        })
    });
    signal(child.id() as u64, libc::SIGKILL);
    let mut err = String::new();
    use std::io::Read;
    child.wait().unwrap();
    child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert!(err.contains("resum"), "{err}");
    println!(
        "faults injected {}, batches produced 0, ingested 0, lost 0, duplicates 0, max restart ms 0 (unloadable checkpoints: 0)",
        kills + 2
    );
}

#[test]
fn kill_9_of_the_distiller_at_random_moments_always_resumes_from_its_newest_complete_checkpoint() {
    let _serial = serial();
    let dir = common::RunDir::new();
    let config = smoke_config();
    common::train_smoke_teachers(dir.path(), &["A", "B"]);
    let student = dir.path().join("student");
    let ckpts = student.join("checkpoints");
    let distill = |resume: bool| {
        let mut c = geonav();
        c.args(["--config", config.to_str().unwrap()]);
        c.args(["--set", "distill.max_rounds=100000", "--set", "distill.patience=100000", "--set", "distill.updates_per_round=200"]);
        c.args(["distill", "--regions", "A,B", "--json", "--teachers"]).arg(dir.path());
        if resume {
            c.arg("--resume");
        }
        c.stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap()
    };
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(11);
    // GEONAV_CHECKPOINT_KILLS=200 for the long version (docs/system.md).
    let kills: u32 = std::env::var("GEONAV_CHECKPOINT_KILLS").ok().and_then(|v| v.parse().ok()).unwrap_or(10);
    for k in 0..kills {
        let newest_before = newest_complete_checkpoint(&ckpts);
        let mut child = distill(k > 0);
        // A checkpoint is written every round: kill at a random moment after the next one, so
        // that kills fall anywhere in a round, writes included.
        wait_for(Duration::from_secs(120), "a new distillation checkpoint", || newest_complete_checkpoint(&ckpts) > newest_before);
        std::thread::sleep(Duration::from_millis(rng.random_range(0..1500)));
        signal(child.id() as u64, libc::SIGKILL);
        child.wait().unwrap();
        assert_only_the_last_write_is_left(&ckpts, child.id(), k);
        let mut err = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
        assert!(!err.contains("skipping a distillation checkpoint"), "kill {k}: a checkpoint was unusable:\n{err}");
        if let Some(newest) = newest_before {
            let resumed = err
                .lines()
                .find(|l| l.contains("resuming the distillation"))
                .unwrap_or_else(|| panic!("kill {k}: no resume logged:\n{err}"));
            assert!(resumed.contains(&newest), "kill {k}: not resumed from the newest complete checkpoint {newest}: {resumed}");
        }
    }
    // Every round of every region logged once across the kills.
    let csv = std::fs::read_to_string(student.join("distill.csv")).unwrap();
    let rows: Vec<(u64, String)> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[1].to_string())
        })
        .collect();
    let unique: BTreeSet<&(u64, String)> = rows.iter().collect();
    assert_eq!(unique.len(), rows.len(), "a round logged twice:\n{csv}");
    println!(
        "faults injected {kills}, batches produced 0, ingested 0, lost 0, duplicates 0, max restart ms 0 (unloadable checkpoints: 0, rounds logged {})",
        rows.len() / 2
    );
}

#[test]
fn the_distiller_killed_mid_run_resumes_without_repeating_a_round_into_the_undisturbed_student() {
    let _serial = serial();
    let dir = common::RunDir::new();
    let config = smoke_config();
    common::train_smoke_teachers(dir.path(), &["A", "B"]);
    // Enough rounds to kill it in the middle; patience high so it does not stop early.
    let sets = ["--set", "distill.max_rounds=12", "--set", "distill.patience=12", "--set", "distill.updates_per_round=400"];
    let distill = |resume: bool| {
        let mut c = geonav();
        c.args(["--config", config.to_str().unwrap()])
            .args(sets)
            .args(["distill", "--regions", "A,B", "--json", "--teachers"])
            .arg(dir.path());
        if resume {
            c.arg("--resume");
        }
        c.stdout(Stdio::piped()).stderr(Stdio::piped());
        c
    };
    let student = dir.path().join("student");
    let mut child = distill(false).spawn().unwrap();
    wait_for(Duration::from_secs(120), "two distillation checkpoints", || {
        std::fs::read_dir(student.join("checkpoints")).is_ok_and(|d| d.count() >= 2)
    });
    signal(child.id() as u64, libc::SIGKILL);
    child.wait().unwrap();
    let out = ok(distill(true).output().unwrap());
    let s: Value = serde_json::from_str(String::from_utf8_lossy(&out.stdout).lines().last().unwrap()).unwrap();
    assert_eq!(s["interrupted"], false, "{s}");
    // distill.csv: one row per (round, region), every round once, and each region's dataset
    // grows by exactly one round's states (500, up to the 2000 capacity): nothing collected
    // twice across the kill.
    let csv = std::fs::read_to_string(student.join("distill.csv")).unwrap();
    let rows: Vec<(u64, String, u64)> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[1].to_string(), f[2].parse().unwrap())
        })
        .collect();
    let unique: BTreeSet<(u64, &str)> = rows.iter().map(|(r, g, _)| (*r, g.as_str())).collect();
    assert_eq!(unique.len(), rows.len(), "a round logged twice:\n{csv}");
    let rounds = s["rounds"].as_u64().unwrap();
    assert_eq!(rows.len() as u64, 2 * rounds, "{csv}");
    for region in ["A", "B"] {
        let sizes: Vec<u64> = rows.iter().filter(|(_, g, _)| g == region).map(|(_, _, n)| *n).collect();
        let expected: Vec<u64> = (1..=sizes.len() as u64).map(|k| (500 * k).min(2000)).collect();
        assert_eq!(sizes, expected, "{region}:\n{csv}");
    }
    // The resumed distillation is the one that was never killed: the same rounds, losses and
    // validation scores, and the same student to the byte (its RNG, Adam moments, datasets and
    // ring positions are all in the checkpoint).
    let undisturbed = dir.path().join("undisturbed");
    ok(distill(false).arg("--out").arg(&undisturbed).output().unwrap());
    let calm_csv = std::fs::read_to_string(undisturbed.join("distill.csv")).unwrap();
    assert_eq!(csv, calm_csv, "the resumed distillation's log differs from the undisturbed one's");
    let bytes = |d: &std::path::Path| std::fs::read(d.join("policy.safetensors")).unwrap();
    assert!(bytes(&student) == bytes(&undisturbed), "the resumed distillation's student differs from the undisturbed one's");
    println!(
        "faults injected 1, batches produced 0, ingested 0, lost 0, duplicates 0, max restart ms 0 (rounds {rounds}, none repeated; the student byte-identical to an undisturbed distillation's)"
    );
}

#[test]
fn geonav_chaos_against_a_running_run_leaves_it_finished_with_every_batch_counted_once() {
    let _serial = serial();
    let dir = common::RunDir::new();
    let extra = ["--set", "train.checkpoint_every=2000"];
    // Four faults a second or so apart, a pause and the restarts: some 20 s.
    let total = budget_lasting(dir.path(), "ipc", 40_000, &extra, 25.0);
    let (child, run_dir) = start_training(dir.path(), "chaos", "ipc", total, &extra, 2000);
    // A plan paced by the learner's updates, not a time window: on a fast machine the run ends
    // before a 30 s window has room for three faults (it did, with two pauses of up to 10 s).
    let out = ok(geonav()
        .args(["chaos", "--run", run_dir.to_str().unwrap(), "--seed", "3", "--every-s", "1", "--until-done", "--json"])
        .args(["--actor-kills", "2", "--learner-kills", "1", "--learner-pauses", "1"])
        .output()
        .unwrap());
    let account: Value = serde_json::from_str(String::from_utf8_lossy(&out.stdout).lines().last().unwrap()).unwrap();
    assert_eq!((account["faults_injected"].as_u64(), account["planned_not_injected"].as_u64()), (Some(4), Some(0)), "{account}");
    assert_eq!(account["restarts_missing"], 0, "{account}");
    let out = ok(child.wait_with_output().unwrap());
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["ending"], "Finished", "{summary}");
    let s = json(&run_dir.join("A/summary.json"));
    assert_eq!((s["finished"].as_bool(), s["env_steps"].as_u64(), s["gaps"].as_u64()), (Some(true), Some(total), Some(0)), "{s}");
    println!(
        "faults injected {}, batches produced {}, ingested {}, lost {}, duplicates 0, max restart ms {} ({} actor kills, {} learner kills, {} learner pauses; copies dropped {})",
        account["faults_injected"],
        account["batches_produced"],
        account["batches_ingested"],
        account["batches_lost"],
        account["max_restart_ms"],
        account["actor_kills"],
        account["learner_kills"],
        account["learner_pauses"],
        account["duplicates_dropped"]
    );
}
