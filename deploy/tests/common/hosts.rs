//! Helpers of the tests that run `geonav up` on several hosts of a [`Lab`] (network
//! namespaces on a bridge): a topology of learner A on h1 and an actor of A on each of h2
//! and h3, `geonav up` inside a host, its end, and every host's logs for a failure message.

use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};

use geonav_tests::netns::Lab;
use serde_json::Value;

use super::try_json;

/// A topology: learner A on h1, one actor of A on each of h2 and h3; `sets` are per-host
/// config overrides, `extra` more tables (a `[router]`).
pub fn topology(lab: &Lab, dir: &Path, sets: &[(&str, Vec<String>)], extra: &str) -> PathBuf {
    let mut text = String::from("transport = \"zenoh\"\n");
    text += extra;
    for h in &lab.hosts {
        text += &format!("[hosts.{}]\naddress = \"{}\"\n", h.name, h.address);
        if let Some((_, set)) = sets.iter().find(|(n, _)| *n == h.name) {
            let quoted: Vec<String> = set.iter().map(|s| format!("{s:?}")).collect();
            text += &format!("set = [{}]\n", quoted.join(", "));
        }
    }
    text += "[[process]]\nrole = \"learner\"\nregion = \"A\"\nhost = \"h1\"\n";
    for h in ["h2", "h3"] {
        text += &format!("[[process]]\nrole = \"actor\"\nregion = \"A\"\nhost = \"{h}\"\n");
    }
    let path = dir.join("three-hosts.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// `geonav up` for `host`, inside its namespace, writing into `<dir>/<host>/`.
pub fn up(lab: &Lab, dir: &Path, topology: &Path, host: &str, total: u64) -> Child {
    let mut c = lab.command(host, env!("CARGO_BIN_EXE_geonav"));
    c.env_remove("RUST_LOG");
    c.args(["up", "--topology", topology.to_str().unwrap(), "--host", host, "--preset", "smoke", "--json"]);
    c.args(["--results", dir.join(host).to_str().unwrap()]);
    c.args([
        "--set",
        &format!("train.total_timesteps={total}"),
        "--set",
        "system.regions=[\"A\"]",
        "--set",
        "transport.zenoh.base_port=7500",
    ]);
    c.stdout(Stdio::piped()).stderr(Stdio::piped());
    c.spawn().unwrap()
}

pub fn env_steps(run_dir: &Path) -> u64 {
    learner_status(run_dir).map_or(0, |s| s["env_steps"].as_u64().unwrap_or(0))
}

pub fn learner_status(run_dir: &Path) -> Option<Value> {
    try_json(&run_dir.join("A/status.json"))
}

/// The tail of every log of every host under `dir` (for a failure message).
pub fn logs(dir: &Path) -> String {
    let mut out = String::new();
    for host in ["h1", "h2", "h3"] {
        let Ok(entries) = std::fs::read_dir(dir.join(host).join("three-hosts/logs")) else { continue };
        for e in entries.flatten() {
            let text = std::fs::read_to_string(e.path()).unwrap_or_default();
            let lines: Vec<&str> = text.lines().collect();
            out += &format!("== {host}/{}\n{}\n", e.file_name().to_string_lossy(), lines[lines.len().saturating_sub(15)..].join("\n"));
        }
    }
    out
}

pub fn finish(mut child: Child, host: &str) -> Value {
    let status = child.wait().unwrap();
    let mut out = String::new();
    let mut err = String::new();
    use std::io::Read;
    child.stdout.take().unwrap().read_to_string(&mut out).unwrap();
    child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert!(status.success(), "geonav up --host {host} failed: {err}\n{out}");
    serde_json::from_str(out.lines().last().unwrap_or("")).unwrap_or_else(|e| panic!("{host}: {e}: {out}"))
}
