//! `geonav bench leaks`: a learner and an actor of region A (the quick preset's setting, under
//! the supervisor, over ipc or zenoh) for `--minutes`, sampled every `--every-s`: each
//! process's resident memory, open file descriptors and sockets (a zenoh session's links are
//! sockets), and the iceoryx2 files on the machine (`/dev/shm`, `/tmp/iceoryx2`). The replay
//! buffer is kept small (`--buffer` transitions) so that it is full within the warm-up:
//! what grows after that is a leak, not the buffer filling. Writes `leaks.csv` and `rss.png`
//! (resident memory over time) into `--out` and prints each process's growth after the warm-up.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context;
use geonav_common::atomic_file::replace_file;
use geonav_common::config::override_arg;
use geonav_learner::status::LearnerStatus;
use geonav_report::curves::Curve;
use geonav_report::time_series::draw_time_series;
use serde::Serialize;

use geonav_common::config::ConfigSource;
use geonav_system::presets::Preset;
use geonav_system::run::PidsFile;
use geonav_system::topology::Topology;

/// One process at one moment.
#[derive(Clone, Debug, Serialize)]
struct Sample {
    minute: f64,
    process: String,
    pid: u32,
    rss_mib: f64,
    fds: usize,
    sockets: usize,
}

/// What one process did after the warm-up.
#[derive(Debug, Serialize)]
struct Growth {
    process: String,
    /// Resident memory at the first sample after the warm-up and at the last, MiB.
    rss_after_warmup_mib: f64,
    rss_end_mib: f64,
    rss_max_mib: f64,
    fds_min: usize,
    fds_max: usize,
    sockets_min: usize,
    sockets_max: usize,
    /// Restarts seen (a new pid): a restarted process starts its memory afresh.
    restarts: usize,
}

#[derive(Debug, Serialize)]
struct LeaksBench {
    backend: String,
    minutes: f64,
    warmup_minutes: f64,
    env_steps: u64,
    updates: u64,
    iceoryx2_files_after_warmup: usize,
    iceoryx2_files_end: usize,
    iceoryx2_files_max: usize,
    /// Once the run has stopped: what its processes did not clean up (and other users').
    iceoryx2_files_after_stop: usize,
    processes: Vec<Growth>,
    csv: PathBuf,
    figure: PathBuf,
}

/// The benchmark's options.
pub struct LeaksOptions<'a> {
    pub minutes: f64,
    pub every_s: f64,
    pub warmup_minutes: f64,
    pub backend: &'a str,
    pub buffer: u64,
    pub out: &'a Path,
    pub json: bool,
}

