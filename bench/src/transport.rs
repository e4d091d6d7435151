//! `geonav bench transport`: experience between two real processes. This process is an actor
//! that joins, waits for credits, then sends `batches` blocks of `batch` transitions as fast
//! as the transport takes them; the peer (`geonav bench transport-peer`, a child process) is a
//! learner that validates every batch, copies it into a replay buffer and measures
//! throughput (first to last batch) and one-way latency (send stamp to receipt,
//! CLOCK_MONOTONIC, same host): under full load, and at rest (another `PACED` batches, one
//! every 200 µs, as an actor sends them in training). `--secured` runs zenoh with everything
//! of `[transport.zenoh.security]` on (TLS, mutual TLS, passwords, the access rules enforced by
//! the receiving learner), with a test CA made for the run, over QUIC or (`--link tls`) TLS on
//! TCP.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;
use geonav_common::config::{Backend, SecureLink, TransportConfig, ZenohSecurity};
use geonav_common::nn::policy::PolicyShape;
use geonav_common::wire::codec::Expectation;
use geonav_common::wire::keys::Channel;
use geonav_common::wire::message::{Body, Control, NO_POLICY, Role, monotonic_ns, run_id};
use geonav_learner::replay::ReplayBuffer;
use geonav_transport::credentials::{make_test_credentials, security_for};
use geonav_transport::security::users_of_run;
use geonav_transport::{Identity, connect};
use serde::{Deserialize, Serialize};

const OBS_DIM: usize = 9;
const ACT_DIM: usize = 2;
const REGION: &str = "A";
/// Batches sent one at a time after the full-speed ones, for the latency at rest.
const PACED: u64 = 2_000;

/// What the receiving peer measured.
#[derive(Debug, Serialize, Deserialize)]
pub struct TransportBench {
    pub backend: Backend,
    /// zenoh with TLS, mutual TLS, passwords and access rules.
    #[serde(default)]
    pub secured: bool,
    /// The endpoint scheme: `tcp`, `quic` or `tls`.
    #[serde(default)]
    pub scheme: String,
    pub batches: u64,
    pub batch: u64,
    pub transitions_per_s: f64,
    pub batches_per_s: f64,
    pub megabytes_per_s: f64,
    /// One-way latency at rest (paced batches).
    pub latency_p50_us: f64,
    pub latency_p99_us: f64,
    /// One-way latency under full load (queueing included).
    pub loaded_latency_p50_us: f64,
    pub loaded_latency_p99_us: f64,
    pub gaps: u64,
    pub rejected: u64,
}

fn expectation(run: &str) -> Expectation {
    Expectation {
        run_id: run_id(run),
        region: Some(REGION.into()),
        obs_dim: OBS_DIM,
        act_dim: ACT_DIM,
        policy: PolicyShape { obs_dim: OBS_DIM, act_dim: ACT_DIM, hidden: [1, 1] },
    }
}

/// The link of a secured endpoint, by its scheme (QUIC unless it names another).
fn link_of(endpoint: &str) -> SecureLink {
    endpoint.split('/').next().and_then(|scheme| scheme.parse().ok()).unwrap_or_default()
}

fn transport_config(backend: Backend, listen: Option<String>, connect_to: Option<String>, credentials: Option<&Path>) -> TransportConfig {
    let mut t = TransportConfig { backend, ..TransportConfig::default() };
    if let Some(dir) = credentials {
        let endpoint = listen.as_deref().or(connect_to.as_deref()).unwrap_or_default();
        t.zenoh.security = ZenohSecurity { link: link_of(endpoint), ..security_for(dir) };
    }
    t.zenoh.listen = listen.into_iter().collect();
    t.zenoh.connect = connect_to.into_iter().collect();
    t
}

/// A TCP port on 127.0.0.1 that was free a moment ago.
pub fn free_port() -> anyhow::Result<u16> {
    Ok(std::net::TcpListener::bind("127.0.0.1:0")?.local_addr()?.port())
}

