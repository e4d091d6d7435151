//! `geonav bench ...`: the benchmarks of `geonav_bench`.

use std::path::PathBuf;

use clap::{Args, Subcommand};

use geonav_common::config::SecureLink;

use crate::cli::GlobalArgs;

#[derive(Args, Debug)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub what: BenchCommand,
}

#[derive(Subcommand, Debug)]
pub enum BenchCommand {
    /// Env steps per second on one thread with random actions, and grid build time.
    Env {
        /// Env steps to time.
        #[arg(long, default_value_t = 20_000_000)]
        steps: u64,
        /// Suite the env draws tasks from.
        #[arg(long, default_value = "A")]
        suite: String,
        /// Skip timing a fresh grid build (it takes seconds).
        #[arg(long)]
        no_build: bool,
        /// Also time the ideal world (this config with `world.level = "L0"` over it) for this
        /// many rounds, in turn with this config's, and print this config's rate as a share of
        /// the ideal world's, round by round (e.g. with `--set world.level=L2`).
        #[arg(long, value_name = "ROUNDS")]
        beside_ideal: Option<u32>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// What one disturbed reading costs, part by part (Sq's time terms and its field, the storm,
    /// the noise, the conversion to components and back, the whole reading), ns per call on one
    /// thread: where a disturbed env step's extra time goes. Needs a level, e.g.
    /// `--set world.level=L2`.
    Reading {
        /// Calls to time per part.
        #[arg(long, default_value_t = 2_000_000)]
        calls: u64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Env steps per second from Python (`geonav.NavEnv`, one call per step, and
    /// `geonav.NavVectorEnv`, one call per N steps): runs `python -m geonav.bench` with an
    /// interpreter that has the geonav package installed (docs/python.md).
    Python {
        /// The Python interpreter (a venv's `bin/python` with `pip install ./python`).
        #[arg(long, default_value = "python3")]
        python: std::path::PathBuf,
        /// Steps to time for each env (best of three repeats).
        #[arg(long, default_value_t = 200_000)]
        steps: u64,
        /// Envs of the vector env.
        #[arg(long, default_value_t = 64)]
        num_envs: usize,
        /// Suite the envs draw tasks from.
        #[arg(long, default_value = "A")]
        suite: String,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// What training from Python costs beside the CLI: the same `geonav train` (one region,
    /// `--config` and `--set` as given, no final evaluation) run as `geonav train` and as
    /// `geonav.train` in turn, ABBA order, each pair's wall times side by side.
    PythonTrain {
        /// The Python interpreter (a venv's `bin/python` with `pip install ./python`).
        #[arg(long, default_value = "python3")]
        python: std::path::PathBuf,
        /// Env steps of each training.
        #[arg(long, default_value_t = 20_000)]
        steps: u64,
        /// Training region.
        #[arg(long, default_value = "A")]
        region: String,
        /// Pairs of trainings (CLI and Python), ABBA order.
        #[arg(long, default_value_t = 2)]
        pairs: usize,
        /// `OPENBLAS_NUM_THREADS` of the Python side: the size of numpy's BLAS thread pool in
        /// the training process (0: leave the environment as it is).
        #[arg(long, default_value_t = 0)]
        blas_threads: usize,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// TD3 updates per second with the paper's sizes on a filled replay buffer.
    Td3 {
        /// Candle compute threads.
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// Updates to time.
        #[arg(long, default_value_t = 1000)]
        updates: u64,
        /// Also time the state of real training: a learner's checkpoint (file, run directory
        /// or checkpoints/ directory) with its optimiser moments and, if saved, its replay.
        #[arg(long)]
        from: Option<std::path::PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Transitions per second between two processes over a transport, and batch latency
    /// p50/p99 under full load (keys transitions_per_s, latency_p50_us, latency_p99_us).
    Transport {
        /// ipc or zenoh.
        #[arg(long, default_value = "ipc")]
        backend: String,
        /// Batches to send.
        #[arg(long, default_value_t = 100_000)]
        batches: u64,
        /// Transitions per batch (at most 256).
        #[arg(long, default_value_t = 256)]
        batch: u32,
        /// zenoh with TLS, mutual TLS, passwords and access rules (a test CA made for the run).
        #[arg(long)]
        secured: bool,
        /// The protocol of `--secured` links: quic or tls (TLS over TCP), as
        /// `transport.zenoh.security.link`.
        #[arg(long, default_value = "quic")]
        link: SecureLink,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Resident memory of a learner's zenoh subscribers under a flood of hostile traffic
    /// (garbage of every size, lying messages), draining and not draining in turn, against
    /// the bound of its queues (keys rss_peak_mb, queue_bound_mb).
    Hostile {
        /// How long to flood.
        #[arg(long, default_value_t = 20.0)]
        seconds: f64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// The flooding side of `bench hostile` (started by it).
    #[command(hide = true)]
    HostilePeer {
        #[arg(long)]
        run: String,
        #[arg(long)]
        endpoint: String,
        #[arg(long)]
        seconds: f64,
    },
    /// The receiving side of `bench transport` (started by it).
    #[command(hide = true)]
    TransportPeer {
        #[arg(long)]
        backend: String,
        #[arg(long)]
        run: String,
        #[arg(long)]
        batches: u64,
        #[arg(long)]
        endpoint: Option<String>,
        #[arg(long)]
        credentials: Option<PathBuf>,
    },
    /// Env steps per second of the whole actor-learner loop (one region, real processes), with
    /// updates on and with updates off (keys env_steps_per_s, updates_per_s).
    System {
        /// Actor processes.
        #[arg(long, default_value_t = 1)]
        actors: u32,
        /// Teachers at once (1-4, regions A-D): with 2 or more, the quick preset's learners as
        /// `geonav run` trains them, against as many concurrent `bench td3` processes.
        #[arg(long, default_value_t = 1)]
        teachers: usize,
        /// Updates to time with updates on (after a 1,000-step warm-up).
        #[arg(long, default_value_t = 2_000)]
        updates: u64,
        /// Env steps to time with updates off.
        #[arg(long, default_value_t = 200_000)]
        steps: u64,
        /// ipc or zenoh.
        #[arg(long, default_value = "ipc")]
        backend: String,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// A learner and an actor for an hour (by default), sampled every minute: resident memory,
    /// file descriptors, sockets and iceoryx2 files must stay flat after the warm-up; writes
    /// `leaks.csv` and `rss.png` into --out (docs/performance.md#memory-over-an-hour).
    Leaks {
        /// How long the learner and the actor run.
        #[arg(long, default_value_t = 60.0)]
        minutes: f64,
        /// Seconds between samples.
        #[arg(long, default_value_t = 60.0)]
        every_s: f64,
        /// Minutes before growth counts (the grid, the networks and the replay are allocated).
        #[arg(long, default_value_t = 10.0)]
        warmup_minutes: f64,
        /// ipc or zenoh.
        #[arg(long, default_value = "ipc")]
        backend: String,
        /// Replay buffer size, small so that it is full within the warm-up.
        #[arg(long, default_value_t = 20_000)]
        buffer: u64,
        /// Where the run, `leaks.csv` and `rss.png` go.
        #[arg(long, default_value = "results/bench-leaks")]
        out: PathBuf,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Train TD3 on Pendulum-v1 and print the mean return of 10 evaluation episodes.
    Pendulum {
        /// Env steps.
        #[arg(long, default_value_t = 20_000)]
        steps: u64,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output directory (default: a temporary directory).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(global: &GlobalArgs, args: BenchArgs) -> anyhow::Result<()> {
    let source = global.source();
    match args.what {
        BenchCommand::Env { steps, suite, no_build, beside_ideal, json } => {
            geonav_bench::env::env(&source, steps, &suite, no_build, beside_ideal, json)
        }
        BenchCommand::Reading { calls, json } => geonav_bench::reading::reading(&source, calls, json),
        BenchCommand::Python { python, steps, num_envs, suite, json } => {
            geonav_bench::python::python(&python, steps, num_envs, &suite, json)
        }
        BenchCommand::PythonTrain { python, steps, region, pairs, blas_threads, json } => {
            geonav_bench::python::python_train(&python, &source, steps, &region, pairs, blas_threads, json)
        }
        BenchCommand::Td3 { threads, updates, from, json } => geonav_bench::td3::td3(&source, threads, updates, from.as_deref(), json),
        BenchCommand::Pendulum { steps, seed, out, json } => geonav_bench::pendulum::pendulum(steps, seed, out, json),
        BenchCommand::Transport { backend, batches, batch, secured, link, json } => {
            geonav_bench::transport::run(&backend, batches, batch, secured, link, json)
        }
        BenchCommand::TransportPeer { backend, run, batches, endpoint, credentials } => {
            geonav_bench::transport::peer(&backend, &run, batches, endpoint, credentials)
        }
        BenchCommand::Leaks { minutes, every_s, warmup_minutes, backend, buffer, out, json } => geonav_bench::leaks::run(
            &source,
            geonav_bench::leaks::LeaksOptions { minutes, every_s, warmup_minutes, backend: &backend, buffer, out: &out, json },
        ),
        BenchCommand::Hostile { seconds, json } => geonav_bench::hostile::run(seconds, json),
        BenchCommand::HostilePeer { run, endpoint, seconds } => geonav_bench::hostile::peer(&run, &endpoint, seconds),
        BenchCommand::System { actors, teachers, updates, steps, backend, json } => {
            geonav_bench::system::run(&source, actors, teachers, updates, steps, &backend, json)
        }
    }
}
