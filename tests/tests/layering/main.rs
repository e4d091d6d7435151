//! The workspace's dependency rule, checked on `cargo metadata`, in layers:
//! - base: `geonav-common`, and `geonav-transport` on it;
//! - roles (actor, learner, distiller, baselines): the base and external crates only; a role
//!   meets another role only through messages and files;
//! - `geonav-report` (evaluation, the report, figures): the base, plus the roles whose
//!   policies it scores (baselines, the learner's serial core), never the transport;
//! - `geonav-system` (supervisor, runs, topologies, chaos): every role and the report;
//! - `geonav-bench`: the system and what it measures;
//! - front ends: `geonav` (the binary, the only crate that knows every library) and
//!   `geonav-python`, which wraps `geonav-common` and the learner's serial core (without its
//!   default feature, so no transport): what Python gets is the env, the field, evaluation,
//!   policy files and `geonav.train`, never the distributed system's internals.
//!
//! No library depends on a front end or on a layer above its own.

use std::collections::BTreeMap;
use std::process::Command;

use serde_json::Value;

const ROLES: [&str; 4] = ["geonav-actor", "geonav-learner", "geonav-distiller", "geonav-baselines"];
const BASE: [&str; 2] = ["geonav-common", "geonav-transport"];
const LIBRARIES: [&str; 3] = ["geonav-report", "geonav-system", "geonav-bench"];

/// What each library above the roles may depend on.
fn allowed(library: &str) -> Vec<&'static str> {
    match library {
        "geonav-report" => vec!["geonav-common", "geonav-baselines", "geonav-learner"],
        "geonav-system" => [&BASE[..], &ROLES[..], &["geonav-report"]].concat(),
        "geonav-bench" => [&BASE[..], &["geonav-learner", "geonav-report", "geonav-system"]].concat(),
        other => panic!("no rule for {other}"),
    }
}

/// Each workspace crate and the workspace crates it depends on (normal and build
/// dependencies; tests may use helpers).
fn workspace_graph() -> BTreeMap<String, Vec<String>> {
    let out = Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1", "--no-deps", "--offline"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(out.status.success(), "cargo metadata failed: {}", String::from_utf8_lossy(&out.stderr));
    let meta: Value = serde_json::from_slice(&out.stdout).expect("cargo metadata prints JSON");
    let packages = meta["packages"].as_array().expect("packages");
    let ours: Vec<&str> = packages.iter().filter_map(|p| p["name"].as_str()).collect();
    packages
        .iter()
        .map(|p| {
            let deps = p["dependencies"]
                .as_array()
                .into_iter()
                .flatten()
                .filter(|d| d["kind"].as_str() != Some("dev"))
                .filter_map(|d| d["name"].as_str())
                .filter(|name| ours.contains(name))
                .map(str::to_string)
                .collect();
            (p["name"].as_str().unwrap().to_string(), deps)
        })
        .collect()
}

/// Whether `package` asks for the learner's default features (`None`: no such dependency).
fn learner_default_features_of(package: &str) -> Option<bool> {
    let out = Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1", "--no-deps", "--offline"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    let meta: Value = serde_json::from_slice(&out.stdout).expect("cargo metadata prints JSON");
    let p = meta["packages"].as_array()?.iter().find(|p| p["name"] == package)?;
    let d = p["dependencies"].as_array()?.iter().find(|d| d["name"] == "geonav-learner")?;
    d["uses_default_features"].as_bool()
}

#[test]
fn no_role_crate_depends_on_another_each_library_keeps_to_its_layer_and_deploy_knows_every_library() {
    let graph = workspace_graph();
    for role in ROLES {
        let deps = graph.get(role).unwrap_or_else(|| panic!("{role} is not in the workspace: {graph:?}"));
        let wrong: Vec<&String> = deps.iter().filter(|d| !BASE.contains(&d.as_str())).collect();
        assert!(wrong.is_empty(), "{role} depends on {wrong:?}; a role may depend only on {BASE:?}");
    }
    for base in BASE {
        let deps = &graph[base];
        assert!(deps.iter().all(|d| d == "geonav-common"), "{base} depends on {deps:?}");
    }
    for library in LIBRARIES {
        let deps = graph.get(library).unwrap_or_else(|| panic!("{library} is not in the workspace: {graph:?}"));
        let ok = allowed(library);
        let wrong: Vec<&String> = deps.iter().filter(|d| !ok.contains(&d.as_str())).collect();
        assert!(wrong.is_empty(), "{library} depends on {wrong:?}; it may depend only on {ok:?}");
    }
    let python = graph.get("geonav-python").expect("geonav-python is in the workspace");
    assert_eq!(python, &vec!["geonav-common".to_string(), "geonav-learner".to_string()], "the Python binding depends on {python:?}");
    assert_eq!(
        learner_default_features_of("geonav-python"),
        Some(false),
        "the Python binding must take the learner without its default feature (the transport)"
    );
    // The binary reaches every library, directly or through another.
    let mut reached: Vec<String> = graph["geonav"].clone();
    let mut i = 0;
    while i < reached.len() {
        for d in graph.get(&reached[i]).into_iter().flatten() {
            if !reached.contains(d) {
                reached.push(d.clone());
            }
        }
        i += 1;
    }
    for crate_ in ROLES.iter().chain(&LIBRARIES) {
        assert!(reached.iter().any(|d| d == crate_), "the geonav binary does not reach {crate_}: {reached:?}");
    }
    for (name, deps) in &graph {
        assert!(!deps.iter().any(|d| d == "geonav"), "{name} depends on the binary crate geonav");
    }
}
