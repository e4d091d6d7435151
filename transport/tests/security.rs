//! Security on real transports: zenoh with TLS, mutual TLS, user/password authentication and
//! the run's access rules (a test CA made by `geonav_transport::credentials`), and iceoryx2's
//! shared-memory resources.
//!
//! - A peer without valid credentials (no TLS, no client certificate, a certificate of another
//!   CA, no password, a wrong password) gets no session; the same harness with valid ones does.
//! - A credentialed actor of region A, through the router and dialling another region's learner
//!   directly, cannot publish into region B's keys, nor pass itself off as A's learner
//!   (weights, credits, stop): zero unauthorised samples accepted.
//! - iceoryx2 files are private to the user running the run, and no build of the workspace
//!   enables iceoryx2's `dev_permissions`.

use std::os::unix::fs::MetadataExt;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use geonav_common::config::{Backend, SecureLink, TransportConfig, ZenohMode, ZenohSecurity};
use geonav_common::nn::policy::PolicyShape;
use geonav_common::wire::codec::{Expectation, encode};
use geonav_common::wire::keys::Channel;
use geonav_common::wire::message::*;
use geonav_transport::credentials::{CredentialSet, make_test_credentials};
use geonav_transport::security::{SessionOwner, users_of_run};
use geonav_transport::zenoh_net::{serve_router, zenoh_config};
use geonav_transport::{Identity, Transport, connect};
use zenoh::Wait;

/// A port free for TCP and for UDP (QUIC links are UDP).
fn free_port() -> u16 {
    loop {
        let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        if std::net::UdpSocket::bind(("127.0.0.1", port)).is_ok() {
            return port;
        }
    }
}

fn credentials(dir: &Path) -> CredentialSet {
    make_test_credentials(dir, &users_of_run(&["A".into(), "B".into()]), &[]).unwrap()
}

fn zenoh_cfg(security: &ZenohSecurity, mode: ZenohMode, listen: &[String], connect: &[String]) -> TransportConfig {
    let mut cfg = TransportConfig { backend: Backend::Zenoh, ..TransportConfig::default() };
    cfg.zenoh.mode = mode;
    cfg.zenoh.listen = listen.to_vec();
    cfg.zenoh.connect = connect.to_vec();
    cfg.zenoh.security = security.clone();
    cfg
}

fn expect(run: &str, region: &str) -> Expectation {
    Expectation {
        run_id: run_id(run),
        region: Some(region.into()),
        obs_dim: 3,
        act_dim: 2,
        policy: PolicyShape { obs_dim: 3, act_dim: 2, hidden: [4, 4] },
    }
}

fn header(run: &str, role: Role, region: &str, index: u32, seq: u64) -> Header {
    Header {
        magic: MAGIC,
        version: WIRE_VERSION,
        run_id: run_id(run),
        sender: Sender { role, region: region.into(), index },
        incarnation: 7,
        seq,
        policy_version: 0,
        sent_ns: 0,
    }
}

fn stats(run: &str, region: &str, seq: u64) -> Vec<u8> {
    encode(&Message {
        header: header(run, Role::Actor, region, 0, seq),
        body: Body::Stats(EpisodeStats { episodes: vec![EpisodeStat { episodic_return: 1.0, length: 3, success: true }] }),
    })
    .unwrap()
}

fn experience(run: &str, region: &str) -> Vec<u8> {
    let batch = ExperienceBatch {
        obs_dim: 3,
        act_dim: 2,
        obs: vec![0.1; 3],
        actions: vec![0.2; 2],
        rewards: vec![1.0],
        next_obs: vec![0.3; 3],
        terminated: vec![0],
    };
    encode(&Message { header: header(run, Role::Actor, region, 0, 0), body: Body::Experience(batch) }).unwrap()
}

/// What only A's learner may say: weights of version 999 and a stop.
fn forged_learner_messages(run: &str) -> [(String, Vec<u8>); 2] {
    let shape = PolicyShape { obs_dim: 3, act_dim: 2, hidden: [4, 4] };
    let policy = Body::Policy(PolicyWeights { version: 999, shape, params: vec![0.0; shape.param_count()] });
    [
        (
            format!("geonav/{run}/policy/A/learner"),
            encode(&Message { header: header(run, Role::Learner, "A", 0, 0), body: policy }).unwrap(),
        ),
        (
            format!("geonav/{run}/ctl/A/learner"),
            encode(&Message { header: header(run, Role::Learner, "A", 0, 1), body: Body::Control(Control::Stop) }).unwrap(),
        ),
    ]
}

