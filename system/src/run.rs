//! `geonav run`: the whole system on this machine. Resolves the config (preset, then --config,
//! then --set), writes it to `results/<run>/config.toml` (every process reads that file),
//! makes sure the grid cache exists, starts one learner and its actors per region under the
//! supervisor, shows one progress display, and writes `results/<run>/run_summary.json` and
//! the teachers' reward curves.
//!
//! `results/<run>/`: `config.toml`, `topology.toml`, `<region>/` (a learner's `progress.csv`
//! and its TensorBoard twin `events.out.tfevents.*`, `episodes.csv`, `checkpoints/`, `status.json`, `summary.json`), `logs/<process>.log`,
//! `figures/reward_curves.png`, `run_summary.json`.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context;
use geonav_common::Config;
use geonav_common::atomic_file::replace_file;
use geonav_common::config::{Backend, ConfigSource, override_arg};
use geonav_common::wire::message::Role;
use geonav_learner::distributed::LearnerSummary;
use geonav_learner::status::LearnerStatus;
use geonav_report::curves::{Curve, draw_reward_curves, read_episodes_csv};
use geonav_transport::security::{ROUTER_USER, user_of};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;

use crate::presets::Preset;
use crate::signals::stop_flag;
use crate::supervisor::{Backoff, Ending, Launch, Supervisor};
use crate::topology::{ProcessRole, ProcessSpec, Topology};

#[derive(Serialize)]
struct RunSummary {
    run: String,
    preset: String,
    transport: Backend,
    ending: String,
    wall_s: f64,
    /// Wall time of each stage: teachers, distillation, report.
    stages_s: Vec<(String, f64)>,
    learners: Vec<LearnerSummary>,
    student: Option<geonav_distiller::DistillSummary>,
    report: Option<PathBuf>,
    restarts: Vec<(String, u32)>,
}

/// The command line of one process.
pub fn launch(config_path: &Path, run: &str, run_dir: &Path, config: &Config, topology: &Topology, spec: &ProcessSpec) -> Launch {
    let mut args = vec!["--config".into(), config_path.display().to_string()];
    args.extend(topology.process_overrides(config, run, spec));
    let reward: Vec<String> = spec.reward.map(|m| vec!["--reward".into(), m.name().into()]).unwrap_or_default();
    let (role_args, restart_args) = match spec.role {
        ProcessRole::Learner => (
            vec![
                "learner".into(),
                "--run".into(),
                run.into(),
                "--region".into(),
                spec.region.clone(),
                "--out".into(),
                run_dir.join(spec.teacher()).display().to_string(),
                "--expect-actors".into(),
                topology.actors_of(&spec.teacher()).to_string(),
            ]
            .into_iter()
            .chain(reward.clone())
            .collect(),
            vec!["--resume".into()],
        ),
        ProcessRole::Actor => (
            vec![
                "actor".into(),
                "--run".into(),
                run.into(),
                "--region".into(),
                spec.region.clone(),
                "--index".into(),
                spec.index.to_string(),
            ]
            .into_iter()
            .chain(reward)
            .collect(),
            vec!["--restarted".into()],
        ),
        // The student learns from the teachers of reward.mode: one per region.
        ProcessRole::Distiller => {
            let regions: Vec<String> = topology
                .processes
                .iter()
                .filter(|g| g.role == ProcessRole::Learner && g.reward.is_none())
                .map(|g| g.region.clone())
                .collect();
            (
                vec![
                    "distill".into(),
                    "--teachers".into(),
                    run_dir.display().to_string(),
                    "--regions".into(),
                    regions.join(","),
                    "--json".into(),
                ],
                vec!["--resume".into()],
            )
        }
        ProcessRole::Router => {
            (vec!["router".into(), "--run".into(), run.into(), "--teachers".into(), topology.teachers().join(",")], vec![])
        }
    };
    args.extend(role_args);
    Launch { spec: spec.clone(), args, restart_args }
}

