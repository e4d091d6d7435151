//! The workspace's dependency rule, checked on `cargo metadata`: a role crate (actor, learner,
//! distiller, baselines, report) depends only on `geonav-common`, `geonav-transport` and
//! external crates; a role meets another role only through messages and files. `deploy`
//! (the `geonav` binary) is the only crate that knows every role. The Python binding
//! (`geonav-python`) wraps `geonav-common` alone: what Python gets is the env, the field,
//! evaluation and policy files, never a role's internals.

use std::collections::BTreeMap;
use std::process::Command;

use serde_json::Value;

const ROLES: [&str; 5] = ["geonav-actor", "geonav-learner", "geonav-distiller", "geonav-baselines", "geonav-report"];
const BASE: [&str; 2] = ["geonav-common", "geonav-transport"];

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

#[test]
fn no_role_crate_depends_on_another_and_deploy_knows_every_role() {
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
    let python = graph.get("geonav-python").expect("geonav-python is in the workspace");
    assert_eq!(python, &vec!["geonav-common".to_string()], "the Python binding depends on {python:?}");
    let deploy = &graph["geonav"];
    for role in ROLES {
        assert!(deploy.iter().any(|d| d == role), "deploy does not depend on {role}: {deploy:?}");
    }
}
