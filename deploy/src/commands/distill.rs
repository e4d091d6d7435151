//! `geonav distill`: the teachers of a run (its `<region>/` directories) into one student,
//! with the run's own config unless `--config` says otherwise.

use clap::Args;
use std::path::PathBuf;

use geonav_distiller::{DistillOptions, distill};
use geonav_learner::evaluation::teacher_policy;

use crate::cli::GlobalArgs;
use geonav_system::signals::{Interrupted, shutdown_on_signals};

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

pub fn run(global: &GlobalArgs, args: DistillArgs) -> anyhow::Result<()> {
    let run_config = args.teachers.join("config.toml");
    let mut source = global.source();
    if source.files.is_empty() && run_config.is_file() {
        source.files.push(run_config);
    }
    let config = source.load()?;
    geonav_system::roles::configure_runtime(&config.train);
    let regions = args.regions.clone().unwrap_or_else(|| config.system.regions.clone());
    let teachers = regions.iter().map(|r| (r.clone(), teacher_policy(&args.teachers.join(r), config.train.teacher))).collect();
    let out_dir = args.out.clone().unwrap_or_else(|| args.teachers.join("student"));
    let shutdown = shutdown_on_signals()?;
    let s = distill(&config.distiller(), &DistillOptions { teachers, out_dir: out_dir.clone(), resume: args.resume }, &shutdown)?;
    if args.json {
        println!("{}", serde_json::to_string(&s)?);
    } else {
        println!(
            "distilled {} teachers in {} rounds ({:.0} s); best round {}: mean validation SR {:.0} per mille",
            regions.len(),
            s.rounds,
            s.wall_s,
            s.best_round,
            s.best_validation_sr
        );
        for v in &s.validation {
            println!("  region {}: SR {:.0}, SPL {:.0} per mille", v.region, v.sr_permille, v.spl_permille);
        }
        println!("student: {} (geonav eval --policy {} --suite unknown)", s.policy.display(), out_dir.display());
    }
    if s.interrupted {
        return Err(Interrupted("the distillation was stopped by a signal; continue with --resume".into()).into());
    }
    Ok(())
}
