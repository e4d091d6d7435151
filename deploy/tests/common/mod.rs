//! Helpers shared by the integration tests that drive `geonav` as processes.
#![allow(dead_code)] // each test file uses its own subset

use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use serde_json::Value;

pub mod hosts;

/// A test's temporary directory (runs, process logs) that is kept when the test fails, with
/// its path printed, so a failure under load can be read afterwards; removed on success.
pub struct RunDir(Option<tempfile::TempDir>);

impl RunDir {
    pub fn new() -> Self {
        Self(Some(tempfile::tempdir().expect("a temporary directory")))
    }

    pub fn path(&self) -> &Path {
        self.0.as_ref().expect("present until dropped").path()
    }
}

impl Drop for RunDir {
    fn drop(&mut self) {
        if std::thread::panicking()
            && let Some(dir) = self.0.take()
        {
            eprintln!("test failed: its run directory and every process log are kept in {}", dir.keep().display());
        }
    }
}

/// The built `geonav` binary, without the caller's RUST_LOG.
pub fn geonav() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_geonav"));
    c.env_remove("RUST_LOG");
    c
}

/// Asserts success, showing stderr and stdout otherwise.
pub fn ok(out: Output) -> Output {
    assert!(out.status.success(), "geonav failed: {}\n{}", String::from_utf8_lossy(&out.stderr), String::from_utf8_lossy(&out.stdout));
    out
}

/// A JSON file that must exist.
pub fn json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

/// A JSON file that may not exist (yet), or be mid-rewrite.
pub fn try_json(path: &Path) -> Option<Value> {
    serde_json::from_slice(&std::fs::read(path).ok()?).ok()
}

/// The value of field `name` in one line of a process's log (`name=value`, up to the next space;
/// a string keeps its quotes).
pub fn log_field(line: &str, name: &str) -> String {
    let key = format!(" {name}=");
    let at = line.find(&key).unwrap_or_else(|| panic!("no {name} in: {line}")) + key.len();
    line[at..].split(' ').next().unwrap().to_string()
}

/// The last JSON line a process printed into its log (its summary).
pub fn last_json_line(log: &Path) -> Value {
    let text = std::fs::read_to_string(log).unwrap_or_else(|e| panic!("{}: {e}", log.display()));
    let line = text.lines().rev().find(|l| l.starts_with('{')).unwrap_or_else(|| panic!("no summary in {}:\n{text}", log.display()));
    serde_json::from_str(line).unwrap()
}

/// Waits until `f` holds, or panics naming `what` after `limit`.
pub fn wait_for(limit: Duration, what: &str, mut f: impl FnMut() -> bool) {
    let deadline = Instant::now() + limit;
    while !f() {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The pid the supervisor recorded for `process` in `processes.json`, if any.
pub fn pid_of(run_dir: &Path, process: &str) -> Option<u64> {
    try_json(&run_dir.join("processes.json")).and_then(|v| v[process].as_u64())
}

/// Milliseconds from now (just after a kill of `process`, pid `old`) until the supervisor has
/// started it again (a new pid in `processes.json`); fails after 30 s.
pub fn restart_ms(run_dir: &Path, process: &str, old: u64) -> u64 {
    let t = Instant::now();
    wait_for(Duration::from_secs(30), &format!("the supervisor to restart {process}"), || {
        pid_of(run_dir, process).is_some_and(|p| p != old)
    });
    t.elapsed().as_millis() as u64
}

/// The smoke preset's resolved config (its layers: the tuned setting, then the preset), as a
/// file that `--config` takes.
pub fn smoke_config() -> std::path::PathBuf {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("smoke-{}.toml", std::process::id()));
    if !path.exists() {
        let config = geonav_common::config::ConfigSource::default()
            .load_over(&geonav_system::presets::Preset::Smoke.layers())
            .expect("the smoke preset loads");
        let tmp = path.with_extension(format!("tmp.{:?}", std::thread::current().id()).replace(['(', ')'], ""));
        std::fs::write(&tmp, config.to_toml()).expect("writing the smoke config");
        std::fs::rename(&tmp, &path).expect("renaming the smoke config into place");
    }
    path
}

/// Trains a smoke-preset teacher of each region into `dir/<region>` (1500 env steps each), as
/// a distillation needs them.
pub fn train_smoke_teachers(dir: &Path, regions: &[&str]) {
    for region in regions {
        let mut c = geonav();
        c.arg("--config").arg(smoke_config()).args([
            "train",
            "--region",
            region,
            "--steps",
            "1500",
            "--eval-tasks",
            "0",
            "--json",
            "--out",
        ]);
        ok(c.arg(dir.join(region)).output().unwrap());
    }
}
