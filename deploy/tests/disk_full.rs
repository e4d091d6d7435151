//! A full disk (a small tmpfs the test mounts and fills; needs root): `geonav train` stops
//! with an error naming the file and ENOSPC, leaves nothing half-written under a final name
//! and its previous checkpoint loadable, and `--resume` finishes the run once space is freed,
//! its logs holding every step once. `geonav distill` likewise, every round logged once; a
//! figure written onto a full disk is refused the same way.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::{geonav, ok, smoke_config};
use geonav_tests::small_disk::SmallDisk;

const TRAIN: [&str; 14] = [
    "--set",
    "td3.hidden=[32,32]",
    "--set",
    "td3.learning_starts=300",
    "--set",
    "td3.buffer_size=20000",
    "--set",
    "train.log_every=100",
    "--set",
    "train.checkpoint_every=300",
    "--set",
    "train.save_replay=true",
    "--set",
    "train.eval_every=0",
];

fn train(out: &Path, steps: u64, resume: bool) -> Output {
    let mut c = geonav();
    c.args(TRAIN)
        .args(["train", "--region", "B", "--steps", &steps.to_string(), "--seed", "5", "--eval-tasks", "0", "--json", "--out"])
        .arg(out);
    if resume {
        c.arg("--resume");
    }
    c.output().expect("geonav runs")
}

/// Every file under `dir`.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()) {
        if entry.is_dir() { out.extend(files(&entry)) } else { out.push(entry) }
    }
    out
}

fn size(path: &Path) -> u64 {
    std::fs::metadata(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).len()
}

/// A column of a CSV log, and whether every line of it is complete.
fn column(csv: &Path, name: &str) -> Vec<u64> {
    let text = std::fs::read_to_string(csv).unwrap();
    assert!(text.ends_with('\n'), "{} ends in a torn line", csv.display());
    let mut lines = text.lines();
    let i = lines.next().unwrap().split(',').position(|c| c == name).unwrap();
    lines.map(|l| l.split(',').nth(i).unwrap().parse().unwrap_or_else(|e| panic!("{}: {l:?}: {e}", csv.display()))).collect()
}

#[test]
fn a_full_disk_stops_training_cleanly_and_resume_finishes_the_run() {
    let Some(disk) = SmallDisk::for_test(64 << 20) else { return };
    let run = disk.path().join("run");
    ok(train(&run, 300, false));
    let ckpt = run.join("checkpoints/step-000000000300.safetensors");
    let replay = run.join("checkpoints/step-000000000300.replay.safetensors");
    let one_checkpoint = size(&ckpt) + size(&replay);

    // Room for the logs, not for another checkpoint and its replay.
    disk.fill(one_checkpoint / 2);
    let o = train(&run, 1200, true);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "training went on with a full disk:\n{err}");
    assert_eq!(err.matches("No space left on device").count(), 1, "the error does not say ENOSPC, once:\n{err}");
    assert!(err.contains(&run.join("checkpoints/step-000000000600").display().to_string()), "the error does not name the file:\n{err}");
    assert!(!err.contains("panicked"), "{err}");
    println!("a full disk stopped training with: {}", err.trim_end().lines().last().unwrap_or(""));
    let left = files(&run);
    assert!(!left.iter().any(|p| p.to_string_lossy().contains(".tmp.")), "a temp file was left: {left:?}");
    let checkpoints: Vec<PathBuf> = files(&run.join("checkpoints"));
    assert_eq!(checkpoints.len(), 2, "only the step-300 checkpoint and its replay: {checkpoints:?}");
    let eval = geonav().args(["eval", "--policy", run.to_str().unwrap(), "--suite", "B", "--tasks", "5", "--json"]).output().unwrap();
    ok(eval);

    // Space back: the run finishes from the step-300 checkpoint, with its saved replay.
    disk.free();
    let o = ok(train(&run, 1200, true));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["train"]["env_steps"], 1200);
    assert_eq!(report["train"]["updates"], 900, "updates from step 300 on (the replay was restored)");
    let steps = column(&run.join("progress.csv"), "global_step");
    assert!(steps.windows(2).all(|w| w[0] < w[1]), "progress.csv logs a step twice: {steps:?}");
    assert_eq!(steps.last(), Some(&1200));
    let episodes = column(&run.join("episodes.csv"), "episode");
    assert!(episodes.windows(2).all(|w| w[1] == w[0] + 1), "episodes.csv skips or repeats an episode: {episodes:?}");
}

