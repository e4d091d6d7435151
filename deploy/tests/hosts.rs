//! Several hosts on this machine (network namespaces on a bridge, `geonav_tests::netns`): a
//! real multi-host run with `geonav up` on each host over zenoh, the learner on one host and
//! its actors on two others, through link cuts, packet loss and delay. Needs root and
//! iproute2 (CI runs as root; `scripts/install-deps` installs iproute2 and nftables).
//!
//! Each test prints one account line:
//! `faults injected N, batches produced P, ingested I, lost L, duplicates D, max restart ms R`.

use std::path::{Path, PathBuf};
use std::process::Child;
use std::time::{Duration, Instant};

use geonav_tests::netns::Lab;
use serde_json::Value;

mod common;
use common::hosts::{env_steps, finish, learner_status, logs, topology, up};
use common::{json, last_json_line, wait_for};

/// Runs the three hosts (with per-host config overrides made by `sets`); `faults` gets the learner host's run directory and the lab once
/// training is under way, injects its faults and returns how many.
fn three_host_run(
    total: u64,
    setup: Setup,
    sets: impl FnOnce(&mut Lab) -> Vec<(&'static str, Vec<String>)>,
    faults: impl FnOnce(&Lab, &Path) -> u32,
) {
    let Some(mut lab) = Lab::for_test(&["h1", "h2", "h3"]) else { return };
    let dir = common::RunDir::new();
    let sets = sets(&mut lab);
    let topo = match setup {
        Setup::Peers => topology(&lab, dir.path(), &sets, ""),
        Setup::SecuredRouter => secured_router_topology(&lab, dir.path(), &sets),
    };
    let children: Vec<(Child, &str)> = ["h1", "h2", "h3"].into_iter().map(|h| (up(&lab, dir.path(), &topo, h, total), h)).collect();
    let run_dir = dir.path().join("h1/three-hosts");
    let t = Instant::now();
    while env_steps(&run_dir) < 1000 {
        assert!(
            t.elapsed() < Duration::from_secs(120),
            "timed out waiting for training under way (env steps {}); status {:?}\n{}",
            env_steps(&run_dir),
            learner_status(&run_dir),
            logs(dir.path())
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let injected = faults(&lab, &run_dir);
    let summaries: Vec<Value> = children.into_iter().map(|(c, h)| finish(c, h)).collect();
    assert_eq!(summaries[0]["ending"], "Finished", "{}", summaries[0]);
    // No process crashed: the faults are the network's, and a restart would also break the
    // account below (an actor's log ends with its last life's summary).
    for (s, h) in summaries.iter().zip(["h1", "h2", "h3"]) {
        let crashed: Vec<&Value> =
            s["restarts"].as_array().unwrap_or_else(|| panic!("no restarts in {s}")).iter().filter(|r| r[1].as_u64() != Some(0)).collect();
        assert!(crashed.is_empty(), "a process on {h} restarted: {crashed:?}\n{}", logs(dir.path()));
    }

    let s = json(&run_dir.join("A/summary.json"));
    assert_eq!(s["finished"], true, "{s}");
    // A partitioned actor's unused credits go back to the pool; when it comes back, what it
    // had in flight still counts: at most one batch of credits per actor beyond the budget.
    let steps = s["env_steps"].as_u64().unwrap();
    assert!((total..=total + 2 * 32).contains(&steps), "env steps {steps}: {s}");
    assert_eq!(s["gaps"].as_u64(), Some(0), "a batch went missing for good: {s}");
    assert_eq!(s["rejected"].as_u64(), Some(0), "{s}");
    let mut produced = 0;
    for h in ["h2", "h3"] {
        let a = last_json_line(&dir.path().join(format!("{h}/three-hosts/logs/actor-A-{}.log", if h == "h2" { 0 } else { 1 })));
        assert_eq!(a["stopped_by_learner"], true, "actor on {h}: {a}");
        assert!(a["policies_received"].as_u64().unwrap() >= 1, "actor on {h} never got weights: {a}");
        assert!(a["env_steps"].as_u64().unwrap() > 0, "actor on {h} did no work: {a}");
        produced += a["batches"].as_u64().unwrap();
    }
    // The learner's host distilled the student and wrote the report.
    for f in ["student/policy.safetensors", "report.md", "results.json"] {
        assert!(run_dir.join(f).exists(), "{f} missing on h1");
    }
    // Every batch an actor produced was taken in exactly once: ingested + lost = produced.
    let (ingested, lost) = (s["batches"].as_u64().unwrap(), s["gaps"].as_u64().unwrap());
    assert_eq!(ingested + lost, produced, "{s}");
    println!(
        "faults injected {injected}, batches produced {produced}, ingested {ingested}, lost {lost}, duplicates {}, max restart ms 0 (copies sent again and dropped: {})",
        (ingested + lost).saturating_sub(produced),
        s["duplicates"].as_u64().unwrap()
    );
}

/// How the hosts meet.
enum Setup {
    /// Peer mode: the actors dial the learner.
    Peers,
    /// Everyone dials the router embedded on h1, over TLS with client certificates and
    /// passwords, and the router enforces the run's access rules; the credentials are made by
    /// `geonav credentials --topology` and named in the topology's `[security]`.
    SecuredRouter,
}

fn secured_router_topology(lab: &Lab, dir: &Path, sets: &[(&str, Vec<String>)]) -> PathBuf {
    let path = topology(lab, dir, sets, "[router]\nhost = \"h1\"\nport = 7446\n");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_geonav"))
        .args(["credentials", "--preset", "smoke", "--set", "system.regions=[\"A\"]", "--topology", path.to_str().unwrap(), "--out"])
        .arg(dir.join("credentials"))
        .output()
        .unwrap();
    assert!(out.status.success(), "geonav credentials: {}", String::from_utf8_lossy(&out.stderr));
    let security = String::from_utf8(out.stdout).unwrap().replace("[transport.zenoh.security]", "[security]");
    let mut text = std::fs::read_to_string(&path).unwrap();
    // Top-level tables go before the [[process]] array.
    let at = text.find("[[process]]").unwrap();
    text.insert_str(at, &security);
    std::fs::write(&path, text).unwrap();
    path
}

fn actors_alive(run_dir: &Path) -> u64 {
    learner_status(run_dir).map_or(0, |s| s["actors_alive"].as_u64().unwrap_or(0))
}

/// The partition test's budget, env steps. Training moves only while the learner's host is
/// connected: some 8,000 steps in each connected stretch on a 2-core AVX-512 machine whose
/// smoke learner trains 8,150 steps/s (three stretches before the last cut), so 60,000 leaves
/// room for a machine 2.5 times faster; a slow one trains the rest after the last heal.
const PARTITIONS_TOTAL: u64 = 60_000;

/// Cuts the learner's host off for each of `seconds`, then heals it and waits until both
/// actors are back and training has moved on; prints how long reconnection took.
fn partitions(lab: &Lab, run_dir: &Path, seconds: &[u64]) -> u32 {
    for &s in seconds {
        let at_cut = env_steps(run_dir);
        lab.cut("h1").unwrap();
        std::thread::sleep(Duration::from_secs(s));
        let before = env_steps(run_dir);
        assert!(before < PARTITIONS_TOTAL, "the budget was spent before the partition of {s} s healed (cut at {at_cut})");
        println!("partition of {s} s: env steps {at_cut} when cut, {before} when healed");
        lab.heal("h1").unwrap();
        let healed = Instant::now();
        let t = Instant::now();
        // Back: both actors, training moving on (or the budget already spent by the first
        // actor to return).
        let done = |d: &Path| learner_status(d).is_some_and(|s| s["done"] == true);
        while !((actors_alive(run_dir) == 2 && env_steps(run_dir) > before + 64) || done(run_dir)) {
            assert!(
                t.elapsed() < Duration::from_secs(120),
                "both actors not back {s} s after a partition; status {:?}\n{}",
                learner_status(run_dir),
                logs(run_dir.parent().unwrap().parent().unwrap())
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        println!("partition of {s} s: training again {} ms after healing", healed.elapsed().as_millis());
    }
    seconds.len() as u32
}

#[test]
fn three_hosts_train_and_survive_partitions_of_5_15_and_60_s() {
    three_host_run(PARTITIONS_TOTAL, Setup::Peers, |_| Vec::new(), |lab, run_dir| partitions(lab, run_dir, &[5, 15, 60]));
}

#[test]
fn three_hosts_train_through_a_secured_router() {
    three_host_run(4000, Setup::SecuredRouter, |_| Vec::new(), |_, _| 0);
}

#[test]
fn three_hosts_train_over_a_lossy_and_a_slow_link() {
    three_host_run(
        6000,
        Setup::Peers,
        |lab| {
            // h3 reaches the learner through a relay that adds 50 ms each way.
            let learner = format!("{}:7500", lab.host("h1").address).parse().unwrap();
            let relay = lab.delay_relay(learner, Duration::from_millis(50)).unwrap();
            vec![("h3", vec![format!("transport.zenoh.connect=[\"tcp/{relay}\"]")])]
        },
        |lab, run_dir| {
            // h2 loses a fifth of what it receives for a while.
            lab.drop_incoming("h2", 20).unwrap();
            let before = env_steps(run_dir);
            wait_for(Duration::from_secs(120), "training over the lossy link", || env_steps(run_dir) > before + 1000);
            lab.drop_incoming("h2", 0).unwrap();
            2
        },
    );
}