/// What `geonav run` is asked to do.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// `--config` and `--set`, laid over the preset.
    pub config: ConfigSource,
    pub preset: Preset,
    /// The transport backend, over `transport.backend`.
    pub transport: Option<Backend>,
    /// The run's name (default: `<preset>-<date>-<time>`).
    pub name: Option<String>,
    /// Where runs are written (`results`).
    pub results: PathBuf,
    /// A topology file; default: a learner and its actors per region of the config.
    pub topology: Option<PathBuf>,
    /// Continue the run from its checkpoints, with the config it was started with.
    pub resume: bool,
    /// Several seeds, one run each, then the report over them.
    pub seeds: Option<u32>,
    /// No progress display; JSON summaries on stdout.
    pub json: bool,
}

/// `geonav run`: one run (or `seeds` runs and their aggregate) on this machine, to the end.
pub fn run(args: RunOptions) -> anyhow::Result<()> {
    this_executable()?;
    let preset_name = args.preset.name();
    let name = args.name.clone().unwrap_or_else(|| {
        format!("{preset_name}-{}", chrono::DateTime::<chrono::Utc>::from(std::time::SystemTime::now()).format("%Y%m%d-%H%M%S"))
    });
    geonav_common::wire::keys::KeySpace::new(&name).map_err(|e| anyhow::anyhow!("--name: {e}"))?;
    let Some(seeds) = args.seeds else {
        return run_one(&args, &name, &args.results.join(&name), &[], args.resume, None);
    };
    anyhow::ensure!(seeds >= 1, "--seeds must be at least 1");
    anyhow::ensure!(args.topology.is_none(), "--seeds runs the default topology of each seed; it cannot be combined with --topology");
    let parent = args.results.join(&name);
    anyhow::ensure!(
        args.resume || !parent.exists(),
        "{} exists already: pass --resume to continue those runs, or another --name",
        parent.display()
    );
    // The first seed is the resolved config's train.seed; the others follow it.
    let first = resolve_config(&args, None, &[])?.train.seed;
    let mut dirs = Vec::new();
    for seed in first..first + seeds as u64 {
        let dir = parent.join(format!("s{seed}"));
        let finished = std::fs::read(dir.join("run_summary.json"))
            .ok()
            .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
            .is_some_and(|v| v["ending"] == "Finished");
        if finished {
            eprintln!("run {name}: seed {seed} finished already ({})", dir.display());
        } else {
            let resume = args.resume && dir.join("config.toml").exists();
            let hint = format!("`geonav run --seeds {seeds} --name {name} --resume` (with the same --preset, --config and --set)");
            run_one(&args, &format!("{name}-s{seed}"), &dir, &[override_arg("train.seed", &seed)], resume, Some(hint))?;
        }
        dirs.push(dir);
    }
    let aggregate = geonav_report::aggregate::write(&dirs, &parent, |dir| {
        let config = Config::load(Some(&dir.join("config.toml")), &[])?;
        geonav_report::report::write_report(dir, &config)
    })?;
    if args.json {
        println!("{}", serde_json::to_string(&aggregate)?);
    } else {
        println!("run {name}: {seeds} seeds; report over them: {}", parent.join("aggregate.md").display());
    }
    Ok(())
}

/// The config of a run: when resuming, the one it was started with (`resume_from`) plus --set;
/// else the preset, then --config, then --set. `extra` overrides go last.
fn resolve_config(args: &RunOptions, resume_from: Option<&Path>, extra: &[String]) -> anyhow::Result<Config> {
    let transport = args.transport.map(|b| override_arg("transport.backend", &b));
    let source = args.config.with_overrides(transport.into_iter().chain(extra.iter().cloned()));
    Ok(match resume_from {
        Some(path) => Config::load(Some(path), &source.overrides)?,
        None => source.load_over(&args.preset.layers())?,
    })
}