/// `link` is the protocol of a `secured` run's links.
pub fn run(backend: &str, batches: u64, batch: u32, secured: bool, link: SecureLink, json: bool) -> anyhow::Result<()> {
    let backend: Backend = backend.parse().map_err(anyhow::Error::msg)?;
    anyhow::ensure!((1..=256).contains(&batch), "--batch must be 1..=256, got {batch}");
    anyhow::ensure!(batches >= 1, "--batches must be positive");
    anyhow::ensure!(!secured || backend == Backend::Zenoh, "--secured is zenoh's security; use it with --backend zenoh");
    let run = format!("bench-transport-{}", std::process::id());
    let credentials = secured.then(tempfile::tempdir).transpose()?;
    if let Some(dir) = &credentials {
        make_test_credentials(dir.path(), &users_of_run(&[REGION.to_string()]), &[])?;
    }
    let scheme = ZenohSecurity { tls: secured, link, ..ZenohSecurity::default() }.scheme();
    let endpoint = (backend == Backend::Zenoh).then(|| free_port().map(|p| format!("{scheme}/127.0.0.1:{p}"))).transpose()?;
    let mut child = spawn_peer(backend, &run, batches, endpoint.as_deref(), credentials.as_ref().map(|d| d.path()))?;

    let identity = Identity::new(&run, Role::Actor, REGION, 0)?;
    let incarnation = identity.incarnation;
    let t = connect(&transport_config(backend, None, endpoint.clone(), credentials.as_ref().map(|d| d.path())), identity)?;
    let mut exp = t.experience_publisher(OBS_DIM, ACT_DIM)?;
    let mut ctl_pub = t.publisher(Channel::Ctl, REGION)?;
    let mut ctl_sub = t.subscriber(Channel::Ctl, expectation(&run))?;
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut granted = false;
    while !granted {
        anyhow::ensure!(Instant::now() < deadline, "the receiving peer never granted credits");
        anyhow::ensure!(child.try_wait()?.is_none(), "the receiving peer exited early");
        ctl_pub.send(Body::Control(Control::Join), NO_POLICY)?;
        std::thread::sleep(Duration::from_millis(20));
        ctl_sub.drain(usize::MAX, &mut |m| {
            if let Body::Control(Control::Credits { incarnation: inc, .. }) = m.body {
                granted |= inc == incarnation;
            }
        })?;
    }
    let template = synthetic_batch(batch as usize);
    for _ in 0..batches {
        exp.block()?.extend_from(&template.view());
        exp.send(0)?;
    }
    for _ in 0..PACED {
        std::thread::sleep(Duration::from_micros(200));
        exp.block()?.extend_from(&template.view());
        exp.send(0)?;
    }
    let out = BufReader::new(child.stdout.take().context("peer stdout")?).lines().map_while(Result::ok).last().unwrap_or_default();
    let status = child.wait()?;
    anyhow::ensure!(status.success(), "the receiving peer failed ({status})");
    let r: TransportBench = serde_json::from_str(&out).with_context(|| format!("reading the peer's result {out:?}"))?;
    print_result(&r, json)
}

/// The receiving peer: `geonav bench transport-peer` as a child process, its stdout piped.
fn spawn_peer(backend: Backend, run: &str, batches: u64, endpoint: Option<&str>, credentials: Option<&Path>) -> anyhow::Result<Child> {
    let mut cmd = Command::new(geonav_system::run::this_executable()?);
    cmd.args([
        "bench",
        "transport-peer",
        "--backend",
        if backend == Backend::Ipc { "ipc" } else { "zenoh" },
        "--run",
        run,
        "--batches",
        &batches.to_string(),
    ]);
    if let Some(e) = endpoint {
        cmd.args(["--endpoint", e]);
    }
    if let Some(dir) = credentials {
        cmd.arg("--credentials").arg(dir);
    }
    cmd.stdout(Stdio::piped()).stderr(Stdio::inherit()).spawn().context("starting the receiving peer")
}

/// One batch of `n` synthetic transitions, written into every block in place in bulk (an
/// actor writes its block a transition per env step; here the block is the point).
fn synthetic_batch(n: usize) -> geonav_common::wire::message::ExperienceBatch {
    geonav_common::wire::message::ExperienceBatch {
        obs_dim: OBS_DIM as u16,
        act_dim: ACT_DIM as u16,
        obs: (0..n * OBS_DIM).map(|i| (i % 97) as f32 * 0.01).collect(),
        actions: (0..n * ACT_DIM).map(|i| if i % 2 == 0 { 0.5 } else { -0.5 }).collect(),
        rewards: (0..n).map(|i| i as f32).collect(),
        next_obs: (0..n * OBS_DIM).map(|i| (i % 89) as f32 * 0.01).collect(),
        terminated: vec![0; n],
    }
}