pub fn run(source: &ConfigSource, args: LeaksOptions<'_>) -> anyhow::Result<()> {
    for (flag, v) in [("--minutes", args.minutes), ("--every-s", args.every_s)] {
        anyhow::ensure!(v > 0.0 && v.is_finite(), "{flag} must be positive, got {v}");
    }
    anyhow::ensure!(
        (0.0..args.minutes).contains(&args.warmup_minutes),
        "--warmup-minutes must be at least 0 and below --minutes, got {}",
        args.warmup_minutes
    );
    let source = source.with_overrides([
        override_arg("transport.backend", &args.backend),
        override_arg("system.regions", &["A"]),
        override_arg("system.actors_per_region", &1),
        override_arg("system.wall_budget_s", &((args.minutes * 60.0).ceil() as u64)),
        override_arg("train.total_timesteps", &1_000_000_000u64),
        override_arg("td3.buffer_size", &args.buffer),
    ]);
    let config = source.load_over(&Preset::Quick.layers())?;
    std::fs::create_dir_all(args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let name = format!("bench-leaks-{}", std::process::id());
    let run_dir = args.out.join(&name);
    std::fs::create_dir_all(&run_dir)?;
    replace_file(&run_dir.join("config.toml"), config.to_toml().as_bytes())?;
    let topology = Topology::from_config(&config);
    let supervised = {
        let (config, name, run_dir) = (config.clone(), name.clone(), run_dir.clone());
        std::thread::spawn(move || geonav_system::run::supervise_run(&config, &name, &run_dir, &topology, "localhost", false, false))
    };
    let csv_path = args.out.join("leaks.csv");
    let mut csv = std::fs::File::create(&csv_path).with_context(|| format!("creating {}", csv_path.display()))?;
    writeln!(csv, "minute,process,pid,rss_mib,fds,sockets,iceoryx2_files,env_steps,updates")?;
    let (mut samples, mut iceoryx2) = (Vec::new(), Vec::new());
    let start = Instant::now();
    let mut next = Duration::ZERO;
    while !supervised.is_finished() {
        if start.elapsed() < next {
            std::thread::sleep(Duration::from_millis(200));
            continue;
        }
        next += Duration::from_secs_f64(args.every_s);
        let minute = start.elapsed().as_secs_f64() / 60.0;
        let files = iceoryx2_files();
        let status = LearnerStatus::read(&run_dir.join("A")).unwrap_or_default();
        let mut sampled = 0;
        for (process, pid) in PidsFile::read(&run_dir) {
            let Some(s) = sample(minute, &process, pid) else { continue };
            sampled += 1;
            writeln!(
                csv,
                "{minute:.2},{process},{pid},{:.1},{},{},{files},{},{}",
                s.rss_mib, s.fds, s.sockets, status.env_steps, status.updates
            )?;
            samples.push(s);
        }
        csv.flush()?;
        // Only while the processes run: a count taken as they stop is not the running one's.
        if sampled > 0 {
            iceoryx2.push((minute, files));
        }
    }
    let (ending, _) = supervised.join().map_err(|_| anyhow::anyhow!("the supervised run panicked"))??;
    let iceoryx2_files_after_stop = iceoryx2_files();
    tracing::info!(?ending, "the benchmark run ended");
    let status = LearnerStatus::read(&run_dir.join("A")).unwrap_or_default();
    let figure = args.out.join("rss.png");
    let series: Vec<Curve> = group(&samples)
        .into_iter()
        .map(|(process, s)| Curve { label: process, points: s.iter().map(|x| (x.minute, x.rss_mib)).collect() })
        .collect();
    let title = format!("Resident memory over {:.0} minutes ({}, a learner and an actor)", args.minutes, args.backend);
    draw_time_series(&figure, &series, &title, "Minutes", "Resident memory (MiB)")?;
    let after: Vec<usize> = iceoryx2.iter().filter(|(m, _)| *m >= args.warmup_minutes).map(|(_, f)| *f).collect();
    let bench = LeaksBench {
        backend: args.backend.into(),
        minutes: args.minutes,
        warmup_minutes: args.warmup_minutes,
        env_steps: status.env_steps,
        updates: status.updates,
        iceoryx2_files_after_warmup: after.first().copied().unwrap_or(0),
        iceoryx2_files_end: after.last().copied().unwrap_or(0),
        iceoryx2_files_max: after.iter().copied().max().unwrap_or(0),
        iceoryx2_files_after_stop,
        processes: group(&samples).into_iter().filter_map(|(p, s)| growth(&p, &s, args.warmup_minutes)).collect(),
        csv: csv_path,
        figure,
    };
    if args.json {
        println!("{}", serde_json::to_string(&bench)?);
    } else {
        print(&bench);
    }
    Ok(())
}

fn print(b: &LeaksBench) {
    println!(
        "{} for {:.0} min (warm-up {:.0} min): {} env steps, {} updates; iceoryx2 files {} after the warm-up, {} at the end (max {}), {} once stopped",
        b.backend,
        b.minutes,
        b.warmup_minutes,
        b.env_steps,
        b.updates,
        b.iceoryx2_files_after_warmup,
        b.iceoryx2_files_end,
        b.iceoryx2_files_max,
        b.iceoryx2_files_after_stop
    );
    for g in &b.processes {
        println!(
            "{:<10} RSS {:.1} -> {:.1} MiB (max {:.1}), fds {}-{}, sockets {}-{}, restarts {}",
            g.process, g.rss_after_warmup_mib, g.rss_end_mib, g.rss_max_mib, g.fds_min, g.fds_max, g.sockets_min, g.sockets_max, g.restarts
        );
    }
    println!("samples: {}, figure: {}", b.csv.display(), b.figure.display());
}

fn group(samples: &[Sample]) -> BTreeMap<String, Vec<Sample>> {
    let mut by: BTreeMap<String, Vec<Sample>> = BTreeMap::new();
    for s in samples {
        by.entry(s.process.clone()).or_default().push(s.clone());
    }
    by
}

/// A process's samples after the warm-up, summarised.
fn growth(process: &str, samples: &[Sample], warmup_minutes: f64) -> Option<Growth> {
    let after: Vec<&Sample> = samples.iter().filter(|s| s.minute >= warmup_minutes).collect();
    let (first, last) = (after.first()?, after.last()?);
    let restarts = samples.windows(2).filter(|w| w[0].pid != w[1].pid).count();
    Some(Growth {
        process: process.into(),
        rss_after_warmup_mib: first.rss_mib,
        rss_end_mib: last.rss_mib,
        rss_max_mib: after.iter().map(|s| s.rss_mib).fold(0.0, f64::max),
        fds_min: after.iter().map(|s| s.fds).min()?,
        fds_max: after.iter().map(|s| s.fds).max()?,
        sockets_min: after.iter().map(|s| s.sockets).min()?,
        sockets_max: after.iter().map(|s| s.sockets).max()?,
        restarts,
    })
}

/// Resident memory, open descriptors and sockets of `pid` (none once it is gone).
fn sample(minute: f64, process: &str, pid: u32) -> Option<Sample> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let rss_kib: f64 = status.lines().find_map(|l| l.strip_prefix("VmRSS:"))?.trim().trim_end_matches("kB").trim().parse().ok()?;
    let (mut fds, mut sockets) = (0, 0);
    for fd in std::fs::read_dir(format!("/proc/{pid}/fd")).ok()?.flatten() {
        fds += 1;
        if std::fs::read_link(fd.path()).is_ok_and(|t| t.to_string_lossy().starts_with("socket:")) {
            sockets += 1;
        }
    }
    Some(Sample { minute, process: process.into(), pid, rss_mib: rss_kib / 1024.0, fds, sockets })
}

/// Files iceoryx2 keeps on this machine: every entry of `/dev/shm` and every file under
/// `/tmp/iceoryx2`.
fn iceoryx2_files() -> usize {
    fn count(dir: &Path) -> usize {
        std::fs::read_dir(dir).map(|d| d.flatten().map(|e| if e.path().is_dir() { count(&e.path()) } else { 1 }).sum()).unwrap_or(0)
    }
    count(Path::new("/dev/shm")) + count(Path::new("/tmp/iceoryx2"))
}
