//! The distributed system end to end, as real processes over both transports: `geonav run`
//! starts learners and actors, experience arrives complete and in order, weights reach every
//! actor, a learner killed mid-run is restarted and rejoined, and two runs side by side stay
//! apart.

use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::time::Duration;

use serde_json::Value;

mod common;
use common::{geonav, json, last_json_line, ok, pid_of, restart_ms, wait_for};

/// The summary line an actor printed last into its log.
fn actor_summary(run_dir: &Path, region: &str, index: u32) -> Value {
    last_json_line(&run_dir.join(format!("logs/actor-{region}-{index}.log")))
}

fn run_args<'a>(results: &'a str, name: &'a str, transport: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["run", "--preset", "smoke", "--results", results, "--name", name, "--transport", transport, "--json"];
    a.extend_from_slice(extra);
    a
}

fn check_complete(run_dir: &Path, regions: &[&str], actors: u32, total: u64) {
    for r in regions {
        let s = json(&run_dir.join(r).join("summary.json"));
        assert_eq!(s["finished"], true, "{r}: {s}");
        assert_eq!(s["env_steps"], total, "{r}: every granted transition arrived, none twice: {s}");
        assert_eq!((s["gaps"].as_u64(), s["duplicates"].as_u64(), s["rejected"].as_u64()), (Some(0), Some(0), Some(0)), "{r}: {s}");
        let sent: u64 = (0..actors).map(|i| actor_summary(run_dir, r, i)["env_steps"].as_u64().unwrap()).sum();
        assert_eq!(sent, total, "{r}: the actors stepped exactly the budget");
        for i in 0..actors {
            let a = actor_summary(run_dir, r, i);
            assert_eq!((a["send_failures"].as_u64(), a["unreceived_batches"].as_u64()), (Some(0), Some(0)), "actor {r}.{i}: {a}");
            assert!(a["policies_received"].as_u64().unwrap() >= 1, "actor {r}.{i} never got weights: {a}");
            assert_eq!(a["stopped_by_learner"], true, "actor {r}.{i}: {a}");
        }
        for f in ["progress.csv", "episodes.csv", "config.toml", "status.json"] {
            assert!(run_dir.join(r).join(f).exists(), "{r}/{f} missing");
        }
        assert!(std::fs::read_dir(run_dir.join(r).join("checkpoints")).unwrap().next().is_some(), "{r}: no checkpoint");
    }
}

