//! `geonav distill`: the teachers of a run (its `<region>/` directories) into one student,
//! with the run's own config unless `--config` says otherwise.

use geonav_common::Config;
use geonav_distiller::{DistillOptions, distill};
use geonav_learner::evaluation::teacher_policy;

use crate::cli::{DistillArgs, GlobalArgs};
use crate::signals::{Interrupted, stop_flag};

pub fn run(global: &GlobalArgs, args: DistillArgs) -> anyhow::Result<()> {
    let run_config = args.teachers.join("config.toml");
    let config_path = global.config.clone().or_else(|| run_config.is_file().then_some(run_config));
    let config = Config::load(config_path.as_deref(), &global.overrides)?;
    crate::roles::configure_runtime(&config.train);
    let regions = args.regions.clone().unwrap_or_else(|| config.system.regions.clone());
    let teachers = regions.iter().map(|r| (r.clone(), teacher_policy(&args.teachers.join(r), config.train.teacher))).collect();
    let out_dir = args.out.clone().unwrap_or_else(|| args.teachers.join("student"));
    let stop = stop_flag()?;
    let s = distill(&config, &DistillOptions { teachers, out_dir: out_dir.clone(), resume: args.resume }, &stop)?;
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
