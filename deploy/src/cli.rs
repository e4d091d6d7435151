//! The command-line interface: every subcommand and option, documented in `--help` and the README.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use geonav_common::{Config, World};

#[derive(Parser, Debug)]
#[command(name = "geonav", version, about = "Geomagnetic navigation with TD3 and multi-teacher policy distillation")]
pub struct Cli {
    #[command(flatten)]
    pub global: GlobalArgs,
    #[command(subcommand)]
    pub command: Command,
}

/// Options every subcommand takes.
#[derive(Args, Debug, Clone)]
pub struct GlobalArgs {
    /// A TOML config file (see docs/config.md); unknown keys are errors.
    #[arg(long, global = true, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Override one config key, e.g. `--set reward.alpha=20` (repeatable).
    #[arg(long = "set", global = true, value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Debug logging (or set RUST_LOG).
    #[arg(long, short, global = true)]
    pub verbose: bool,
}

impl GlobalArgs {
    /// The validated config.
    pub fn config(&self) -> anyhow::Result<Config> {
        Ok(Config::load(self.config.as_deref(), &self.overrides)?)
    }

    /// The world of the validated config.
    pub fn world(&self) -> anyhow::Result<World> {
        World::new(self.config()?).context("setting up the world")
    }
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// The geomagnetic field at a point, or (`field map`) the field over the map as a figure.
    Field(FieldArgs),
    /// Score a policy on a seeded task suite.
    Eval(EvalArgs),
    /// What a policy sees at the start of a suite's tasks: quantiles of every observation value.
    Observe(ObserveArgs),
    /// Train one agent in one region, in this process: TD3 (the paper's serial loop), or DQN
    /// (`--algo dqn`, the paper's §2.3 study, evaluated trained and untrained).
    Train(TrainArgs),
    /// Figures from logs.
    Plot(PlotArgs),
    /// Benchmarks.
    Bench(BenchArgs),
    /// Run the whole system on this machine: a learner and its actors per region, as separate
    /// processes, supervised (restarts with backoff, clean stop on Ctrl-C), with one progress
    /// display; then the distilled student and the report. Outputs in results/<run>/.
    Run(RunArgs),
    /// Start and supervise this host's processes of a multi-host topology (the same topology
    /// file, config and run name on every host; zenoh between them). The distiller's host
    /// then distils the student and writes the report. Run it again to continue.
    Up(UpArgs),
    /// A seeded random mix of faults (kill -9 actors and learners, pause learners) against a
    /// running run, then one account line: faults injected, batches produced, ingested, lost,
    /// duplicates, longest restart.
    Chaos(ChaosArgs),
    /// An embedded zenoh router (what `geonav up` starts on the host of a topology's
    /// `[router]`): routes between clients until SIGTERM.
    Router(RouterArgs),
    /// Make a test CA, a certificate and key per zenoh user (the router, each teacher's
    /// learner and actors) and a password file, for local use of
    /// `[transport.zenoh.security]`; prints the config table that uses them.
    Credentials(CredentialsArgs),
    /// One actor process: steps envs of its region and streams experience to its learner
    /// (what `geonav run` starts; usable on its own with the same --config).
    Actor(ActorArgs),
    /// One learner process: trains TD3 on its region's experience, publishes weights.
    Learner(LearnerArgs),
    /// Distil the teachers of a run into one student (TD3-STEPD).
    Distill(DistillArgs),
    /// Evaluate every method of a run on the same tasks and write report.md, results.json and
    /// the figures (the last stage of `geonav run`).
    Report(ReportArgs),
    /// Write a policy in another framework's layout (`--format torch`: PyTorch's `nn.Linear`
    /// names and `[out, in]` weights, with the observation and motion settings of --config).
    Export(ExportArgs),
}

/// Formats `geonav export` writes.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExportFormat {
    /// safetensors in PyTorch's layout (docs/python.md#exported-policies).
    Torch,
}