/// One run named `name` in `run_dir`, to the end: teachers, student, report. `resume_hint`:
/// how to continue it when interrupted, when not `geonav run --name NAME --resume`.
fn run_one(
    args: &RunOptions,
    name: &str,
    run_dir: &Path,
    extra: &[String],
    resume: bool,
    resume_hint: Option<String>,
) -> anyhow::Result<()> {
    let preset_name = args.preset.name();
    let config_path = run_dir.join("config.toml");
    if resume {
        anyhow::ensure!(config_path.exists(), "--resume: {} does not exist (no run named {name:?} there)", config_path.display());
    } else {
        anyhow::ensure!(!run_dir.exists(), "{} exists already: pass --resume to continue that run, or another --name", run_dir.display());
    }
    let mut config = resolve_config(args, resume.then_some(config_path.as_path()), extra)?;
    let mut topology = match &args.topology {
        Some(p) => Topology::load(p)?,
        None => Topology::from_config(&config),
    };
    topology.settle(&mut config)?;
    anyhow::ensure!(
        topology.has_host("localhost"),
        "this topology names hosts ({}): start it with `geonav up --topology FILE --host NAME` on each host",
        topology.host_names()
    );
    check_credentials(&config, &topology, "localhost")?;
    std::fs::create_dir_all(run_dir).with_context(|| format!("creating {}", run_dir.display()))?;
    let run_dir = run_dir.canonicalize()?;
    let config_path = run_dir.join("config.toml");
    replace_file(&config_path, config.to_toml().as_bytes())?;
    replace_file(&run_dir.join("topology.toml"), toml::to_string_pretty(&topology)?.as_bytes())?;
    let host = HostRun {
        config: &config,
        name,
        preset: preset_name,
        run_dir: &run_dir,
        topology: &topology,
        host: "localhost",
        resume,
        json: args.json,
        distil: true,
        resume_hint,
    };
    host.run()
}

/// What one host's supervisor does for a run: its processes, and (on the distiller's host)
/// the student and the report once the teachers are trained.
pub struct HostRun<'a> {
    pub config: &'a Config,
    pub name: &'a str,
    pub preset: &'a str,
    pub run_dir: &'a Path,
    pub topology: &'a Topology,
    pub host: &'a str,
    pub resume: bool,
    pub json: bool,
    /// Distil the student and write the report here once the teachers are trained.
    pub distil: bool,
    /// The command that continues an interrupted run, when not `geonav run --name NAME --resume`.
    pub resume_hint: Option<String>,
}

impl HostRun<'_> {
    /// Supervises this host's processes to the end, then the later stages; writes
    /// `run_summary.json` and prints the summary.
    pub fn run(&self) -> anyhow::Result<()> {
        let Self { config, name, preset: preset_name, run_dir, topology, host, resume, json, distil, ref resume_hint } = *self;
        let config = config.clone();
        let name = name.to_string();
        let regions: Vec<String> =
            topology.processes_of(host).iter().filter(|s| s.role == ProcessRole::Learner).map(ProcessSpec::teacher).collect();
        let start = std::time::Instant::now();
        let (mut ending, mut restarts) = supervise_run(&config, &name, run_dir, topology, host, resume, !json)?;
        let mut stages_s = vec![("teachers".to_string(), start.elapsed().as_secs_f64())];
        // The student: a supervised distiller process, once every teacher is trained.
        let mut student = None;
        if ending == Ending::Finished && distil {
            let t = std::time::Instant::now();
            if !json {
                eprintln!("run {name}: teachers trained; distilling the student");
            }
            let (e, r) = supervise_distiller(&config, &name, run_dir, topology, resume)?;
            (ending, restarts) = (e, [restarts, r].concat());
            student = std::fs::read(run_dir.join("student/summary.json")).ok().and_then(|b| serde_json::from_slice(&b).ok());
            stages_s.push(("distillation".into(), t.elapsed().as_secs_f64()));
        }
        let mut report = None;
        if ending == Ending::Finished && distil {
            let t = std::time::Instant::now();
            if !json {
                eprintln!("run {name}: evaluating every method and writing the report");
            }
            geonav_report::report::write_report(run_dir, &config)?;
            report = Some(run_dir.join("report.md"));
            stages_s.push(("report".into(), t.elapsed().as_secs_f64()));
        }
        let learners: Vec<LearnerSummary> = regions
            .iter()
            .filter_map(|r| std::fs::read(run_dir.join(r).join("summary.json")).ok().and_then(|b| serde_json::from_slice(&b).ok()))
            .collect();
        draw_teacher_curves(run_dir, &regions)?;
        let summary = RunSummary {
            run: name.clone(),
            preset: preset_name.into(),
            transport: config.transport.backend,
            ending: format!("{ending:?}"),
            wall_s: start.elapsed().as_secs_f64(),
            stages_s,
            learners,
            student,
            report,
            restarts,
        };
        let path = run_dir.join("run_summary.json");
        geonav_common::atomic_file::write_atomic(&path, &[serde_json::to_string_pretty(&summary)?.as_bytes()])
            .with_context(|| format!("writing {}", path.display()))?;
        if json {
            println!("{}", serde_json::to_string(&summary)?);
        } else {
            print_summary(&summary, run_dir);
        }
        match ending {
            Ending::Finished | Ending::WallBudget => Ok(()),
            Ending::Interrupted => {
                let hint = match resume_hint {
                    Some(hint) => hint.clone(),
                    None => format!("`geonav run --name {name} --resume` (or `geonav up` again)"),
                };
                anyhow::bail!("interrupted; checkpoints are in {}: continue with {hint}", run_dir.display())
            }
        }
    }
}

