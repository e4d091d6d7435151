//! The `geonav` command as a user runs it: JSON contracts, figures, and one-line errors with a
//! non-zero exit for bad input (never a panic).

use std::process::{Command, Output};

fn geonav(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_geonav")).args(args).output().expect("geonav runs")
}

fn stdout_json(out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "geonav failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

/// Asserts a clean failure: non-zero exit, no panic, one `error:` line naming `needle`.
fn assert_clean_error(out: &Output, needle: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "expected failure, got success; stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error")).collect();
    assert_eq!(errors.len(), 1, "expected one error line: {stderr}");
    assert!(errors[0].contains(needle), "error line {:?} does not name {needle:?}", errors[0]);
}

#[test]
fn field_json_has_the_documented_keys_and_reference_values() {
    // Reference (ppigrf 2.1.0, IGRF-14, geodetic): the first row of the committed vectors.
    let v = stdout_json(&geonav(&["field", "--lon", "116.831795", "--lat", "-19.990760", "--json"]));
    let want = [
        ("x_nt", 32202.9686),
        ("y_nt", 507.6787),
        ("z_nt", -40316.3798),
        ("h_nt", 32206.9701),
        ("f_nt", 51601.3508),
        ("d_deg", 0.903191),
        ("i_deg", -51.380192),
    ];
    for (key, value) in want {
        let got = v[key].as_f64().unwrap_or_else(|| panic!("key {key} missing in {v}"));
        let tol = if key.ends_with("deg") { 0.05 } else { 10.0 };
        assert!((got - value).abs() < tol, "{key}: {got} vs {value}");
    }
    assert_eq!(v.as_object().unwrap().len(), 7);
}

#[test]
fn eval_oracle_json_has_the_documented_keys() {
    let v = stdout_json(&geonav(&["eval", "--policy", "oracle", "--suite", "unknown", "--tasks", "200", "--seed", "3", "--json"]));
    for key in ["suite", "policy", "tasks", "sr_permille", "spl_permille", "heading_mae_deg", "heading_rmse_deg", "tnt_steps", "ne_km"] {
        assert!(v.get(key).is_some(), "key {key} missing in {v}");
    }
    assert_eq!(v["suite"], "unknown");
    assert_eq!(v["policy"], "oracle");
    assert_eq!(v["tasks"], 200);
    assert!(v["sr_permille"].as_f64().unwrap() >= 990.0);
}

#[test]
fn eval_episodes_writes_each_task_once_and_agrees_with_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("episodes.jsonl");
    let args = ["eval", "--policy", "parallel", "--suite", "unknown", "--tasks", "60", "--seed", "3", "--set", "world.level=L2", "--json"];
    let plain = stdout_json(&geonav(&args));
    let v = stdout_json(&geonav(&[&args[..], &["--episodes", file.to_str().unwrap()]].concat()));
    assert_eq!(v, plain, "--episodes changes nothing of the summary");
    let text = std::fs::read_to_string(&file).unwrap();
    let lines: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).expect("one JSON object a line")).collect();
    assert_eq!(lines.len(), 60);
    for (i, line) in lines.iter().enumerate() {
        assert_eq!(line["task"], i, "{line}");
        for key in ["start", "goal", "end", "straight_km", "outcome", "success", "spl", "tnt_steps", "ne_km", "path_km"] {
            assert!(line.get(key).is_some(), "key {key} missing in {line}");
        }
        assert!(line["start"]["lon"].is_f64() && line["goal"]["lat"].is_f64(), "{line}");
        // Where the vehicle ended is NE away from the goal (great circle, the env's radius).
        let at = |p: &serde_json::Value| serde_json::from_value::<geonav_common::geo::LonLat>(p.clone()).unwrap();
        let km = geonav_common::geo::distance_km(at(&line["end"]), at(&line["goal"]), geonav_common::geo::EARTH_RADIUS_KM);
        let ne = line["ne_km"].as_f64().unwrap();
        assert!((km - ne).abs() < 1e-6 * ne.max(1.0), "end {km} km from the goal, NE {ne}: {line}");
    }
    let successes = lines.iter().filter(|l| l["success"] == true).count();
    assert_eq!(successes as u64, v["outcomes"]["success"].as_u64().unwrap());
    assert!(successes < 60, "at L2 some of 60 tasks fail, so the lines tell tasks apart: {successes}");
    let nowhere = dir.path().join("no/such/dir/episodes.jsonl");
    assert_clean_error(
        &geonav(&["eval", "--policy", "oracle", "--suite", "A", "--tasks", "5", "--episodes", nowhere.to_str().unwrap()]),
        "--episodes",
    );
}

