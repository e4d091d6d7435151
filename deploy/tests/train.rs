//! `geonav train` end to end with a tiny budget: its outputs, `--resume`, `eval` of the
//! checkpoint, and `plot curves`.

use std::path::Path;
use std::process::{Command, Output};

fn geonav(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_geonav")).args(args).output().expect("geonav runs")
}

fn ok(out: Output) -> Output {
    assert!(out.status.success(), "geonav failed: {}", String::from_utf8_lossy(&out.stderr));
    out
}

const TINY: [&str; 8] = [
    "--set",
    "td3.hidden=[32,32]",
    "--set",
    "td3.learning_starts=300",
    "--set",
    "train.log_every=100",
    "--set",
    "train.checkpoint_every=300",
];

fn last_row(csv: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(csv).unwrap();
    text.lines().last().unwrap().split(',').map(String::from).collect()
}

#[test]
fn train_writes_its_outputs_resumes_and_its_checkpoint_evaluates() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let out_s = out.to_str().unwrap();
    let mut args = vec![
        "train",
        "--region",
        "B",
        "--reward",
        "extrinsic",
        "--steps",
        "600",
        "--seed",
        "4",
        "--out",
        out_s,
        "--eval-tasks",
        "20",
        "--json",
    ];
    args.extend(TINY);
    let o = ok(geonav(&args));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["train"]["env_steps"], 600);
    // Updates start once `learning_starts` (300) transitions are in: 600 - 300.
    assert_eq!(report["train"]["updates"], 300);
    assert_eq!(report["eval"]["tasks"], 20);

    let header = std::fs::read_to_string(out.join("progress.csv")).unwrap().lines().next().unwrap().to_string();
    assert_eq!(
        header,
        "global_step,updates,episodes,charts/episodic_return,charts/success_rate,losses/qf1_loss,losses/qf2_loss,losses/actor_loss,charts/SPS,eval/sr,eval/spl"
    );
    for f in [
        "config.toml",
        "episodes.csv",
        "summary.json",
        "train_report.json",
        "reward_curve.png",
        "checkpoints/step-000000000600.safetensors",
        "checkpoints/step-000000000300.safetensors",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(config.contains("mode = \"extrinsic\""), "{config}");

    // Resume to 1200 steps: counters continue from the checkpoint.
    let mut args = vec![
        "train",
        "--region",
        "B",
        "--reward",
        "extrinsic",
        "--steps",
        "1200",
        "--seed",
        "4",
        "--out",
        out_s,
        "--resume",
        "--eval-tasks",
        "0",
        "--json",
    ];
    args.extend(TINY);
    let o = ok(geonav(&args));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["train"]["env_steps"], 1200);
    // Without a saved replay buffer, 300 steps refill it before updates resume: 300 + 300.
    assert_eq!(report["train"]["updates"], 600);
    let row = last_row(&out.join("progress.csv"));
    assert_eq!((row[0].as_str(), row[1].as_str()), ("1200", "600"));

    // The checkpoint evaluates with the standard keys.
    let o = ok(geonav(&["eval", "--policy", out_s, "--suite", "B", "--tasks", "30", "--json"]));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["tasks"], 30);
    assert!(v["sr_permille"].as_f64().is_some() && v["ne_km"].as_f64().is_some());

    // A missing checkpoint is a clean error.
    let o = geonav(&["eval", "--policy", dir.path().join("nothing").to_str().unwrap(), "--suite", "B"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown policy"));

    // Curves of several runs overlay.
    let png = dir.path().join("curves.png");
    ok(geonav(&["plot", "curves", out_s, out.join("episodes.csv").to_str().unwrap(), "--out", png.to_str().unwrap()]));
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
}

#[test]
fn resuming_without_a_checkpoint_is_a_clean_error() {
    let dir = tempfile::tempdir().unwrap();
    let o = geonav(&["train", "--region", "A", "--steps", "10", "--out", dir.path().to_str().unwrap(), "--resume"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no usable checkpoint"), "{err}");
    assert!(!err.contains("panicked"));
}

/// `train.eval_every`: evaluations are logged in `progress.csv`, `best.json` records the best
/// logged one, `best.safetensors` is a loadable policy, and a resume keeps the record.
#[test]
fn train_evaluates_on_schedule_and_keeps_the_best_policy() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let out_s = out.to_str().unwrap();
    let eval = ["--set", "train.eval_every=100", "--set", "train.eval_tasks=10"];
    let mut args = vec!["train", "--region", "A", "--steps", "800", "--seed", "2", "--out", out_s, "--eval-tasks", "10", "--json"];
    args.extend(TINY);
    args.extend(eval);
    let o = ok(geonav(&args));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();

    // Rows at 300 (the warm-up's end, before any update), 400, ... 800 carry an evaluation.
    let text = std::fs::read_to_string(out.join("progress.csv")).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let evals: Vec<(u64, f64, f64)> =
        rows.iter().filter(|r| !r[9].is_empty()).map(|r| (r[0].parse().unwrap(), r[9].parse().unwrap(), r[10].parse().unwrap())).collect();
    assert_eq!(evals.iter().map(|e| e.0).collect::<Vec<_>>(), [300, 400, 500, 600, 700, 800], "{text}");
    let best = evals.iter().fold(evals[0], |b, e| if (e.2, e.1) > (b.2, b.1) { *e } else { b });
    let record: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("best.json")).unwrap()).unwrap();
    assert_eq!(record["env_steps"], best.0, "best.json is the best logged evaluation: {record} vs {evals:?}");
    assert!((record["spl_permille"].as_f64().unwrap() - best.2).abs() < 0.06);
    assert_eq!(report["train"]["best"]["env_steps"], best.0);
    let best_file = out.join("best.safetensors");
    let o = ok(geonav(&["eval", "--policy", best_file.to_str().unwrap(), "--suite", "A", "--tasks", "5", "--json"]));
    assert_eq!(serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()["tasks"], 5);

    // Resumed, the record stands unless a later evaluation beats it.
    let mut args =
        vec!["train", "--region", "A", "--steps", "900", "--seed", "2", "--out", out_s, "--resume", "--eval-tasks", "0", "--json"];
    args.extend(TINY);
    args.extend(eval);
    let o = ok(geonav(&args));
    let resumed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let after = &resumed["train"]["best"];
    let kept = after["env_steps"] == best.0;
    assert!(kept || after["spl_permille"].as_f64().unwrap() > best.2 - 0.06, "{after}");
}