/// `figures/reward_curves.png`: the teachers' reward curves, from their `episodes.csv`.
fn draw_teacher_curves(run_dir: &Path, regions: &[String]) -> anyhow::Result<()> {
    let curves: Vec<Curve> = regions
        .iter()
        .filter_map(|r| {
            read_episodes_csv(&run_dir.join(r).join("episodes.csv")).ok().map(|points| Curve { label: format!("teacher {r}"), points })
        })
        .filter(|c| !c.points.is_empty())
        .collect();
    if !curves.is_empty() {
        std::fs::create_dir_all(run_dir.join("figures"))?;
        draw_reward_curves(&run_dir.join("figures/reward_curves.png"), &curves, "Teachers: reward curves", 100)?;
    }
    Ok(())
}

/// The run's summary for a terminal: a row per teacher, restarts, student, report.
fn print_summary(summary: &RunSummary, run_dir: &Path) {
    println!("run {}: {} after {:.0} s", summary.run, summary.ending, summary.wall_s);
    println!(
        "{:<12} {:>10} {:>10} {:>9} {:>12} {:>9} {:>9}",
        "teacher", "env steps", "updates", "episodes", "SR (recent)", "steps/s", "lag"
    );
    for l in &summary.learners {
        println!(
            "{:<12} {:>10} {:>10} {:>9} {:>9.0} ‰ {:>9.1} {:>9.1}",
            l.region,
            l.env_steps,
            l.updates,
            l.episodes,
            1000.0 * l.recent_success_rate,
            l.env_steps_per_s,
            l.mean_policy_lag
        );
    }
    let crashed: Vec<String> = summary.restarts.iter().filter(|(_, n)| *n > 0).map(|(p, n)| format!("{p} x{n}")).collect();
    if !crashed.is_empty() {
        println!("restarted: {}", crashed.join(", "));
    }
    if let Some(s) = &summary.student {
        println!("student: {} rounds, mean validation SR {:.0} per mille in the training regions", s.rounds, s.best_validation_sr);
    }
    if let Some(r) = &summary.report {
        println!("report: {}", r.display());
    }
    println!("outputs in {}", run_dir.display());
}