#[test]
fn field_basins_counts_traps_in_the_anomalies_and_none_without() {
    let basins = |level: &str| {
        stdout_json(&geonav(&[
            "field",
            "basins",
            "--suite",
            "unknown",
            "--tasks",
            "40",
            "--seed",
            "3",
            "--set",
            &format!("world.level={level}"),
            "--json",
        ]))
    };
    let (ideal, l2) = (basins("L0"), basins("L2"));
    for key in ["success_km2", "goal_island_km2", "success_islands", "traps", "descent_km2", "descent_share"] {
        assert!(l2[key]["median"].is_f64(), "key {key} missing in {l2}");
    }
    assert_eq!(l2["tasks"], 40);
    let mean = |v: &serde_json::Value, key: &str| v[key]["mean"].as_f64().unwrap();
    assert!(mean(&l2, "traps") > mean(&ideal, "traps") + 0.3, "L2 {l2} against L0 {ideal}");
    assert!(mean(&l2, "descent_share") < mean(&ideal, "descent_share") - 0.1, "L2 {l2} against L0 {ideal}");
    assert_clean_error(&geonav(&["field", "basins", "--radius-km", "0"]), "--radius-km");
}

#[test]
fn eval_hands_over_from_one_policy_to_another_and_names_both() {
    let v = stdout_json(&geonav(&["eval", "--policy", "parallel>oracle", "--suite", "unknown", "--tasks", "50", "--seed", "3", "--json"]));
    assert_eq!(v["policy"], "parallel>oracle");
    assert!(v["sr_permille"].as_f64().unwrap() >= 900.0, "{v}");
    assert_clean_error(&geonav(&["eval", "--policy", "parallel>nobody", "--suite", "A"]), "unknown policy \"nobody\"");
    // Keys in a name are that policy's: a tiny trust region takes more, shorter steps.
    let steps = |policy: &str| {
        let v = stdout_json(&geonav(&["eval", "--policy", policy, "--suite", "unknown", "--tasks", "50", "--seed", "3", "--json"]));
        v["tnt_steps"].as_f64().unwrap()
    };
    assert!(steps("parallel{parallel_trust=0.03}>oracle") > steps("parallel>oracle") + 5.0);
    // The stall test is the first policy's, with its keys: one that cannot fire keeps it alone.
    let scores = |policy: &str| {
        let v = stdout_json(&geonav(&[
            "eval",
            "--policy",
            policy,
            "--suite",
            "unknown",
            "--tasks",
            "50",
            "--seed",
            "3",
            "--set",
            "world.level=\"L2\"",
            "--json",
        ]));
        [v["sr_permille"].as_f64().unwrap(), v["spl_permille"].as_f64().unwrap(), v["tnt_steps"].as_f64().unwrap()]
    };
    assert_eq!(scores("parallel{parallel_search_stall_steps=1000}>oracle"), scores("parallel"));
    assert_ne!(scores("parallel>oracle"), scores("parallel"), "at L2 the descent stalls on some of these tasks");
    assert_clean_error(&geonav(&["eval", "--policy", "parallel{parallel_trusst=0.03}", "--suite", "A"]), "parallel_trusst");
    assert_clean_error(&geonav(&["eval", "--policy", "parallel{parallel_trust=-1.0}>oracle", "--suite", "A"]), "parallel_trust");
}

#[test]
fn observe_shows_long_tasks_leave_the_training_range_of_the_log_gap_and_the_cap_holds_them() {
    let log_gap = |suite: &str, extra: &[&str]| {
        let mut args = vec![
            "observe",
            "--suite",
            suite,
            "--tasks",
            "300",
            "--seed",
            "11",
            "--json",
            "--set",
            "observation.mode=\"direction_heading\"",
        ];
        args.extend_from_slice(extra);
        let v = stdout_json(&geonav(&args));
        assert_eq!(v["values"].as_array().unwrap().len(), 9, "{v}");
        let q = &v["values"][6]["quantiles"];
        (q[2][1].as_f64().unwrap(), q[5][1].as_f64().unwrap())
    };
    let (_, max_a) = log_gap("A", &[]);
    let (median_long, _) = log_gap("long", &[]);
    assert!(median_long > max_a + 1.0, "200-500 km goals look farther than any 30-50 km one: {median_long} vs {max_a}");
    let (median_capped, max_capped) = log_gap("long", &["--set", "observation.log_gap_max=1.25"]);
    assert!(median_capped == 1.25 && max_capped == 1.25, "{median_capped} {max_capped}");
}