fn smoke(transport: &str) {
    let dir = common::RunDir::new();
    let results = dir.path().to_str().unwrap();
    let out = ok(geonav().args(run_args(results, "smoke", transport, &["--set", "system.actors_per_region=2"])).output().unwrap());
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["ending"], "Finished", "{summary}");
    let run_dir = dir.path().join("smoke");
    check_complete(&run_dir, &["A", "B", "C", "D"], 2, 2000);
    // The smoke preset evaluates at the end of its 500-step warm-up and every 500 steps: the learners keep
    // their best policy, which the distiller and the report then use (`train.teacher = "best"`).
    for r in ["A", "B", "C", "D"] {
        let mut best = json(&run_dir.join(r).join("best.json"));
        // best.json also keeps the per-task SPL of its validation tasks (for the paired selection).
        assert!(best["task_spl"].as_array().is_some_and(|t| !t.is_empty()), "{r}: {best}");
        best.as_object_mut().unwrap().remove("task_spl");
        // Evaluated at the warm-up's end (the batch that crosses 500 steps) and when experience
        // crosses 1000, 1500 and 2000 steps (it arrives in batches).
        assert!((500..=2000).contains(&best["env_steps"].as_u64().unwrap()), "{r}: {best}");
        assert_eq!(json(&run_dir.join(r).join("summary.json"))["best"], best, "{r}");
        assert!(run_dir.join(r).join("best.safetensors").is_file(), "{r}: no best.safetensors");
    }
    for f in [
        "config.toml",
        "topology.toml",
        "run_summary.json",
        "figures/reward_curves.png",
        "processes.json",
        "student/policy.safetensors",
        "student/distill.csv",
        "report.md",
        "results.json",
        "figures/fig3_2_field_map.png",
        "figures/fig5_1_reward_curves.png",
        "figures/fig5_2_box_plots.png",
        "figures/fig5_3_trajectories.png",
    ] {
        assert!(run_dir.join(f).exists(), "{f} missing");
    }
    // Every stage ran and the tables have every row: 4 teachers and the student in Table 3-1;
    // those, the four baselines, the parallel-approach controller and the oracle in Table 3-2 and the long-distance table.
    let results = json(&run_dir.join("results.json"));
    let methods = |t: &str| results[t].as_array().unwrap().iter().map(|r| r["method"].as_str().unwrap().to_string()).collect::<Vec<_>>();
    assert_eq!(methods("table_3_1"), ["TD3-ST A", "TD3-ST B", "TD3-ST C", "TD3-ST D", "TD3-STEPD"]);
    let all = [
        "TD3-ST A",
        "TD3-ST B",
        "TD3-ST C",
        "TD3-ST D",
        "TD3-STEPD",
        "AFSA",
        "DE",
        "GA",
        "PSO",
        "AFSA+map",
        "DE+map",
        "GA+map",
        "PSO+map",
        "Parallel",
        "MapMatch+map",
        "Oracle",
    ];
    assert_eq!(methods("table_3_2"), all);
    assert_eq!(methods("long_distance"), all);
    assert!(results["table_3_1"][0]["cells"].as_array().unwrap().len() == 4, "a column per training region");
    let report = std::fs::read_to_string(run_dir.join("report.md")).unwrap();
    assert!(report.contains("Table 3-1") && report.contains("Table 3-2") && report.contains("fig5_3_trajectories.png"), "{report}");
    // Fig. 5.2's data as a table: a row per method in the unknown region.
    let fig_5_2 = report.split("## Fig. 5.2 in numbers").nth(1).expect("the Fig. 5.2 table").split("\n## ").next().unwrap();
    for m in all {
        assert!(fig_5_2.contains(&format!("| {m} |")), "{m} missing from the Fig. 5.2 table: {fig_5_2}");
    }
    let stages: Vec<(String, f64)> = serde_json::from_value(summary["stages_s"].clone()).unwrap();
    assert_eq!(stages.iter().map(|(s, _)| s.as_str()).collect::<Vec<_>>(), ["teachers", "distillation", "report"]);
    let header = std::fs::read_to_string(run_dir.join("A/progress.csv")).unwrap().lines().next().unwrap().to_string();
    assert!(
        header.starts_with("global_step,updates,episodes,charts/episodic_return")
            && header.contains("charts/policy_lag")
            && header.contains("transport/gaps"),
        "{header}"
    );
    // Updates start after the 500-step warm-up: one per env step after it.
    assert_eq!(json(&run_dir.join("A/summary.json"))["updates"], 1500);
}

#[test]
fn the_smoke_preset_runs_over_ipc_with_complete_experience_and_weights_everywhere() {
    smoke("ipc");
}

#[test]
fn the_smoke_preset_runs_over_zenoh_with_complete_experience_and_weights_everywhere() {
    smoke("zenoh");
}

fn env_steps(run_dir: &Path, region: &str) -> u64 {
    std::fs::read(run_dir.join(region).join("status.json"))
        .ok()
        .and_then(|b| serde_json::from_slice::<Value>(&b).ok())
        .and_then(|v| v["env_steps"].as_u64())
        .unwrap_or(0)
}

fn spawn_run(results: &str, name: &str, transport: &str, extra: &[&str]) -> Child {
    geonav().args(run_args(results, name, transport, extra)).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap()
}