fn print_result(r: &TransportBench, json: bool) -> anyhow::Result<()> {
    if json {
        println!("{}", serde_json::to_string(r)?);
    } else {
        println!(
            "transport {:?}{}{}: {:.2} M transitions/s ({:.0} batches/s of {}, {:.0} MB/s); latency at rest p50 {:.1} us, p99 {:.1} us; under full load p50 {:.1} us, p99 {:.1} us; {} gaps, {} rejected",
            r.backend,
            if r.scheme.is_empty() { String::new() } else { format!(" over {}", r.scheme) },
            if r.secured { " (TLS, mutual TLS, passwords, access rules)" } else { "" },
            r.transitions_per_s / 1e6,
            r.batches_per_s,
            r.batch,
            r.megabytes_per_s,
            r.latency_p50_us,
            r.latency_p99_us,
            r.loaded_latency_p50_us,
            r.loaded_latency_p99_us,
            r.gaps,
            r.rejected
        );
    }
    Ok(())
}

pub fn peer(backend: &str, run: &str, batches: u64, endpoint: Option<String>, credentials: Option<PathBuf>) -> anyhow::Result<()> {
    let backend: Backend = backend.parse().map_err(anyhow::Error::msg)?;
    let identity = Identity::new(run, Role::Learner, REGION, 0)?;
    let scheme = endpoint.as_deref().and_then(|e| e.split('/').next()).unwrap_or_default().to_string();
    let t = connect(&transport_config(backend, endpoint, None, credentials.as_deref()), identity)?;
    let mut exp = t.experience_subscriber(expectation(run))?;
    let mut ctl_sub = t.subscriber(Channel::Ctl, expectation(run))?;
    let mut ctl_pub = t.publisher(Channel::Ctl, REGION)?;
    let mut replay = ReplayBuffer::new(OBS_DIM, ACT_DIM, 50_000, 1);
    let mut loaded_ns: Vec<u64> = Vec::with_capacity(batches as usize);
    let mut rest_ns: Vec<u64> = Vec::with_capacity(PACED as usize);
    let (mut received, mut transitions, mut gaps) = (0u64, 0u64, 0u64);
    let mut next_seq = 0u64;
    let mut first: Option<Instant> = None;
    let mut full_speed_s = 0.0;
    let mut last_progress = Instant::now();
    while received < batches + PACED {
        let mut joins = Vec::new();
        ctl_sub.drain(usize::MAX, &mut |m| {
            if let Body::Control(Control::Join) = m.body {
                joins.push((m.header.sender.index, m.header.incarnation));
            }
        })?;
        for (actor, incarnation) in joins {
            ctl_pub.send(
                Body::Control(Control::Credits { actor, incarnation, granted: u64::MAX / 2, random_until: 0, acked: 0 }),
                NO_POLICY,
            )?;
        }
        let n = exp.drain(usize::MAX, &mut |h, v| {
            let latency = monotonic_ns().saturating_sub(h.sent_ns);
            if h.seq < batches {
                loaded_ns.push(latency);
                transitions += v.len() as u64;
            } else {
                rest_ns.push(latency);
            }
            gaps += h.seq.saturating_sub(next_seq);
            next_seq = h.seq + 1;
            replay.push_batch(v);
        })?;
        if n > 0 {
            let t0 = *first.get_or_insert_with(Instant::now);
            received += n as u64;
            if full_speed_s == 0.0 && loaded_ns.len() as u64 == batches {
                full_speed_s = t0.elapsed().as_secs_f64();
            }
            last_progress = Instant::now();
        } else {
            anyhow::ensure!(last_progress.elapsed() < Duration::from_secs(60), "no batch for 60 s after {received} of {batches}");
            std::hint::spin_loop();
        }
    }
    let secs = f64::max(full_speed_s, 1e-9);
    loaded_ns.sort_unstable();
    rest_ns.sort_unstable();
    let q = |v: &[u64], p: f64| if v.is_empty() { 0.0 } else { v[((v.len() - 1) as f64 * p).round() as usize] as f64 / 1e3 };
    let received = loaded_ns.len() as u64;
    let bytes = std::mem::size_of::<geonav_transport::ExperienceBlock>() as f64;
    let r = TransportBench {
        backend,
        secured: credentials.is_some(),
        scheme,
        batches: received,
        batch: transitions / received.max(1),
        transitions_per_s: transitions as f64 / secs,
        batches_per_s: received as f64 / secs,
        megabytes_per_s: received as f64 * bytes / secs / 1e6,
        latency_p50_us: q(&rest_ns, 0.5),
        latency_p99_us: q(&rest_ns, 0.99),
        loaded_latency_p50_us: q(&loaded_ns, 0.5),
        loaded_latency_p99_us: q(&loaded_ns, 0.99),
        gaps,
        rejected: exp.rejects().total(),
    };
    println!("{}", serde_json::to_string(&r)?);
    Ok(())
}