#[test]
fn bench_env_reports_steps_per_second() {
    let v = stdout_json(&geonav(&["bench", "env", "--steps", "20000", "--no-build", "--json"]));
    assert!(v["env_steps_per_s"].as_f64().unwrap() > 0.0);
    assert!(v["episodes"].as_u64().unwrap() > 0);
}

#[test]
fn bench_env_beside_the_ideal_world_times_both_in_turn() {
    let rounds = |level: &str| {
        let v = stdout_json(&geonav(&["bench", "env", "--steps", "3000", "--no-build", "--json", "--beside-ideal", "2", "--set", level]));
        assert_eq!(v["grid_crust"].as_bool().unwrap(), level.contains("L2"), "{v}");
        let b = &v["beside_ideal"];
        let (min, median, max) = (b["share_min"].as_f64().unwrap(), b["share_median"].as_f64().unwrap(), b["share_max"].as_f64().unwrap());
        assert!(0.0 < min && min <= median && median <= max, "{b}");
        let rounds = b["rounds"].as_array().unwrap().clone();
        assert_eq!(rounds.len(), 2, "{b}");
        rounds.iter().map(|r| (r["episodes"].as_u64().unwrap(), r["ideal_episodes"].as_u64().unwrap())).collect::<Vec<_>>()
    };
    // The ideal world of an ideal config is that world: the same seeded steps end the same
    // episodes. Beside L2 it is another world, whose vehicle the same actions move elsewhere.
    assert!(rounds("world.level=\"L0\"").iter().all(|(own, ideal)| own == ideal));
    assert!(rounds("world.level=\"L2\"").iter().all(|(own, ideal)| own != ideal));
    assert_clean_error(&geonav(&["bench", "env", "--steps", "10", "--no-build", "--beside-ideal", "0"]), "--beside-ideal");
}

#[test]
fn bench_reading_times_each_part_of_a_disturbed_reading() {
    let v = stdout_json(&geonav(&["bench", "reading", "--calls", "2000", "--json", "--set", "world.level=\"L2\""]));
    let parts: Vec<&str> = v["parts"].as_array().unwrap().iter().map(|p| p["part"].as_str().unwrap()).collect();
    for part in ["sq_time_terms", "sq_field", "sq_field_one_place", "storm_time", "storm_place", "noise", "components_and_back", "read"] {
        assert!(parts.contains(&part), "{part} missing from {parts:?}");
    }
    assert!(v["parts"].as_array().unwrap().iter().all(|p| p["ns_per_call"].as_f64().unwrap() > 0.0), "{v}");
    // The ideal world has no reading to take apart, and no call is no figure.
    assert_clean_error(&geonav(&["bench", "reading", "--calls", "2000"]), "world.level");
    assert_clean_error(&geonav(&["bench", "reading", "--calls", "0", "--set", "world.level=\"L2\""]), "--calls");
}

