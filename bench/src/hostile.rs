//! `geonav bench hostile`: the memory of a receiver under a flood of hostile zenoh traffic.
//!
//! This process holds a learner's zenoh subscribers (experience, statistics, control, and
//! weights); a child process (`geonav bench hostile-peer`) floods them for `--seconds` with
//! garbage and with valid-looking messages that lie: random bytes of every size up to twice
//! each channel's limit and past `max_message_bytes`, a huge length prefix, another wire
//! version, another run, NaN, and a few good statistics. The receiver alternates one second of
//! draining with one second of not draining at all (a learner busy in an update), so its
//! queues fill. It samples its resident memory every 100 ms and prints the peak beside the
//! bound the limits give (`zenoh_net::size_limit` x `zenoh_net::fifo_len`, summed over the
//! subscribers).

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;
use geonav_common::config::{Backend, TransportConfig};
use geonav_common::nn::policy::PolicyShape;
use geonav_common::wire::codec::{Expectation, RejectCounters, encode};
use geonav_common::wire::keys::Channel;
use geonav_common::wire::message::{Body, EpisodeStat, EpisodeStats, Header, MAGIC, Message, Role, Sender, WIRE_VERSION, run_id};
use geonav_transport::security::SessionOwner;
use geonav_transport::zenoh_net::{RawPutter, fifo_len, size_limit};

use crate::transport::free_port;
use geonav_transport::{Identity, connect};
use rand::{Rng, RngExt, SeedableRng};
use serde::Serialize;

const REGION: &str = "A";

#[derive(Serialize)]
struct HostileBench {
    seconds: f64,
    /// Messages the flooder put (zenoh may drop some on the way: it does not block).
    sent: u64,
    /// Good statistics that arrived and were accepted.
    accepted: u64,
    /// Hostile messages that arrived and were dropped by the codec, by kind.
    rejected: u64,
    rejected_by_kind: std::collections::BTreeMap<&'static str, u64>,
    rss_start_mb: f64,
    rss_peak_mb: f64,
    rss_end_mb: f64,
    /// What the queues can hold at most: every subscriber's queue length x its channel's limit.
    queue_bound_mb: f64,
}

fn expectation(run: &str) -> Expectation {
    Expectation {
        run_id: run_id(run),
        region: Some(REGION.into()),
        obs_dim: 9,
        act_dim: 2,
        policy: PolicyShape { obs_dim: 9, act_dim: 2, hidden: [400, 300] },
    }
}

/// Resident memory of this process, MB (`VmRSS`).
fn rss_mb() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .map_or(0.0, |kb| kb / 1024.0)
}

pub fn run(seconds: f64, json: bool) -> anyhow::Result<()> {
    anyhow::ensure!(seconds > 0.0 && seconds.is_finite(), "--seconds must be positive, got {seconds}");
    let run = format!("bench-hostile-{}", std::process::id());
    let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
    let mut cfg = TransportConfig { backend: Backend::Zenoh, ..TransportConfig::default() };
    cfg.zenoh.listen = vec![endpoint.clone()];
    let t = connect(&cfg, Identity::new(&run, Role::Learner, REGION, 0)?)?;
    let mut exp = t.experience_subscriber(expectation(&run))?;
    let mut subs: Vec<Box<dyn geonav_transport::MessageSubscriber>> = [Channel::Stats, Channel::Ctl, Channel::Policy]
        .into_iter()
        .map(|c| t.subscriber(c, expectation(&run)))
        .collect::<Result<_, _>>()?;
    let queue_bound: usize = [Channel::Exp, Channel::Stats, Channel::Ctl, Channel::Policy]
        .into_iter()
        .map(|c| fifo_len(c, cfg.buffer) * size_limit(c).unwrap_or(cfg.zenoh.max_message_bytes))
        .sum();
    let rss_start = rss_mb();

    let mut child = Command::new(geonav_system::run::this_executable()?)
        .args(["bench", "hostile-peer", "--run", &run, "--endpoint", &endpoint, "--seconds", &seconds.to_string()])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .context("starting the flooding peer")?;
    let start = Instant::now();
    let mut peak = rss_start;
    let mut accepted = 0u64;
    while child.try_wait()?.is_none() {
        let draining = start.elapsed().as_secs().is_multiple_of(2);
        if draining {
            exp.drain(usize::MAX, &mut |_, _| {})?;
            for s in &mut subs {
                accepted += s.drain(usize::MAX, &mut |_| {})? as u64;
            }
        }
        peak = peak.max(rss_mb());
        std::thread::sleep(Duration::from_millis(if draining { 5 } else { 100 }));
        anyhow::ensure!(start.elapsed().as_secs_f64() < seconds + 60.0, "the flooding peer did not stop");
    }
    let out = BufReader::new(child.stdout.take().context("peer stdout")?).lines().map_while(Result::ok).last().unwrap_or_default();
    anyhow::ensure!(child.wait()?.success(), "the flooding peer failed");
    let sent: u64 = out.trim().parse().with_context(|| format!("reading the peer's count {out:?}"))?;
    // What is still queued.
    exp.drain(usize::MAX, &mut |_, _| {})?;
    for s in &mut subs {
        accepted += s.drain(usize::MAX, &mut |_| {})? as u64;
    }
    let mut rejects = RejectCounters::default();
    for counts in std::iter::once(exp.rejects()).chain(subs.iter().map(|s| s.rejects())) {
        for (k, n) in &counts.counts {
            *rejects.counts.entry(k).or_insert(0) += n;
        }
    }
    let r = HostileBench {
        seconds: start.elapsed().as_secs_f64(),
        sent,
        accepted,
        rejected: rejects.total(),
        rejected_by_kind: rejects.counts.clone(),
        rss_start_mb: rss_start,
        rss_peak_mb: peak,
        rss_end_mb: rss_mb(),
        queue_bound_mb: queue_bound as f64 / (1 << 20) as f64,
    };
    if json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "hostile flood for {:.0} s: {} messages sent, {} good accepted, {} rejected {:?}; resident memory {:.0} MB at start, peak {:.0} MB, {:.0} MB at the end (queue bound {:.0} MB)",
            r.seconds, r.sent, r.accepted, r.rejected, r.rejected_by_kind, r.rss_start_mb, r.rss_peak_mb, r.rss_end_mb, r.queue_bound_mb
        );
    }
    Ok(())
}