#[test]
fn a_figure_onto_a_full_disk_is_refused_by_name_and_leaves_no_file() {
    let Some(disk) = SmallDisk::for_test(4 << 20) else { return };
    let log = disk.path().join("episodes.csv");
    let rows: String = (1..=500).map(|i| format!("{i},{},{},250,1\n", i * 250, -(i as f64) / 10.0)).collect();
    std::fs::write(&log, format!("episode,global_step,return,length,success\n{rows}")).unwrap();
    disk.fill(0);
    let png = disk.path().join("curves.png");
    let o = geonav().args(["plot", "curves"]).arg(&log).arg("--out").arg(&png).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "a figure was written onto a full disk");
    assert!(err.contains("No space left on device") || err.contains("os error 28"), "the error does not say ENOSPC:\n{err}");
    assert!(err.contains("curves.png"), "the error does not name the figure:\n{err}");
    assert!(!err.contains("panicked"), "{err}");
    println!("a full disk refused the figure with: {}", err.trim_end().lines().last().unwrap_or(""));
    let left: Vec<PathBuf> = files(disk.path());
    assert_eq!(left.len(), 2, "only the log and the filler: {left:?}");
    // With space, the same command writes it.
    disk.free();
    ok(geonav().args(["plot", "curves"]).arg(&log).arg("--out").arg(&png).output().unwrap());
    assert!(size(&png) > 10_000);
}

fn distill(teachers: &Path, student: &Path, rounds: u32, resume: bool) -> Output {
    let mut c = geonav();
    c.arg("--config").arg(smoke_config());
    for set in [format!("distill.max_rounds={rounds}"), format!("distill.patience={rounds}")] {
        c.args(["--set", &set]);
    }
    c.args(["distill", "--regions", "A,B", "--json", "--teachers"]).arg(teachers).arg("--out").arg(student);
    if resume {
        c.arg("--resume");
    }
    c.output().expect("geonav runs")
}

#[test]
fn a_full_disk_stops_distillation_cleanly_and_resume_finishes_it() {
    let Some(disk) = SmallDisk::for_test(256 << 20) else { return };
    let teachers = tempfile::tempdir().unwrap();
    common::train_smoke_teachers(teachers.path(), &["A", "B"]);
    let student = disk.path().join("student");
    ok(distill(teachers.path(), &student, 1, false));
    let checkpoints = student.join("checkpoints");
    let before = files(&checkpoints);
    let newest = before.iter().max().expect("a distillation checkpoint").clone();

    // Room for less than the next checkpoint (its datasets only grow).
    disk.fill(size(&newest) / 2);
    let o = distill(teachers.path(), &student, 3, true);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "distillation went on with a full disk:\n{err}");
    assert_eq!(err.matches("No space left on device").count(), 1, "the error does not say ENOSPC, once:\n{err}");
    assert!(err.contains(&checkpoints.display().to_string()), "the error does not name the file:\n{err}");
    assert!(!err.contains("panicked"), "{err}");
    println!("a full disk stopped distillation with: {}", err.trim_end().lines().last().unwrap_or(""));
    let left = files(&student);
    assert!(!left.iter().any(|p| p.to_string_lossy().contains(".tmp.")), "a temp file was left: {left:?}");
    assert_eq!(files(&checkpoints), before, "the checkpoints are what they were");

    disk.free();
    ok(distill(teachers.path(), &student, 3, true));
    let text = std::fs::read_to_string(student.join("distill.csv")).unwrap();
    let rows: Vec<(u32, String)> = text
        .lines()
        .skip(1)
        .map(|l| {
            let mut f = l.split(',');
            (f.next().unwrap().parse().unwrap(), f.next().unwrap().to_string())
        })
        .collect();
    let want: Vec<(u32, String)> = (0..3).flat_map(|r| ["A", "B"].map(|g| (r, g.to_string()))).collect();
    assert_eq!(rows, want, "every round of every region logged once:\n{text}");
}
