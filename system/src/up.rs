//! `geonav up --topology FILE --host NAME`: one host's share of a multi-host run. Every host
//! resolves the same config (preset, `--config`, `--set`) and topology, writes them into its
//! own `results/<run>/`, and supervises its processes. When `up` is started again on a host
//! (its `results/<run>/config.toml` is there), the run continues: learners resume from their
//! checkpoints and actors start as restarts do (on streams of their own). The distiller's host
//! then distils the student and writes the report from the teachers in its `results/<run>/`.

use std::path::PathBuf;

use anyhow::Context;
use geonav_common::atomic_file::replace_file;
use geonav_common::config::ConfigSource;

use crate::presets::Preset;
use crate::run::{HostRun, this_executable};
use crate::topology::Topology;

/// What `geonav up` is asked to do.
#[derive(Clone, Debug)]
pub struct UpOptions {
    /// `--config` and `--set`, laid over the preset (the same on every host).
    pub config: ConfigSource,
    pub preset: Preset,
    /// The topology file every host shares.
    pub topology: PathBuf,
    /// This host's name in it.
    pub host: String,
    /// The run's name (default: the topology file's stem).
    pub name: Option<String>,
    /// Where runs are written.
    pub results: PathBuf,
    /// Print each process's command line instead of starting it.
    pub dry_run: bool,
    /// No progress display; the summary as JSON.
    pub json: bool,
}

/// `geonav up`: this host's processes of a multi-host run, to the end.
pub fn run(args: UpOptions) -> anyhow::Result<()> {
    this_executable()?;
    let mut topology = Topology::load(&args.topology)?;
    anyhow::ensure!(
        topology.has_host(&args.host),
        "--host {:?} is not a host of {} (hosts: {})",
        args.host,
        args.topology.display(),
        topology.host_names()
    );
    let name = match &args.name {
        Some(n) => n.clone(),
        None => args.topology.file_stem().and_then(|s| s.to_str()).context("--name: the topology file has no usable name")?.to_string(),
    };
    geonav_common::wire::keys::KeySpace::new(&name).map_err(|e| anyhow::anyhow!("run name {name:?}: {e}"))?;
    let preset_name = args.preset.name();
    let mut config = args.config.load_over(&args.preset.layers())?;
    topology.settle(&mut config)?;
    if args.dry_run {
        let run_dir = args.results.join(&name);
        for spec in topology.processes_of(&args.host) {
            let l = crate::run::launch(&run_dir.join("config.toml"), &name, &run_dir, &config, &topology, &spec);
            println!("{}: geonav {}", spec.name(), l.args.join(" "));
        }
        return Ok(());
    }

    crate::run::check_credentials(&config, &topology, &args.host)?;
    let run_dir = args.results.join(&name);
    std::fs::create_dir_all(&run_dir).with_context(|| format!("creating {}", run_dir.display()))?;
    let run_dir = run_dir.canonicalize()?;
    let config_path = run_dir.join("config.toml");
    let text = config.to_toml();
    // The run was started on this host before (its config is here): check it and continue.
    let earlier_config = std::fs::read_to_string(&config_path).ok();
    let started_here_before = earlier_config.is_some();
    if let Some(old) = earlier_config {
        anyhow::ensure!(
            old == text,
            "{} holds another config: run {name:?} was started here with a different --preset, --config or --set (use the same inputs on every host and every start, or another --name)",
            config_path.display()
        );
    }
    replace_file(&config_path, text.as_bytes())?;
    replace_file(&run_dir.join("topology.toml"), toml::to_string_pretty(&topology)?.as_bytes())?;
    let distil = topology.distiller_host().as_deref() == Some(args.host.as_str());
    HostRun {
        config: &config,
        name: &name,
        preset: preset_name,
        run_dir: &run_dir,
        topology: &topology,
        host: &args.host,
        resume: started_here_before,
        json: args.json,
        distil,
        resume_hint: None,
    }
    .run()
}