/// Waits until `f` holds (a deadline, not a timing assertion: failing it fails the test).
fn wait_for(what: &str, mut f: impl FnMut() -> bool) {
    let deadline = Instant::now() + Duration::from_secs(30);
    while !f() {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A raw client session with hand-made settings: `None` if zenoh refuses to open it.
fn dial(endpoint: &str, settings: &[(&str, String)]) -> Option<zenoh::Session> {
    let mut c = zenoh::Config::default();
    for (k, v) in [
        ("mode", "\"client\"".to_string()),
        ("connect/endpoints", format!("[\"{endpoint}\"]")),
        ("connect/timeout_ms", "3000".into()),
        ("connect/exit_on_failure", "true".into()),
        ("scouting/multicast/enabled", "false".into()),
    ]
    .into_iter()
    .chain(settings.iter().map(|(k, v)| (*k, v.clone())))
    {
        c.insert_json5(k, &v).unwrap_or_else(|e| panic!("{k} = {v}: {e}"));
    }
    zenoh::open(c).wait().ok()
}

#[test]
fn a_peer_without_credentials_gets_no_session() {
    // Over QUIC (the default) and over TLS on TCP (`transport.zenoh.security.link`).
    for link in [SecureLink::Quic, SecureLink::Tls] {
        dials_without_credentials_get_no_session(link);
    }
}

fn dials_without_credentials_get_no_session(link: SecureLink) {
    let dir = tempfile::tempdir().unwrap();
    let set = credentials(dir.path());
    let other_ca = credentials(&dir.path().join("other"));
    let run = format!("sec-auth-{}-{link:?}", std::process::id());
    let port = free_port();
    let security = ZenohSecurity { link, ..set.security() };
    let endpoint = format!("{}/127.0.0.1:{port}", security.scheme());
    let learner_cfg = zenoh_cfg(&security, ZenohMode::Peer, std::slice::from_ref(&endpoint), &[]);
    let _learner = connect(&learner_cfg, Identity::new(&run, Role::Learner, "A", 0).unwrap()).unwrap();

    let q = |p: &Path| format!("{:?}", p.display().to_string());
    let ca = ("transport/link/tls/root_ca_certificate", q(&set.root_ca));
    let cert = |s: &CredentialSet, user: &str| {
        [
            ("transport/link/tls/enable_mtls", "true".to_string()),
            ("transport/link/tls/connect_certificate", q(&s.dir.join(format!("{user}.crt")))),
            ("transport/link/tls/connect_private_key", q(&s.dir.join(format!("{user}.key")))),
        ]
    };
    let password = geonav_transport::security::password_of(&set.users_file, "actor-A").unwrap();
    let user = [("transport/auth/usrpwd/user", "\"actor-A\"".to_string()), ("transport/auth/usrpwd/password", format!("{password:?}"))];
    let wrong = [("transport/auth/usrpwd/user", "\"actor-A\"".to_string()), ("transport/auth/usrpwd/password", "\"guessed\"".to_string())];
    let [c0, c1, c2] = cert(&set, "actor-A");
    let [o0, o1, o2] = cert(&other_ca, "actor-A");

    // (what is tried, the endpoint dialled, the dialler's security settings)
    type Attempt<'a> = (&'a str, String, Vec<(&'a str, String)>);
    let attempts: Vec<Attempt> = vec![
        ("plain TCP to the port, no credentials", format!("tcp/127.0.0.1:{port}"), vec![]),
        ("TLS without a client certificate", endpoint.clone(), vec![ca.clone(), user[0].clone(), user[1].clone()]),
        ("a client certificate of another CA", endpoint.clone(), vec![ca.clone(), o0, o1, o2, user[0].clone(), user[1].clone()]),
        ("a valid certificate without a password", endpoint.clone(), vec![ca.clone(), c0.clone(), c1.clone(), c2.clone()]),
        (
            "a valid certificate and a wrong password",
            endpoint.clone(),
            vec![ca.clone(), c0.clone(), c1.clone(), c2.clone(), wrong[0].clone(), wrong[1].clone()],
        ),
    ];
    for (what, e, settings) in &attempts {
        assert!(dial(e, settings).is_none(), "{link:?}, {what}: got a session");
    }
    // The same harness with valid credentials gets one.
    let ok = dial(&endpoint, &[ca, c0, c1, c2, user[0].clone(), user[1].clone()]);
    assert!(ok.is_some(), "{link:?}: valid credentials were refused");
    println!("{link:?}: unauthenticated dials refused {} of {}, valid credentials accepted 1 of 1", attempts.len(), attempts.len());
}

/// Counts what reaches learner B (stats and experience), learner A (stats) and an honest
/// actor of A (weights and control) while `intruder` (actor-A's credentials) publishes.
struct Observers {
    learner_a: Box<dyn Transport>,
    learner_b: Box<dyn Transport>,
    actor_a: Box<dyn Transport>,
}

/// A bare session with actor-A's certificate and password, as any actor of A holds them.
fn intruder(cfg: &TransportConfig, run: &str) -> zenoh::Session {
    let owner = SessionOwner { user: "actor-A", run, guards: &[], listens: false };
    zenoh::open(zenoh_config(cfg, &owner).unwrap()).wait().unwrap()
}

fn forgeries_are_refused(run: &str, obs: Observers, intruder: &zenoh::Session) {
    let mut a_stats = obs.learner_a.subscriber(Channel::Stats, expect(run, "A")).unwrap();
    let mut b_stats = obs.learner_b.subscriber(Channel::Stats, expect(run, "B")).unwrap();
    let mut b_exp = obs.learner_b.experience_subscriber(expect(run, "B")).unwrap();
    let mut honest_policy = obs.actor_a.subscriber(Channel::Policy, expect(run, "A")).unwrap();
    let mut honest_ctl = obs.actor_a.subscriber(Channel::Ctl, expect(run, "A")).unwrap();
    let mut real_policy = obs.learner_a.publisher(Channel::Policy, "A").unwrap();
    let shape = PolicyShape { obs_dim: 3, act_dim: 2, hidden: [4, 4] };
    let put =
        |key: String, bytes: Vec<u8>| intruder.put(key, bytes).congestion_control(zenoh::qos::CongestionControl::Block).wait().is_ok();

    // Let the subscriptions propagate: the intruder's own-region stats reach learner A.
    let mut a_got = 0;
    let mut seq = 0;
    wait_for("the intruder's own-region statistics at learner A", || {
        seq += 1;
        put(format!("geonav/{run}/stats/A/0"), stats(run, "A", seq));
        a_got += a_stats.drain(usize::MAX, &mut |_| {}).unwrap();
        a_got > 0
    });

    // The forgeries, then one more own-region message behind them on the same link.
    let mut unauthorised = 0;
    for _ in 0..5 {
        unauthorised += u32::from(put(format!("geonav/{run}/stats/B/0"), stats(run, "B", 1)));
        unauthorised += u32::from(put(format!("geonav/{run}/exp/B/0"), experience(run, "B")));
        for (key, bytes) in forged_learner_messages(run) {
            unauthorised += u32::from(put(key, bytes));
        }
    }
    // A stop in the learner's name on a wildcard key the rules let actors publish under: it
    // may arrive, and the receiver drops it because the key is not the learner's.
    let (_, stop) = &forged_learner_messages(run)[1];
    let wildcard_sent = put(format!("geonav/{run}/ctl/A/*"), stop.clone());
    put(format!("geonav/{run}/stats/A/0"), stats(run, "A", 10_000));
    let before = a_got;
    wait_for("the statistics sent after the forgeries", || {
        a_got += a_stats.drain(usize::MAX, &mut |_| {}).unwrap();
        a_got > before
    });
    // A's real learner publishes weights; once the honest actor has them, anything the router
    // forwarded from the intruder before would have reached it too.
    let mut real = 0;
    let mut seen_versions = Vec::new();
    let mut stops = 0;
    wait_for("the real learner's weights at the honest actor", || {
        real_policy.send(Body::Policy(PolicyWeights { version: 1, shape, params: vec![0.5; shape.param_count()] }), 1).unwrap();
        honest_policy
            .drain(usize::MAX, &mut |m| {
                if let Body::Policy(p) = m.body {
                    seen_versions.push(p.version);
                }
            })
            .unwrap();
        real = seen_versions.iter().filter(|v| **v == 1).count();
        real > 0
    });
    honest_ctl.drain(usize::MAX, &mut |m| stops += usize::from(matches!(m.body, Body::Control(Control::Stop)))).unwrap();
    let b_accepted = b_stats.drain(usize::MAX, &mut |_| {}).unwrap() + b_exp.drain(usize::MAX, &mut |_, _| {}).unwrap();
    let forged_weights = seen_versions.iter().filter(|v| **v == 999).count();

    assert!(unauthorised > 0, "the intruder could not even send");
    assert_eq!(b_accepted, 0, "region B accepted samples of an actor of A");
    assert_eq!(
        (b_stats.rejects().total(), b_exp.rejects().total()),
        (0, 0),
        "they reached region B's learner at all: {:?} {:?}",
        b_stats.rejects().counts,
        b_exp.rejects().counts
    );
    assert_eq!(forged_weights, 0, "an actor's weights were taken for the learner's");
    assert_eq!(stops, 0, "an actor's stop was taken for the learner's");
    println!(
        "unauthorised samples sent {unauthorised}, accepted 0 (own-region samples accepted {a_got}, real weights received {real}; wildcard stop sent {wildcard_sent}, dropped by the actor as {:?})",
        honest_ctl.rejects().counts
    );
}

#[test]
fn a_credentialed_actor_cannot_publish_into_another_region_through_the_router() {
    let dir = tempfile::tempdir().unwrap();
    let set = credentials(dir.path());
    let security = set.security();
    let run = format!("sec-router-{}", std::process::id());
    let endpoint = format!("{}/127.0.0.1:{}", security.scheme(), free_port());
    let stop = Arc::new(AtomicBool::new(false));
    let router_cfg = zenoh_cfg(&security, ZenohMode::Router, std::slice::from_ref(&endpoint), &[]);
    let (r, s) = (run.clone(), stop.clone());
    let router = std::thread::spawn(move || serve_router(&router_cfg, &r, &["A".into(), "B".into()], &s));
    let client = zenoh_cfg(&security, ZenohMode::Client, &[], std::slice::from_ref(&endpoint));
    let open = |role: Role, region: &str, index: u32| {
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            match connect(&client, Identity::new(&run, role, region, index).unwrap()) {
                Ok(t) => return t,
                Err(e) => assert!(Instant::now() < deadline, "{role:?} {region}: {e}"),
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    };
    let obs =
        Observers { learner_a: open(Role::Learner, "A", 0), learner_b: open(Role::Learner, "B", 0), actor_a: open(Role::Actor, "A", 1) };
    let intruder = intruder(&client, &run);
    forgeries_are_refused(&run, obs, &intruder);
    stop.store(true, Ordering::Relaxed);
    router.join().unwrap().unwrap();
}

#[test]
fn a_credentialed_actor_dialling_another_regions_learner_is_denied_everything() {
    let dir = tempfile::tempdir().unwrap();
    let set = credentials(dir.path());
    let security = set.security();
    let run = format!("sec-peer-{}", std::process::id());
    let scheme = security.scheme();
    let (ea, eb) = (format!("{scheme}/127.0.0.1:{}", free_port()), format!("{scheme}/127.0.0.1:{}", free_port()));
    let learner_a = connect(
        &zenoh_cfg(&security, ZenohMode::Peer, std::slice::from_ref(&ea), &[]),
        Identity::new(&run, Role::Learner, "A", 0).unwrap(),
    )
    .unwrap();
    let learner_b = connect(
        &zenoh_cfg(&security, ZenohMode::Peer, std::slice::from_ref(&eb), &[]),
        Identity::new(&run, Role::Learner, "B", 0).unwrap(),
    )
    .unwrap();
    let actor_a =
        connect(&zenoh_cfg(&security, ZenohMode::Peer, &[], std::slice::from_ref(&ea)), Identity::new(&run, Role::Actor, "A", 1).unwrap())
            .unwrap();
    // An actor of A that dials both learners: B's learner authenticates it, and its rules give
    // actor-A nothing.
    let intruder = intruder(&zenoh_cfg(&security, ZenohMode::Peer, &[], &[ea.clone(), eb.clone()]), &run);
    forgeries_are_refused(&run, Observers { learner_a, learner_b, actor_a }, &intruder);
}

/// iceoryx2's files in `/dev/shm` and `/tmp/iceoryx2`: (path, mode, owner, size).
fn iceoryx2_files() -> Vec<(String, u32, u32, u64)> {
    let mut out = Vec::new();
    let mut visit = vec![std::path::PathBuf::from("/tmp/iceoryx2")];
    if let Ok(entries) = std::fs::read_dir("/dev/shm") {
        visit
            .extend(entries.flatten().map(|e| e.path()).filter(|p| p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("iox2"))));
    }
    while let Some(p) = visit.pop() {
        let Ok(meta) = std::fs::symlink_metadata(&p) else { continue };
        if meta.is_dir() {
            if let Ok(entries) = std::fs::read_dir(&p) {
                visit.extend(entries.flatten().map(|e| e.path()));
            }
        } else {
            out.push((p.display().to_string(), meta.mode() & 0o777, meta.uid(), meta.len()));
        }
    }
    out
}

#[test]
fn iceoryx2_resources_are_private_to_the_user_running_the_run() {
    let run = format!("sec-ipc-{}", std::process::id());
    let cfg = TransportConfig { backend: Backend::Ipc, ..TransportConfig::default() };
    let learner = connect(&cfg, Identity::new(&run, Role::Learner, "A", 0).unwrap()).unwrap();
    let actor = connect(&cfg, Identity::new(&run, Role::Actor, "A", 0).unwrap()).unwrap();
    let mut exp_sub = learner.experience_subscriber(expect(&run, "A")).unwrap();
    let _stats = learner.subscriber(Channel::Stats, expect(&run, "A")).unwrap();
    let mut exp = actor.experience_publisher(3, 2).unwrap();
    exp.block().unwrap().push(&[0.1; 3], &[0.2; 2], 1.0, &[0.3; 3], false);
    exp.send(0).unwrap();
    let mut got = 0;
    wait_for("one batch over shared memory", || {
        got += exp_sub.drain(usize::MAX, &mut |_, _| {}).unwrap();
        got > 0
    });

    let uid = unsafe { libc::geteuid() };
    let files = iceoryx2_files();
    let data: Vec<_> = files.iter().filter(|(p, ..)| p.starts_with("/dev/shm/") && !p.ends_with(".global_mgmt")).collect();
    assert!(!data.is_empty(), "no iceoryx2 data segment found in /dev/shm: {files:?}");
    for (path, mode, owner, size) in &files {
        // iceoryx2's one global management word (16 bytes, no run data) is world-readable
        // by design; everything else must be the user's alone.
        if path.ends_with(".global_mgmt") && *size <= 16 {
            continue;
        }
        assert_eq!(*owner, uid, "{path} belongs to uid {owner}, not the running user {uid}");
        assert_eq!(mode & 0o077, 0, "{path} has mode {mode:o}: readable or writable by other users");
    }
    println!(
        "iceoryx2 files checked {}, private {} (besides the 16-byte global management word)",
        files.len(),
        files.iter().filter(|(_, m, ..)| m & 0o077 == 0).count()
    );
}

#[test]
fn no_build_of_the_workspace_enables_iceoryx2_dev_permissions() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("../Cargo.toml");
    // This host's platform only: a build downloads no other platform's crates, and the check
    // runs offline.
    let rustc = std::process::Command::new(std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into())).arg("-vV").output().unwrap();
    let host = String::from_utf8_lossy(&rustc.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("host: ").map(str::to_string))
        .expect("rustc -vV names the host");
    let out = std::process::Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--offline", "--filter-platform", &host, "--manifest-path"])
        .arg(&manifest)
        .output()
        .unwrap();
    assert!(out.status.success(), "cargo metadata: {}", String::from_utf8_lossy(&out.stderr));
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // The feature exists (so this check is not vacuous) ...
    let offering: Vec<&str> = meta["packages"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["features"].get("dev_permissions").is_some())
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert!(offering.iter().any(|n| n.starts_with("iceoryx2")), "no iceoryx2 crate offers dev_permissions any more: {offering:?}");
    // ... and the resolved graph (every target of every member, dev-dependencies included, so
    // also the release build, on this platform) never turns it on.
    let enabled: Vec<&str> = meta["resolve"]["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|n| n["features"].as_array().is_some_and(|f| f.iter().any(|x| x == "dev_permissions")))
        .map(|n| n["id"].as_str().unwrap())
        .collect();
    assert!(enabled.is_empty(), "dev_permissions is enabled for {enabled:?}");
    println!("crates offering dev_permissions {}, enabling it 0", offering.len());
}