#[derive(Args, Debug)]
pub struct ExportArgs {
    /// The policy: a checkpoint, a run or checkpoint directory (its newest usable checkpoint),
    /// or a policy file.
    #[arg(long)]
    pub policy: PathBuf,
    #[arg(long, value_enum, default_value = "torch")]
    pub format: ExportFormat,
    /// The file to write.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Args, Debug)]
pub struct ReportArgs {
    /// The run directory (`results/<run>`); several (seeds) make one aggregate report in
    /// `--out` (each run's own `results.json`, or a fresh report where there is none).
    #[arg(required = true, num_args = 1..)]
    pub runs: Vec<PathBuf>,
    /// The directory of a report over several runs (`aggregate.md`, `aggregate.json`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Tasks per suite (default: report.tasks of the run's config).
    #[arg(long)]
    pub tasks: Option<usize>,
    /// Print the results as one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct DistillArgs {
    /// A run directory (`results/<run>`) whose `<region>/` directories hold the teachers.
    #[arg(long)]
    pub teachers: PathBuf,
    /// Regions to distil (default: system.regions).
    #[arg(long, value_delimiter = ',')]
    pub regions: Option<Vec<String>>,
    /// Output directory (default: <teachers>/student).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue from the newest usable checkpoint in --out.
    #[arg(long)]
    pub resume: bool,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// The built-in presets of `geonav run`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Preset {
    /// About a minute: every part runs, nothing is expected to be learned (CI).
    Smoke,
    /// The default: four tuned teachers, 40k env steps each.
    Quick,
    /// The quick preset plus sparse and extrinsic ablation teachers per region (Table 3-1 and
    /// Fig. 5.1 complete).
    Full,
    /// The paper's setting: 600k env steps per teacher.
    Paper,
    /// Beyond the paper: the quick budget, each policy a TD3 residual on the map-free
    /// parallel-approach controller.
    Residual,
}

#[derive(Args, Debug)]
pub struct RunArgs {
    /// The preset under --config and --set (configs/presets/<preset>.toml): smoke, quick,
    /// full, paper or residual.
    #[arg(long, value_enum, default_value_t = Preset::Quick)]
    pub preset: Preset,
    /// The transport: ipc (iceoryx2 shared memory) or zenoh (TCP). Default: transport.backend.
    #[arg(long)]
    pub transport: Option<String>,
    /// The run's name (default: <preset>-<date>-<time>); outputs go to <results>/<name>/.
    #[arg(long)]
    pub name: Option<String>,
    /// Where runs are written.
    #[arg(long, default_value = "results")]
    pub results: PathBuf,
    /// A topology file (see docs/system.md); default: a learner and system.actors_per_region
    /// actors for each of system.regions.
    #[arg(long, value_name = "FILE")]
    pub topology: Option<PathBuf>,
    /// Continue the run --name from its checkpoints, with the config it was started with.
    #[arg(long)]
    pub resume: bool,
    /// Run N seeds one after another (train.seed, train.seed + 1, ...), each a whole run in
    /// <results>/<name>/s<seed>/, then write the report over them (<results>/<name>/aggregate.md).
    #[arg(long, value_name = "N")]
    pub seeds: Option<u32>,
    /// No progress display; print the final summary as one JSON object (with --seeds: one per
    /// seed, then the aggregate report's).
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct ChaosArgs {
    /// The running run's directory (`results/<run>`, with its `processes.json`).
    #[arg(long)]
    pub run: PathBuf,
    /// How long to inject faults (it stops earlier when the run ends).
    #[arg(long, default_value_t = 1.0)]
    pub minutes: f64,
    /// Seed of the fault sequence.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Mean seconds between faults.
    #[arg(long, default_value_t = 5.0)]
    pub every_s: f64,
    /// Keep going until the run ends (its `run_summary.json`), through every stage, instead of
    /// stopping after --minutes; then check each teacher's budget.
    #[arg(long)]
    pub until_done: bool,
    /// A fault plan instead of the random mix: this many kill -9 of actors (with the other
    /// plan options; kinds not named are not injected).
    #[arg(long, value_name = "N")]
    pub actor_kills: Option<u64>,
    /// Planned kill -9 of learners.
    #[arg(long, value_name = "N")]
    pub learner_kills: Option<u64>,
    /// Planned SIGSTOP of learners (1-10 s each, then SIGCONT).
    #[arg(long, value_name = "N")]
    pub learner_pauses: Option<u64>,
    /// Planned kill -9 of the distiller (during distillation; only the random mix leaves it
    /// alone).
    #[arg(long, value_name = "N")]
    pub distiller_kills: Option<u64>,
    /// Least seconds between two distiller kills (so that it checkpoints in between).
    #[arg(long, default_value_t = 15.0)]
    pub distiller_every_s: f64,
    /// The run directory whose learners' progress paces a plan (default: --run): the teacher
    /// stage's faults are spread over its budget, never ahead of the learners' mean share of
    /// env steps done. A rollout host of a multi-host run names the learners' host's directory
    /// (or a copy of it); without any learner status the plan is not paced.
    #[arg(long, value_name = "RUN_DIR")]
    pub progress_from: Option<PathBuf>,
    /// Print the account as one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct RouterArgs {
    /// The run whose keys it routes (and guards, with access control on).
    #[arg(long)]
    pub run: String,
    /// The teachers whose processes it serves, comma-separated (`A,B,A-sparse`): the subjects
    /// of its access rules.
    #[arg(long, value_delimiter = ',', required = true)]
    pub teachers: Vec<String>,
}

#[derive(Args, Debug)]
pub struct CredentialsArgs {
    /// The directory to write into (created; files of the same names are replaced).
    #[arg(long)]
    pub out: PathBuf,
    /// Users and addresses from this topology: its teachers and its hosts' (and router's)
    /// addresses. Without it: the teachers of the config's regions, on this machine.
    #[arg(long, value_name = "FILE")]
    pub topology: Option<PathBuf>,
    /// The preset under --config and --set (for the teachers without a topology).
    #[arg(long, value_enum, default_value_t = Preset::Quick)]
    pub preset: Preset,
    /// More addresses (IP or DNS name) every certificate is valid for (repeatable).
    #[arg(long)]
    pub address: Vec<String>,
}

#[derive(Args, Debug)]
pub struct UpArgs {
    /// The topology file (docs/system.md#several-hosts): the same file on every host.
    #[arg(long, value_name = "FILE")]
    pub topology: PathBuf,
    /// This host: a name in the topology's [hosts] (or `localhost` without one).
    #[arg(long)]
    pub host: String,
    /// The preset under --config and --set (as for `geonav run`).
    #[arg(long, value_enum, default_value_t = Preset::Quick)]
    pub preset: Preset,
    /// The run's name, the same on every host (default: the topology file's stem).
    #[arg(long)]
    pub name: Option<String>,
    /// Where this host writes the run.
    #[arg(long, default_value = "results")]
    pub results: PathBuf,
    /// Check the config and topology, print the processes this host would start with their
    /// command lines, and exit.
    #[arg(long)]
    pub dry_run: bool,
    /// No progress display; print the final summary as one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct ActorArgs {
    /// The run's name (its key space: processes of other runs are never seen).
    #[arg(long)]
    pub run: String,
    /// The actor's region.
    #[arg(long)]
    pub region: String,
    /// The actor's index within its region.
    #[arg(long, default_value_t = 0)]
    pub index: u32,
    /// An ablation teacher's reward, sparse or extrinsic (default: reward.mode).
    #[arg(long)]
    pub reward: Option<String>,
    /// This process replaces an earlier one of the same actor (the supervisor passes it on a
    /// restart and on every start of a resumed run): it draws tasks and exploration noise of
    /// its own instead of flying the first life's again.
    #[arg(long)]
    pub restarted: bool,
}

#[derive(Args, Debug)]
pub struct LearnerArgs {
    /// The run's name.
    #[arg(long)]
    pub run: String,
    /// The learner's region.
    #[arg(long)]
    pub region: String,
    /// Output directory (logs, checkpoints, status.json, summary.json).
    #[arg(long)]
    pub out: PathBuf,
    /// Continue from the newest usable checkpoint in --out (a fresh start if there is none).
    #[arg(long)]
    pub resume: bool,
    /// Grant no credits until this many actors have joined (or system.join_grace_ms passed).
    #[arg(long, default_value_t = 0)]
    pub expect_actors: u32,
    /// An ablation teacher's reward, sparse or extrinsic (default: reward.mode).
    #[arg(long)]
    pub reward: Option<String>,
}

#[derive(Args, Debug)]
pub struct TrainArgs {
    /// Training region (a suite name: A, B, C, D, or any other suite, e.g. `atlantic`).
    #[arg(long)]
    pub region: String,
    /// The algorithm: td3 (the paper's, `[td3]`) or dqn (the §2.3 study, `[dqn]`).
    #[arg(long, value_enum, default_value_t = Algo::Td3)]
    pub algo: Algo,
    /// Reward design: sparse (TD3-SR), extrinsic (TD3-ER), shaped (TD3-ST). Default: reward.mode.
    #[arg(long)]
    pub reward: Option<String>,
    /// Env steps (default: train.total_timesteps).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Run seed (default: train.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory (default: results/train-<region>-<reward>-s<seed>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue from the newest usable checkpoint in --out.
    #[arg(long)]
    pub resume: bool,
    /// Tasks of the region's suite to evaluate the final policy on (0: skip; default 1000;
    /// with --algo dqn, per suite of the study, default dqn.eval_tasks).
    #[arg(long)]
    pub eval_tasks: Option<usize>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// The learning algorithm of `geonav train`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Algo {
    Td3,
    Dqn,
}

#[derive(Args, Debug)]
pub struct PlotArgs {
    #[command(subcommand)]
    pub what: PlotCommand,
}

#[derive(Subcommand, Debug)]
pub enum PlotCommand {
    /// Reward curves (Fig. 5.1 panel) from training runs, overlaid.
    Curves {
        /// Run directories or their episodes.csv files.
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// Output PNG.
        #[arg(long, default_value = "curves.png")]
        out: PathBuf,
        /// Figure title.
        #[arg(long, default_value = "Reward curves")]
        title: String,
        /// Moving-average window, episodes.
        #[arg(long, default_value_t = 100)]
        window: usize,
    },
}

#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct FieldArgs {
    #[command(subcommand)]
    pub map: Option<FieldCommand>,
    /// Longitude, degrees east (-180..360).
    #[arg(long, allow_negative_numbers = true)]
    pub lon: Option<f64>,
    /// Latitude, degrees north (-90..90).
    #[arg(long, allow_negative_numbers = true)]
    pub lat: Option<f64>,
    /// Date, YYYY-MM-DD (default: field.date of the config, 2025-01-01).
    #[arg(long)]
    pub date: Option<String>,
    /// Altitude above the WGS-84 ellipsoid, km (default: field.altitude_km, 0).
    #[arg(long, allow_negative_numbers = true)]
    pub alt_km: Option<f64>,
    /// Print one JSON object (keys x_nt, y_nt, z_nt, h_nt, f_nt, d_deg, i_deg).
    #[arg(long)]
    pub json: bool,
}

#[derive(Subcommand, Debug)]
pub enum FieldCommand {
    /// The paper's Fig. 3-2: total intensity over the map with the training regions.
    Map {
        /// Output PNG.
        #[arg(long, default_value = "field_map.png")]
        out: PathBuf,
        /// Draw the Atlantic study region's map instead.
        #[arg(long)]
        atlantic: bool,
    },
}

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// The policy: `oracle`, `parallel` (the map-free parallel-approach controller), a bionic
    /// baseline (`pso`, `afsa`, `de`, `ga`), or a checkpoint (a `.safetensors` file, a run
    /// directory or its `checkpoints/` directory: the newest usable checkpoint).
    #[arg(long)]
    pub policy: String,
    /// The suite: a training region (A, B, C, D), `unknown`, `long` or `atlantic`.
    #[arg(long)]
    pub suite: String,
    /// Number of tasks.
    #[arg(long, default_value_t = 1000)]
    pub tasks: usize,
    /// Suite seed: the same seed gives the same tasks for every policy.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Also decompose the paths' length beyond the straight line (heading error, overshoot,
    /// short steps) over the successful episodes (`excess` in the JSON).
    #[arg(long)]
    pub excess: bool,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct ObserveArgs {
    /// The suite: a training region (A, B, C, D), `unknown`, `long` or `atlantic`.
    #[arg(long)]
    pub suite: String,
    /// Number of tasks.
    #[arg(long, default_value_t = 2000)]
    pub tasks: usize,
    /// Suite seed (pick one no evaluation uses when the numbers choose a setting).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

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