/// Starts the processes of this host for run `name` (config already written to
/// `run_dir/config.toml`) and supervises them to the end.
pub fn supervise_run(
    config: &Config,
    name: &str,
    run_dir: &Path,
    topology: &Topology,
    host: &str,
    resume: bool,
    show: bool,
) -> anyhow::Result<(Ending, Vec<(String, u32)>)> {
    // Build (or load) the grid cache once, before every process wants it.
    geonav_common::World::new(config.clone()).context("preparing the grid")?;
    let config_path = run_dir.join("config.toml");
    let specs = topology.processes_of(host);
    // Progress of the teachers whose learner runs here.
    let regions: Vec<String> = specs.iter().filter(|s| s.role == ProcessRole::Learner).map(ProcessSpec::teacher).collect();
    let sys = &config.system;
    let stop = stop_flag()?;
    let mut sup = supervisor_for(config, run_dir)?;
    if show {
        eprintln!("run {name}: {} processes over {:?}, outputs in {}", specs.len(), config.transport.backend, run_dir.display());
    }
    for spec in &specs {
        // A resumed run's processes continue earlier ones: each starts as a restart does (a
        // learner from its checkpoints, an actor on streams of its own).
        sup.start(launch(&config_path, name, run_dir, config, topology, spec), resume)?;
    }
    let mut display = Display::new(&regions, run_dir, config.train.total_timesteps, show);
    let wall = (sys.wall_budget_s > 0).then(|| Duration::from_secs(sys.wall_budget_s));
    let mut pids = PidsFile::new(run_dir);
    let result = sup.supervise(&stop, wall, |s| {
        pids.update(s);
        display.update()
    });
    display.finish();
    result
}

/// `processes.json`: the pid of every running process, rewritten when it changes (for
/// operators, `geonav chaos` and the fault tests).
pub struct PidsFile {
    path: PathBuf,
    last: Vec<(String, u32)>,
}

impl PidsFile {
    fn new(run_dir: &Path) -> Self {
        Self { path: run_dir.join("processes.json"), last: Vec::new() }
    }

    /// The pids of `run_dir`'s running processes, by name (none when it is missing or torn).
    pub fn read(run_dir: &Path) -> std::collections::BTreeMap<String, u32> {
        std::fs::read(run_dir.join("processes.json")).ok().and_then(|b| serde_json::from_slice(&b).ok()).unwrap_or_default()
    }

    fn update(&mut self, sup: &Supervisor) {
        let pids = sup.pids();
        if pids != self.last {
            let map: std::collections::BTreeMap<&str, u32> = pids.iter().map(|(n, p)| (n.as_str(), *p)).collect();
            if let Ok(text) = serde_json::to_string_pretty(&map) {
                let _ = geonav_common::atomic_file::write_atomic(&self.path, &[text.as_bytes()]);
            }
            self.last = pids;
        }
    }
}

/// A supervisor with the run's restart policy, logging into `run_dir/logs`; children get one
/// compute thread unless RAYON_NUM_THREADS says otherwise.
fn supervisor_for(config: &Config, run_dir: &Path) -> anyhow::Result<Supervisor> {
    let exe = this_executable()?;
    let sys = &config.system;
    let backoff = Backoff {
        first: Duration::from_millis(sys.restart_backoff_ms),
        max: Duration::from_millis(sys.restart_backoff_max_ms),
        max_restarts: sys.max_restarts,
        healthy_after: Duration::from_millis(sys.healthy_after_ms),
    };
    let envs =
        if std::env::var_os("RAYON_NUM_THREADS").is_none() { vec![("RAYON_NUM_THREADS".to_string(), "1".to_string())] } else { vec![] };
    Supervisor::new(exe, run_dir.join("logs"), envs, backoff)
}

/// Before anything starts: every zenoh process of `host` finds its certificate, key and
/// password (with the host's own `set` overrides applied), or the run stops with the missing
/// file named.
pub fn check_credentials(config: &Config, topology: &Topology, host: &str) -> anyhow::Result<()> {
    if config.transport.backend != Backend::Zenoh {
        return Ok(());
    }
    let sets = topology.hosts.get(host).map(|h| h.set.clone()).unwrap_or_default();
    let here = Config::load_layered(&[("the run's config", &config.to_toml())], None, &sets)?;
    for spec in topology.processes_of(host) {
        let user = match spec.role {
            ProcessRole::Learner => user_of(Role::Learner, &spec.teacher()),
            ProcessRole::Actor => user_of(Role::Actor, &spec.teacher()),
            ProcessRole::Router => ROUTER_USER.to_string(),
            ProcessRole::Distiller => continue,
        };
        geonav_transport::security::check_credentials(&here.transport.zenoh.security, &user)
            .with_context(|| format!("{} on host {host}", spec.name()))?;
    }
    Ok(())
}