fn learner_restarted_mid_run_is_rejoined(transport: &str) {
    let dir = common::RunDir::new();
    let results = dir.path().to_str().unwrap();
    // One region, 2 actors, a budget long enough to kill the learner in the middle.
    let extra = [
        "--set",
        "system.regions=[\"A\"]",
        "--set",
        "system.actors_per_region=2",
        "--set",
        "train.total_timesteps=12000",
        "--set",
        "train.checkpoint_every=2000",
        "--set",
        "system.restart_backoff_ms=200",
    ];
    let child = spawn_run(results, "restart", transport, &extra);
    let run_dir: PathBuf = dir.path().join("restart");
    wait_for(Duration::from_secs(120), "the learner to pass 4000 env steps", || env_steps(&run_dir, "A") > 4000);
    let pid = pid_of(&run_dir, "learner-A").unwrap();
    let steps_at_kill = env_steps(&run_dir, "A");
    // SAFETY: kill(2) on the learner's pid, which the supervisor has not reaped (it is running).
    assert_eq!(unsafe { libc::kill(pid as libc::pid_t, libc::SIGKILL) }, 0);
    let restarted_ms = restart_ms(&run_dir, "learner-A", pid);
    let out = ok(child.wait_with_output().unwrap());
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["ending"], "Finished", "{summary}");
    let restarts: Vec<(String, u64)> = serde_json::from_value(summary["restarts"].clone()).unwrap();
    assert!(restarts.contains(&("learner-A".into(), 1)), "{restarts:?}");
    assert!(
        restarts.iter().filter(|(n, _)| n.starts_with("actor")).all(|(_, r)| *r == 0),
        "actors must rejoin by themselves: {restarts:?}"
    );
    let s = json(&run_dir.join("A/summary.json"));
    assert_eq!(s["finished"], true, "{s}");
    assert_eq!(s["env_steps"], 12000, "{s}");
    let log = std::fs::read_to_string(run_dir.join("logs/learner-A.log")).unwrap();
    assert!(log.contains("resuming"), "the restarted learner resumed from its checkpoint:\n{log}");
    // It lost at most one checkpoint interval (2000 env steps) of progress.
    let resumed: u64 = log
        .lines()
        .find(|l| l.contains("resuming"))
        .and_then(|l| l.split("env_steps=").nth(1))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no env_steps in the resume line:\n{log}"));
    assert!(
        steps_at_kill <= resumed + 2000 && resumed <= steps_at_kill + 2000,
        "killed at >= {steps_at_kill} env steps, resumed from {resumed}"
    );
    for i in 0..2 {
        let a = actor_summary(&run_dir, "A", i);
        assert_eq!(a["stopped_by_learner"], true, "actor {i} was stopped by the new learner: {a}");
    }
    let (ingested, lost) = (s["batches"].as_u64().unwrap(), s["gaps"].as_u64().unwrap());
    println!(
        "{transport}: faults injected 1, batches produced {}, ingested {ingested}, lost {lost}, duplicates 0, max restart ms {restarted_ms} (as the restarted learner counts them; killed at >= {steps_at_kill} env steps, resumed from the checkpoint at {resumed}; copies dropped {})",
        ingested + lost,
        s["duplicates"]
    );
}

#[test]
fn a_learner_killed_mid_run_is_restarted_and_rejoined_by_its_actors_over_ipc() {
    learner_restarted_mid_run_is_rejoined("ipc");
}

#[test]
fn a_learner_killed_mid_run_is_restarted_and_rejoined_by_its_actors_over_zenoh() {
    learner_restarted_mid_run_is_rejoined("zenoh");
}

fn killed_actor_is_replaced(transport: &str) {
    let dir = common::RunDir::new();
    let results = dir.path().to_str().unwrap();
    let extra = [
        "--set",
        "system.regions=[\"A\"]",
        "--set",
        "system.actors_per_region=2",
        "--set",
        "train.total_timesteps=12000",
        "--set",
        "system.restart_backoff_ms=200",
    ];
    let child = spawn_run(results, "actor-kill", transport, &extra);
    let run_dir = dir.path().join("actor-kill");
    wait_for(Duration::from_secs(120), "the learner to pass 4000 env steps", || env_steps(&run_dir, "A") > 4000);
    let pid = pid_of(&run_dir, "actor-A-1").unwrap();
    // SAFETY: kill(2) on a running child of the supervisor.
    assert_eq!(unsafe { libc::kill(pid as libc::pid_t, libc::SIGKILL) }, 0);
    let restarted_ms = restart_ms(&run_dir, "actor-A-1", pid);
    let out = ok(child.wait_with_output().unwrap());
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    let restarts: Vec<(String, u64)> = serde_json::from_value(summary["restarts"].clone()).unwrap();
    assert!(restarts.contains(&("actor-A-1".into(), 1)) && restarts.contains(&("learner-A".into(), 0)), "{restarts:?}");
    let s = json(&run_dir.join("A/summary.json"));
    assert_eq!((s["finished"].as_bool(), s["env_steps"].as_u64(), s["duplicates"].as_u64()), (Some(true), Some(12000), Some(0)), "{s}");
    let log = std::fs::read_to_string(run_dir.join("logs/learner-A.log")).unwrap();
    assert!(log.contains("a new incarnation of actor 1"), "the learner took the restarted actor as a new incarnation:\n{log}");
    let (ingested, lost) = (s["batches"].as_u64().unwrap(), s["gaps"].as_u64().unwrap());
    println!(
        "{transport}: faults injected 1, batches produced {}, ingested {ingested}, lost {lost}, duplicates 0, max restart ms {restarted_ms} (copies dropped {})",
        ingested + lost,
        s["duplicates"]
    );
}