fn header(run: &str, version: u16, role: Role) -> Header {
    Header {
        magic: MAGIC,
        version,
        run_id: run_id(run),
        sender: Sender { role, region: REGION.into(), index: 0 },
        incarnation: 1,
        seq: 0,
        policy_version: 0,
        sent_ns: 0,
    }
}

fn good_stats(run: &str, episodes: usize) -> Vec<u8> {
    let e = EpisodeStat { episodic_return: 1.0, length: 3, success: true };
    encode(&Message { header: header(run, WIRE_VERSION, Role::Actor), body: Body::Stats(EpisodeStats { episodes: vec![e; episodes] }) })
        .expect("encodes")
}

/// The flooder: puts hostile payloads on every channel of region A until `seconds` have
/// passed, without waiting for the receiver (congestion control `Drop`); prints how many.
pub fn peer(run: &str, endpoint: &str, seconds: f64) -> anyhow::Result<()> {
    let mut cfg = TransportConfig { backend: Backend::Zenoh, ..TransportConfig::default() };
    cfg.zenoh.connect = vec![endpoint.to_string()];
    let owner = SessionOwner { user: "actor-A", run, guards: &[], listens: false };
    let session = RawPutter::open(&cfg, &owner)?;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let good = good_stats(run, 3);
    let mut huge_len = good[..good.len() - 12].to_vec();
    huge_len.extend_from_slice(&[255; 12]);
    let mut nan = good_stats(run, 1);
    // The last episode ends in its return (f32), its length (varint) and its success (bool).
    let at = nan.len() - 6;
    nan[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let lies: Vec<Vec<u8>> = vec![
        huge_len,
        encode(&Message { header: header(run, WIRE_VERSION + 1, Role::Actor), body: Body::Stats(EpisodeStats { episodes: vec![] }) })
            .expect("encodes"),
        encode(&Message { header: header("another-run", WIRE_VERSION, Role::Actor), body: Body::Stats(EpisodeStats { episodes: vec![] }) })
            .expect("encodes"),
        nan,
        good_stats(run, geonav_common::wire::codec::MAX_EPISODES_PER_REPORT + 1),
    ];
    let random = |len: usize, rng: &mut rand_pcg::Pcg64| -> Vec<u8> {
        let mut v = vec![0u8; len];
        rng.fill_bytes(&mut v);
        v
    };
    let start = Instant::now();
    let mut sent = 0u64;
    let channels = [Channel::Exp, Channel::Stats, Channel::Ctl, Channel::Policy];
    while start.elapsed().as_secs_f64() < seconds {
        let channel = channels[rng.random_range(0..channels.len())];
        let limit = size_limit(channel).unwrap_or(cfg.zenoh.max_message_bytes);
        let id = if channel == Channel::Policy { "learner" } else { "0" };
        let key = format!("geonav/{run}/{}/{REGION}/{id}", channel.as_str());
        let (key, payload) = match rng.random_range(0..10) {
            0..=3 => (key, random(rng.random_range(1..=limit), &mut rng)),
            4 | 5 => (key, random(rng.random_range(limit..=2 * limit), &mut rng)),
            6 => (key, random(cfg.zenoh.max_message_bytes / 2, &mut rng)),
            7 => (key, lies[rng.random_range(0..lies.len())].clone()),
            _ => (format!("geonav/{run}/stats/{REGION}/0"), good.clone()),
        };
        if session.put(&key, payload) {
            sent += 1;
        }
    }
    drop(session);
    println!("{sent}");
    Ok(())
}
