//! Shutdown at random moments on several hosts (network namespaces, `geonav_tests::netns`):
//! SIGTERM to every process of a three-host run over zenoh (each host's `geonav up` and each
//! of its children, in a random order, at random moments), then `geonav up` again on every
//! host; three times, then the run is left to finish. Needs root, like hosts.rs.

use std::path::PathBuf;
use std::process::Child;
use std::time::Duration;

use geonav_tests::netns::Lab;
use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};

mod common;
use common::hosts::{env_steps, finish, logs, topology, up};
use common::{json, try_json, wait_for};

const HOSTS: [&str; 3] = ["h1", "h2", "h3"];

fn terminate(pid: u32) {
    // SAFETY: SIGTERM to a process of this test's run (an `up` it spawned or one of their
    // children, read from their processes.json); a gone pid only makes kill fail.
    unsafe { libc::kill(pid as libc::pid_t, libc::SIGTERM) };
}

fn alive(pid: u32) -> bool {
    // SAFETY: signal 0 only checks that the process exists.
    unsafe { libc::kill(pid as libc::pid_t, 0) == 0 }
}

#[test]
fn sigterm_to_every_process_of_a_three_host_run_at_random_moments_then_up_again_finishes_the_budget() {
    let Some(lab) = Lab::for_test(&HOSTS) else { return };
    let dir = common::RunDir::new();
    // The learner saves its replay, so every resume goes on with the run's own schedule and
    // the updates come out exactly at the budget too.
    let topo = topology(&lab, dir.path(), &[("h1", vec!["train.save_replay=true".to_string()])], "");
    // The smoke preset steps about 3000 env steps per second: a budget that outlasts three
    // rounds of start, train a little, and SIGTERMs spread over up to 2.4 s.
    let total = 60_000;
    let run_dirs: Vec<PathBuf> = HOSTS.iter().map(|h| dir.path().join(h).join("three-hosts")).collect();
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
    let mut signalled = 0;
    for round in 0..3 {
        let ups: Vec<Child> = HOSTS.iter().map(|h| up(&lab, dir.path(), &topo, h, total)).collect();
        let target = env_steps(&run_dirs[0]) + rng.random_range(300..1500);
        wait_for(Duration::from_secs(120), "training under way", || env_steps(&run_dirs[0]) >= target);
        let mut pids: Vec<u32> = ups.iter().map(Child::id).collect();
        for run_dir in &run_dirs {
            let procs = try_json(&run_dir.join("processes.json")).unwrap_or_default();
            pids.extend(procs.as_object().into_iter().flatten().filter_map(|(_, p)| p.as_u64()).map(|p| p as u32));
        }
        pids.shuffle(&mut rng);
        for &pid in &pids {
            std::thread::sleep(Duration::from_millis(rng.random_range(0..400)));
            terminate(pid);
        }
        signalled += pids.len();
        for (child, host) in ups.into_iter().zip(HOSTS) {
            let out = child.wait_with_output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(!out.status.success(), "round {round}: an interrupted `geonav up --host {host}` claimed success:\n{err}");
            assert!(err.contains("interrupted"), "round {round}, {host}:\n{err}\n{}", logs(dir.path()));
        }
        for &pid in &pids {
            assert!(!alive(pid), "round {round}: process {pid} outlived its supervisor");
        }
        let steps = env_steps(&run_dirs[0]);
        assert!(steps < total, "round {round}: the budget was spent before the shutdown ({steps})");
        println!("round {round}: {} processes sent SIGTERM at env step {steps}", pids.len());
    }
    // Up again on every host, left to finish.
    let ups: Vec<Child> = HOSTS.iter().map(|h| up(&lab, dir.path(), &topo, h, total)).collect();
    let summaries: Vec<_> = ups.into_iter().zip(HOSTS).map(|(c, h)| finish(c, h)).collect();
    assert_eq!(summaries[0]["ending"], "Finished", "{}", summaries[0]);
    let s = json(&run_dirs[0].join("A/summary.json"));
    assert_eq!(s["finished"], true, "{s}");
    let steps = s["env_steps"].as_u64().unwrap();
    // What an actor had in flight when its learner stopped still counts: at most one batch
    // of credits per actor beyond the budget.
    assert!((total..=total + 2 * 32).contains(&steps), "env steps {steps}: {s}");
    assert_eq!((s["gaps"].as_u64(), s["rejected"].as_u64()), (Some(0), Some(0)), "{s}");
    let config = std::fs::read_to_string(run_dirs[0].join("config.toml")).unwrap();
    let learning_starts: u64 = config
        .lines()
        .find_map(|l| l.strip_prefix("learning_starts = "))
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("no learning_starts in the run's config:\n{config}"));
    assert_eq!(s["updates"].as_u64(), Some(steps - learning_starts), "updates: the budget's, as if never stopped: {s}");
    // Every start after the first resumed the learner from a checkpoint.
    let log = std::fs::read_to_string(run_dirs[0].join("logs/learner-A.log")).unwrap();
    let resumes = log.lines().filter(|l| l.contains("resuming")).count();
    assert!(resumes >= 3, "{resumes} resumes in the learner's log:\n{log}");
    for f in ["student/policy.safetensors", "report.md", "results.json"] {
        assert!(run_dirs[0].join(f).exists(), "{f} missing on h1");
    }
    println!(
        "faults injected {signalled}, lost {}, duplicates dropped {} (3 shutdowns of every process at random moments; env steps {steps} of {total}; {resumes} resumes)",
        s["gaps"], s["duplicates"]
    );
}
