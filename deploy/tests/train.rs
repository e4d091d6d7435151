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
        "global_step,updates,episodes,charts/episodic_return,charts/success_rate,losses/qf1_loss,losses/qf2_loss,losses/actor_loss,charts/SPS"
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