/// The path of this executable, resolved once per process: children (and restarts) run the
/// binary at that path even after it has been rebuilt in place (the kernel then reports the
/// running image as "<path> (deleted)", which cannot be started).
pub fn this_executable() -> anyhow::Result<PathBuf> {
    static EXE: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    if let Some(p) = EXE.get() {
        return Ok(p.clone());
    }
    let p = std::env::current_exe().context("finding this executable")?;
    let p = match p.to_str().and_then(|s| s.strip_suffix(" (deleted)")) {
        Some(s) => PathBuf::from(s),
        None => p,
    };
    Ok(EXE.get_or_init(|| p).clone())
}

/// Runs the distiller as a supervised process (restarted with `--resume` if it crashes).
fn supervise_distiller(
    config: &Config,
    name: &str,
    run_dir: &Path,
    topology: &Topology,
    resume: bool,
) -> anyhow::Result<(Ending, Vec<(String, u32)>)> {
    let mut sup = supervisor_for(config, run_dir)?;
    let spec = ProcessSpec { role: ProcessRole::Distiller, region: "all".into(), reward: None, index: 0, host: "localhost".into() };
    sup.start(launch(&run_dir.join("config.toml"), name, run_dir, config, topology, &spec), resume)?;
    let stop = stop_flag()?;
    let mut pids = PidsFile::new(run_dir);
    sup.supervise(&stop, None, |s| pids.update(s))
}

/// One progress bar per region (on a terminal), or a line per region every 10 s (otherwise).
struct Display {
    bars: Vec<(String, ProgressBar)>,
    run_dir: PathBuf,
    plain: bool,
    last_plain: std::time::Instant,
    _multi: MultiProgress,
}

impl Display {
    fn new(regions: &[String], run_dir: &Path, total: u64, enabled: bool) -> Self {
        let multi = MultiProgress::with_draw_target(if enabled { ProgressDrawTarget::stderr() } else { ProgressDrawTarget::hidden() });
        let style =
            ProgressStyle::with_template("{prefix:>10} [{bar:30}] {pos:>7}/{len:7} {msg}").unwrap_or_else(|_| ProgressStyle::default_bar());
        let bars = regions
            .iter()
            .map(|r| {
                let b = multi.add(ProgressBar::new(total));
                b.set_style(style.clone());
                b.set_prefix(format!("teacher {r}"));
                (r.clone(), b)
            })
            .collect();
        let plain = enabled && multi.is_hidden();
        Self { bars, run_dir: run_dir.to_path_buf(), plain, last_plain: std::time::Instant::now(), _multi: multi }
    }

    fn update(&mut self) {
        let print_plain = self.plain && self.last_plain.elapsed() >= Duration::from_secs(10);
        for (region, bar) in &self.bars {
            let Some(s) = LearnerStatus::read(&self.run_dir.join(region)) else {
                continue;
            };
            let msg = format!(
                "{:>6.0} steps/s {:>5.0} upd/s  SR {:>4.0}‰  lag {:>4.0}  actors {}{}",
                s.env_steps_per_s,
                s.updates_per_s,
                1000.0 * s.recent_success_rate,
                s.policy_lag,
                s.actors_alive,
                if s.done { "  done" } else { "" }
            );
            bar.set_position(s.env_steps);
            if print_plain {
                eprintln!("teacher {region}: {}/{} env steps, {msg}", s.env_steps, s.total_timesteps);
            }
            bar.set_message(msg);
        }
        if print_plain {
            self.last_plain = std::time::Instant::now();
        }
    }

    fn finish(&mut self) {
        self.update();
        for (_, b) in &self.bars {
            b.finish_and_clear();
        }
    }
}