#[test]
fn field_map_writes_a_png() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("map.png");
    let o = geonav(&["field", "map", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert!(bytes.len() > 50_000, "suspiciously small figure: {} bytes", bytes.len());
    let anomaly = dir.path().join("anomaly.png");
    let o = geonav(&["field", "map", "--anomaly", "--set", "world.lithosphere.enabled=true", "--out", anomaly.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read(&anomaly).unwrap().len() > 50_000);
    assert_clean_error(&geonav(&["field", "map", "--anomaly", "--out", anomaly.to_str().unwrap()]), "crust");
}

#[test]
fn bad_input_gives_one_line_errors() {
    assert_clean_error(&geonav(&["eval", "--policy", "oracle", "--suite", "E"]), "unknown suite \"E\"");
    assert_clean_error(&geonav(&["eval", "--policy", "nobody", "--suite", "A"]), "unknown policy");
    assert_clean_error(&geonav(&["report", "results/some-run", "--out", "elsewhere"]), "--out elsewhere");
    assert_clean_error(&geonav(&["field", "--lon", "100", "--lat", "-95"]), "latitude -95");
    assert_clean_error(&geonav(&["field", "--lon", "100", "--lat", "-20", "--date", "2025-02-30"]), "2025-02-30");
    assert_clean_error(&geonav(&["field", "--lon", "100", "--lat", "-20", "--date", "2031-01-01"]), "2031-01-01");
    assert_clean_error(&geonav(&["field", "--lon", "100"]), "--lat");
    assert_clean_error(&geonav(&["eval", "--policy", "oracle", "--suite", "A", "--set", "reward.alpah=3"]), "alpah");
    // A source's key that a later world.level would drop without effect is named.
    let dropped =
        ["eval", "--policy", "oracle", "--suite", "A", "--tasks", "2", "--set", "world.sq.enabled=false", "--set", "world.level=L2"];
    assert_clean_error(&geonav(&dropped), "--set world.sq.enabled=false comes before --set world.level=L2");
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, "[reward]\nzeta = 0.01\nbogus_key = 1\n").unwrap();
    assert_clean_error(&geonav(&["eval", "--policy", "oracle", "--suite", "A", "--config", cfg.to_str().unwrap()]), "bogus_key");
    assert_clean_error(&geonav(&["eval", "--policy", "oracle", "--suite", "A", "--config", "/nonexistent.toml"]), "/nonexistent.toml");
    std::fs::write(&cfg, "[reward\n").unwrap();
    assert_clean_error(&geonav(&["eval", "--policy", "oracle", "--suite", "A", "--config", cfg.to_str().unwrap()]), "bad.toml");
    // Cluster commands.
    let examples = concat!(env!("CARGO_MANIFEST_DIR"), "/topologies/three-hosts.toml");
    assert_clean_error(&geonav(&["up", "--topology", examples, "--host", "rollout-9", "--dry-run"]), "rollout-9");
    assert_clean_error(&geonav(&["up", "--topology", "/nonexistent-topology.toml", "--host", "a"]), "/nonexistent-topology.toml");
    let topo = dir.path().join("t.toml");
    std::fs::write(&topo, "[hosts.a]\naddress = \"10.0.0.1\"\nadress = 1\n[[process]]\nrole = \"learner\"\nregion = \"A\"\nhost = \"a\"\n")
        .unwrap();
    assert_clean_error(&geonav(&["up", "--topology", topo.to_str().unwrap(), "--host", "a", "--dry-run"]), "adress");
    std::fs::write(&topo, "[hosts.a]\naddress = \"10.0.0.1\"\n[hosts.b]\naddress = \"10.0.0.2\"\n[[process]]\nrole = \"learner\"\nregion = \"A\"\nhost = \"a\"\n[[process]]\nrole = \"actor\"\nregion = \"A\"\nhost = \"b\"\n").unwrap();
    assert_clean_error(
        &geonav(&["up", "--topology", topo.to_str().unwrap(), "--host", "a", "--dry-run", "--set", "transport.backend=\"ipc\""]),
        "zenoh",
    );
    assert_clean_error(&geonav(&["chaos", "--run", "/nonexistent-run"]), "/nonexistent-run");
    assert_clean_error(&geonav(&["chaos", "--run", dir.path().to_str().unwrap()]), "processes.json");
    std::fs::write(dir.path().join("processes.json"), "{}").unwrap();
    assert_clean_error(&geonav(&["chaos", "--run", dir.path().to_str().unwrap(), "--every-s=-1"]), "--every-s");
    std::fs::remove_file(dir.path().join("processes.json")).unwrap();
    assert_clean_error(&geonav(&["bench", "transport", "--backend", "ipc", "--secured"]), "--secured");
    assert_clean_error(&geonav(&["bench", "hostile", "--seconds", "0"]), "--seconds");
    // Security: a typo in [security], mtls without tls, TLS with plain TCP endpoints, and a
    // missing certificate (named before any process starts).
    let secured = |security: &str| {
        format!(
            "transport = \"zenoh\"\n[hosts.a]\naddress = \"127.0.0.1\"\n[security]\n{security}\n[[process]]\nrole = \"learner\"\nregion = \"A\"\nhost = \"a\"\n"
        )
    };
    std::fs::write(&topo, secured("tsl = true")).unwrap();
    assert_clean_error(&geonav(&["up", "--topology", topo.to_str().unwrap(), "--host", "a", "--dry-run"]), "tsl");
    std::fs::write(&topo, secured("mtls = true")).unwrap();
    assert_clean_error(&geonav(&["up", "--topology", topo.to_str().unwrap(), "--host", "a", "--dry-run"]), "mtls needs tls");
    std::fs::write(&topo, secured("access_control = true")).unwrap();
    assert_clean_error(
        &geonav(&["up", "--topology", topo.to_str().unwrap(), "--host", "a", "--dry-run"]),
        "access_control needs users_file or mtls",
    );
    assert_clean_error(
        &geonav(&[
            "eval",
            "--policy",
            "oracle",
            "--suite",
            "A",
            "--set",
            "transport.zenoh.security.tls=true",
            "--set",
            "transport.zenoh.security.root_ca=\"ca.crt\"",
            "--set",
            "transport.zenoh.security.certificates=\"c\"",
            "--set",
            "transport.zenoh.connect=[\"tcp/10.0.0.1:7447\"]",
        ]),
        "must look like quic/HOST:PORT",
    );
    let certs = dir.path().join("empty-certs");
    std::fs::create_dir_all(&certs).unwrap();
    std::fs::write(certs.join("ca.crt"), "-----BEGIN CERTIFICATE-----\nMIIB\n-----END CERTIFICATE-----\n").unwrap();
    std::fs::write(
        &topo,
        secured(&format!(
            "tls = true\nroot_ca = {:?}\ncertificates = {:?}",
            certs.join("ca.crt").display().to_string(),
            certs.display().to_string()
        )),
    )
    .unwrap();
    let results = dir.path().join("results");
    assert_clean_error(
        &geonav(&[
            "up",
            "--topology",
            topo.to_str().unwrap(),
            "--host",
            "a",
            "--preset",
            "smoke",
            "--results",
            results.to_str().unwrap(),
            "--json",
        ]),
        "learner-A.crt does not exist",
    );
    assert!(!results.exists(), "a run directory was written before the credentials were checked");
    std::fs::write(certs.join("ca.crt"), "not a certificate").unwrap();
    assert_clean_error(
        &geonav(&[
            "up",
            "--topology",
            topo.to_str().unwrap(),
            "--host",
            "a",
            "--preset",
            "smoke",
            "--results",
            results.to_str().unwrap(),
            "--json",
        ]),
        "is not a PEM file",
    );
}

#[test]
fn credentials_make_a_private_test_set_for_every_user_of_a_topology() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let examples = concat!(env!("CARGO_MANIFEST_DIR"), "/topologies/three-hosts-router.toml");
    let out = geonav(&["credentials", "--topology", examples, "--out", dir.path().to_str().unwrap(), "--address", "trainer.example"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let printed = String::from_utf8_lossy(&out.stdout);
    assert!(printed.starts_with("[transport.zenoh.security]") && printed.contains("access_control = true"), "{printed}");
    let users = std::fs::read_to_string(dir.path().join("users.txt")).unwrap();
    let names: Vec<&str> = users.lines().map(|l| l.split(':').next().unwrap()).collect();
    assert_eq!(names, ["router", "learner-A", "actor-A", "learner-B", "actor-B", "learner-C", "actor-C", "learner-D", "actor-D"]);
    for name in names.iter().map(|n| format!("{n}.key")).chain(["ca.key".into(), "users.txt".into()]) {
        let mode = std::fs::metadata(dir.path().join(&name)).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600, "{name} has mode {mode:o}");
    }
    // Every password differs.
    let mut passwords: Vec<&str> = users.lines().map(|l| l.split(':').nth(1).unwrap()).collect();
    passwords.sort();
    passwords.dedup();
    assert_eq!(passwords.len(), 9);
    assert!(std::fs::read_to_string(dir.path().join("router.crt")).unwrap().starts_with("-----BEGIN CERTIFICATE-----"));
    assert_clean_error(
        &geonav(&["credentials", "--topology", "/nonexistent-topology.toml", "--out", dir.path().to_str().unwrap()]),
        "/nonexistent-topology.toml",
    );
}

#[test]
fn docs_config_md_is_what_geonav_config_docs_writes() {
    let out = geonav(&["config", "docs"]);
    assert!(out.status.success(), "geonav config docs failed: {}", String::from_utf8_lossy(&out.stderr));
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/config.md");
    let committed = std::fs::read_to_string(&path).expect("docs/config.md exists");
    assert!(
        committed == String::from_utf8_lossy(&out.stdout),
        "docs/config.md is not what `geonav config docs` writes: run `cargo run --release -p geonav -- config docs --out docs/config.md`"
    );
}

#[test]
fn config_show_resolves_a_preset_over_the_tuned_setting_and_a_later_config_file_wins() {
    let out = geonav(&["config", "show", "--preset", "quick"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let quick: toml::Table = toml::from_str(&String::from_utf8_lossy(&out.stdout)).expect("config show prints TOML");
    // From configs/tuned.toml, under the preset, and from the preset itself.
    assert_eq!(quick["observation"]["mode"].as_str(), Some("direction_heading"));
    assert_eq!(quick["train"]["total_timesteps"].as_integer(), Some(40_000));
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.toml"), dir.path().join("b.toml"));
    std::fs::write(&a, "[train]\nseed = 5\nlost_f = 9.0\n").unwrap();
    std::fs::write(&b, "[train]\nseed = 6\n").unwrap();
    let out = geonav(&["--config", a.to_str().unwrap(), "--config", b.to_str().unwrap(), "config", "show"]);
    let both: toml::Table = toml::from_str(&String::from_utf8_lossy(&out.stdout)).expect("config show prints TOML");
    assert_eq!((both["train"]["seed"].as_integer(), both["train"]["lost_f"].as_float()), (Some(6), Some(9.0)));
    std::fs::write(&b, "[train]\nsede = 6\n").unwrap();
    assert_clean_error(&geonav(&["--config", a.to_str().unwrap(), "--config", b.to_str().unwrap(), "config", "show"]), "b.toml");
}

#[test]
fn field_json_names_each_sources_part_and_they_sum_to_the_total() {
    let v = stdout_json(&geonav(&[
        "field",
        "--lon",
        "115.3",
        "--lat",
        "-22.7",
        "--date",
        "2025-03-15",
        "--ut-hours",
        "2.5",
        "--set",
        "world.level=L2",
        "--json",
    ]));
    for source in ["main", "lithosphere", "anomalies", "sq", "storm"] {
        assert!(v[source]["x_nt"].is_f64() && v[source]["z_nt"].is_f64(), "{source} missing in {v}");
    }
    for k in ["x_nt", "y_nt", "z_nt"] {
        let sum: f64 = ["main", "lithosphere", "anomalies", "sq", "storm"].iter().map(|s| v[s][k].as_f64().unwrap()).sum();
        assert!((sum - v[k].as_f64().unwrap()).abs() < 1e-6, "{k}: parts sum to {sum}, total {}", v[k]);
    }
    // The crust against wmmhr at this point (tools/make_world_vectors.py's method): X -33.84, Z -54.63 nT.
    assert!((v["lithosphere"]["x_nt"].as_f64().unwrap() + 33.84).abs() < 0.5, "{v}");
}

#[test]
fn assess_scores_every_method_at_each_level_and_draws_the_figure() {
    let dir = tempfile::tempdir().unwrap();
    let out = geonav(&["assess", "--levels", "L0,L2", "--suites", "unknown", "--tasks", "4", "--out", dir.path().to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let a: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("assess.json")).unwrap()).unwrap();
    let cells = a["cells"].as_array().unwrap();
    for method in ["Parallel", "MapMatch+map", "PSO", "PSO+map", "Oracle"] {
        for level in ["L0", "L2"] {
            assert!(cells.iter().any(|c| c["method"] == method && c["world"] == level), "{method} at {level} missing");
        }
    }
    assert!(a["breakdown"].as_array().unwrap().iter().any(|c| c["world"] == "L2: storm only"));
    let oracle_l2 = cells.iter().find(|c| c["method"] == "Oracle" && c["world"] == "L2").unwrap();
    assert_eq!(oracle_l2["sr_permille"], 1000.0, "the referee judges by the truth, so the oracle still arrives");
    let png = std::fs::read(dir.path().join("figures/fig_assess_levels.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 20_000);
    assert_clean_error(&geonav(&["assess", "--levels", "L9"]), "L9");
}
