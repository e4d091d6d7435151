//! The deploy artifacts are checked, not claimed: the systemd units with `systemd-analyze
//! verify`, the Kubernetes manifests against the API schemas with `kubernetes-validate`
//! (installed by `scripts/install-deps`), and the config and topology inside the ConfigMap
//! and the example topologies by `geonav up --dry-run` on every host they name.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn run(c: &mut Command) -> (bool, String) {
    let out = c.output().unwrap_or_else(|e| panic!("{c:?}: {e} (scripts/install-deps installs the checkers)"));
    (out.status.success(), format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr)))
}

#[test]
fn the_systemd_units_verify() {
    let dir = tempfile::tempdir().unwrap();
    // The units name installed paths; verify checks that ExecStart is executable, so the
    // test points them at the built binary (and zenohd, not built here, at /bin/true).
    for (unit, instance) in [("geonav-up@.service", "geonav-up@trainer.service"), ("geonav-zenohd.service", "geonav-zenohd.service")] {
        let text = std::fs::read_to_string(repo().join("deploy/systemd").join(unit)).unwrap();
        let text = text.replace("/usr/local/bin/geonav", env!("CARGO_BIN_EXE_geonav")).replace("/usr/local/bin/zenohd", "/bin/true");
        std::fs::write(dir.path().join(instance), text).unwrap();
        let (ok, out) = run(Command::new("systemd-analyze").arg("verify").arg(dir.path().join(instance)));
        assert!(ok && out.trim().is_empty(), "{unit}: {out}");
    }
}

fn kubernetes_validate() -> PathBuf {
    let home = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(std::env::var_os("HOME").expect("HOME")).join(".cache"));
    let cached = home.join("geonav/tools/bin/kubernetes-validate");
    if cached.exists() { cached } else { PathBuf::from("kubernetes-validate") }
}

#[test]
fn the_kubernetes_manifests_validate_against_the_api_schemas() {
    let manifest = repo().join("deploy/k8s/geonav.yaml");
    let (ok, out) = run(Command::new(kubernetes_validate()).args(["--strict", "--quiet"]).arg(&manifest));
    assert!(ok, "{out}");
    // The checker refuses what it should: a misspelt field.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.yaml");
    std::fs::write(&bad, std::fs::read_to_string(&manifest).unwrap().replace("serviceName: trainer", "servicename: trainer")).unwrap();
    assert!(!run(Command::new(kubernetes_validate()).args(["--strict", "--quiet"]).arg(&bad)).0);
}

/// The text of a `key: |` block of the ConfigMap (indented by four spaces).
fn configmap_file(manifest: &str, key: &str) -> String {
    let start = manifest.find(&format!("  {key}: |\n")).unwrap_or_else(|| panic!("no {key} in the ConfigMap")) + key.len() + 6;
    manifest[start..]
        .lines()
        .take_while(|l| l.starts_with("    ") || l.is_empty())
        .map(|l| l.get(4..).unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

fn dry_run(config: Option<&Path>, topology: &Path, host: &str) -> String {
    let mut c = Command::new(env!("CARGO_BIN_EXE_geonav"));
    if let Some(cfg) = config {
        c.arg("--config").arg(cfg);
    }
    c.args(["up", "--dry-run", "--host", host, "--topology"]).arg(topology);
    let (ok, out) = run(&mut c);
    assert!(ok, "{} --host {host}: {out}", topology.display());
    out
}

#[test]
fn the_configmap_and_the_example_topologies_start_the_right_processes_on_every_host() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = std::fs::read_to_string(repo().join("deploy/k8s/geonav.yaml")).unwrap();
    let (config, topology) = (dir.path().join("config.toml"), dir.path().join("topology.toml"));
    std::fs::write(&config, configmap_file(&manifest, "config.toml")).unwrap();
    std::fs::write(&topology, configmap_file(&manifest, "topology.toml")).unwrap();
    let trainer = dry_run(Some(&config), &topology, "trainer");
    assert_eq!(trainer.lines().filter(|l| l.starts_with("learner-")).count(), 4, "{trainer}");
    assert!(trainer.contains("transport.zenoh.listen=[\"quic/trainer.geonav.svc.cluster.local:7450\"]"), "{trainer}");
    for pod in ["actors-a-0", "actors-d-1"] {
        let out = dry_run(Some(&config), &topology, pod);
        assert_eq!(out.lines().count(), 1, "{out}");
        assert!(out.contains("connect=[\"quic/trainer.geonav.svc.cluster.local:745"), "{out}");
    }
    let examples = repo().join("deploy/topologies");
    assert_eq!(dry_run(None, &examples.join("one-machine.toml"), "localhost").lines().count(), 8);
    let rollout = dry_run(None, &examples.join("three-hosts.toml"), "rollout-1");
    assert_eq!(rollout.lines().count(), 8, "{rollout}");
    let routed = dry_run(None, &examples.join("three-hosts-router.toml"), "trainer");
    assert!(routed.lines().next().is_some_and(|l| l.starts_with("router: geonav") && l.contains("mode=\"router\"")), "{routed}");
}