#[test]
fn a_killed_actor_is_restarted_and_taken_as_a_new_incarnation_over_ipc() {
    killed_actor_is_replaced("ipc");
}

#[test]
fn a_killed_actor_is_restarted_and_taken_as_a_new_incarnation_over_zenoh() {
    killed_actor_is_replaced("zenoh");
}

fn alive(pid: u64) -> bool {
    // SAFETY: signal 0 only checks that the process exists.
    unsafe { libc::kill(pid as libc::pid_t, 0) == 0 }
}

#[test]
fn ctrl_c_stops_every_process_cleanly_and_the_run_resumes() {
    let dir = common::RunDir::new();
    let results = dir.path().to_str().unwrap();
    let extra = ["--set", "system.regions=[\"A\", \"B\"]", "--set", "train.total_timesteps=40000"];
    let child = spawn_run(results, "interrupted", "ipc", &extra);
    let run_dir = dir.path().join("interrupted");
    wait_for(Duration::from_secs(120), "both learners to pass 3000 env steps", || {
        env_steps(&run_dir, "A") > 3000 && env_steps(&run_dir, "B") > 3000
    });
    let pids: Vec<u64> = json(&run_dir.join("processes.json")).as_object().unwrap().values().map(|v| v.as_u64().unwrap()).collect();
    assert_eq!(pids.len(), 4);
    // SAFETY: SIGINT to the supervisor we spawned, as Ctrl-C would.
    assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) }, 0);
    let out = child.wait_with_output().unwrap();
    assert!(!out.status.success(), "an interrupted run does not claim success");
    assert!(String::from_utf8_lossy(&out.stderr).contains("--resume"), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(pids.iter().all(|p| !alive(*p)), "every child stopped and was reaped");
    for r in ["A", "B"] {
        let s = json(&run_dir.join(r).join("summary.json"));
        assert_eq!(s["finished"], false, "{s}");
        assert!(s["checkpoint"].is_string(), "a checkpoint on the way out: {s}");
    }
    let resumed = geonav()
        .args(["run", "--results", results, "--name", "interrupted", "--resume", "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // A learner of the resumed run (started with --resume) killed: its restart must not be
    // given --resume a second time, which the command line refuses (a crash loop before).
    let mut learner = 0;
    wait_for(Duration::from_secs(60), "the resumed learner training", || {
        learner = pid_of(&run_dir, "learner-A").unwrap_or(0);
        learner != 0 && !pids.contains(&learner) && env_steps(&run_dir, "A") > 3000 + 500
    });
    // SAFETY: kill -9 of the resumed run's learner, a child of the run this test spawned.
    assert_eq!(unsafe { libc::kill(learner as libc::pid_t, libc::SIGKILL) }, 0);
    restart_ms(&run_dir, "learner-A", learner);
    let out = ok(resumed.wait_with_output().unwrap());
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["ending"], "Finished", "{summary}");
    for r in ["A", "B"] {
        let s = json(&run_dir.join(r).join("summary.json"));
        assert_eq!((s["finished"].as_bool(), s["env_steps"].as_u64()), (Some(true), Some(40000)), "{s}");
    }
}

#[test]
fn two_runs_side_by_side_stay_isolated() {
    let dir = common::RunDir::new();
    let results = dir.path().to_str().unwrap();
    for transport in ["ipc", "zenoh"] {
        let extra = ["--set", "system.regions=[\"A\", \"B\"]", "--set", "train.total_timesteps=4000"];
        let (n1, n2) = (format!("left-{transport}"), format!("right-{transport}"));
        let a = spawn_run(results, &n1, transport, &extra);
        let b = spawn_run(results, &n2, transport, &extra);
        ok(a.wait_with_output().unwrap());
        ok(b.wait_with_output().unwrap());
        for n in [&n1, &n2] {
            // Any foreign batch would show as extra env steps or as a rejected message.
            check_complete(&dir.path().join(n), &["A", "B"], 1, 4000);
        }
    }
}

#[test]
fn ablation_teachers_are_trained_reported_and_left_out_of_the_student() {
    let dir = common::RunDir::new();
    let results = dir.path().to_str().unwrap();
    let extra = ["--set", "system.regions=[\"A\", \"B\"]", "--set", "system.ablations=[\"sparse\", \"extrinsic\"]"];
    ok(geonav().args(run_args(results, "ablations", "ipc", &extra)).output().unwrap());
    let run_dir = dir.path().join("ablations");
    check_complete(&run_dir, &["A", "A-sparse", "A-extrinsic", "B", "B-sparse", "B-extrinsic"], 1, 2000);
    let config = std::fs::read_to_string(run_dir.join("A-sparse/config.toml")).unwrap();
    assert!(config.contains("mode = \"sparse\""), "the ablation learner trained with its own reward");
    let results = json(&run_dir.join("results.json"));
    let rows: Vec<String> = results["table_3_1"].as_array().unwrap().iter().map(|r| r["method"].as_str().unwrap().to_string()).collect();
    assert_eq!(rows, ["TD3-ST A", "TD3-SR A", "TD3-ER A", "TD3-ST B", "TD3-SR B", "TD3-ER B", "TD3-STEPD"]);
    let distill_log = std::fs::read_to_string(run_dir.join("student/distill.csv")).unwrap();
    assert!(
        distill_log.lines().skip(1).all(|l| l.split(',').nth(1).is_some_and(|r| r == "A" || r == "B")),
        "the student learns from the shaped teachers only:\n{distill_log}"
    );
}

#[test]
fn bad_run_inputs_are_named() {
    let dir = common::RunDir::new();
    let results = dir.path().to_str().unwrap();
    let err = |args: &[&str]| {
        let out = geonav().args(args).output().unwrap();
        assert!(!out.status.success());
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    assert!(err(&["run", "--preset", "smoke", "--results", results, "--transport", "carrier-pigeon"]).contains("carrier-pigeon"));
    assert!(err(&["run", "--preset", "smoke", "--results", results, "--name", "a/b"]).contains("a/b"));
    assert!(err(&["run", "--preset", "smoke", "--results", results, "--set", "system.actors_per_regoin=2"]).contains("actors_per_regoin"));
    let topo = dir.path().join("t.toml");
    std::fs::write(&topo, "[[process]]\nrole = \"actor\"\nregion = \"A\"\n").unwrap();
    assert!(err(&["run", "--preset", "smoke", "--results", results, "--topology", topo.to_str().unwrap()]).contains("no learner"));
    assert!(err(&["run", "--preset", "smoke", "--results", results, "--name", "nope", "--resume"]).contains("nope"));
}

#[test]
fn seeds_make_whole_runs_one_after_another_and_one_report_over_them() {
    let dir = common::RunDir::new();
    let results = dir.path().to_str().unwrap();
    let args = |extra: &[&'static str]| {
        let mut a = vec!["run", "--preset", "smoke", "--results", results, "--name", "sweep", "--seeds", "2", "--json"];
        a.extend_from_slice(&["--set", "system.regions=[\"A\", \"B\"]", "--set", "train.seed=5"]);
        a.extend_from_slice(extra);
        a
    };
    ok(geonav().args(args(&[])).output().unwrap());
    let parent = dir.path().join("sweep");
    for seed in [5, 6] {
        let run_dir = parent.join(format!("s{seed}"));
        check_complete(&run_dir, &["A", "B"], 1, 2000);
        let config = std::fs::read_to_string(run_dir.join("config.toml")).unwrap();
        assert!(config.contains(&format!("seed = {seed}\n")), "seed {seed} trained with its own seed:\n{config}");
        assert_eq!(json(&run_dir.join("run_summary.json"))["run"], format!("sweep-s{seed}"));
    }
    let aggregate = json(&parent.join("aggregate.json"));
    assert_eq!(aggregate["runs"].as_array().unwrap().len(), 2);
    assert!(parent.join("aggregate.md").exists());
    // Finished seeds are skipped on resume; without --resume the sweep is not overwritten.
    let out = ok(geonav().args(args(&["--resume"])).output().unwrap());
    assert_eq!(String::from_utf8_lossy(&out.stderr).matches("finished already").count(), 2);
    let out = geonav().args(args(&[])).output().unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("exists already"));
    let out = geonav().args(["run", "--preset", "smoke", "--results", results, "--seeds", "0"]).output().unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("--seeds"));
}
