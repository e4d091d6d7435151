//! `geonav report RUN...`: one run's report, or the report over several
//! (`geonav_report::report`, `geonav_report::aggregate`).

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use geonav_report::report::write_report;
use geonav_report::results::ReportResults;

use crate::cli::GlobalArgs;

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

pub fn run(global: &GlobalArgs, args: ReportArgs) -> anyhow::Result<()> {
    let report_one = |run_dir: &Path| -> anyhow::Result<ReportResults> {
        let mut config = global.source_of_run(run_dir).load()?;
        if let Some(n) = args.tasks {
            config.report.tasks = n;
        }
        write_report(run_dir, &config)
    };
    if let [one] = args.runs.as_slice() {
        // A single run's report goes into the run: an `--out` would be silently ignored.
        if let Some(out) = &args.out {
            anyhow::bail!(
                "--out {} is the directory of a report over several runs; the report of one run is written into {}",
                out.display(),
                one.display()
            );
        }
        let r = report_one(one)?;
        if args.json {
            println!("{}", serde_json::to_string(&r)?);
        } else {
            println!("report: {}", one.join("report.md").display());
        }
        return Ok(());
    }
    let out = args.out.clone().context("several runs need --out DIR for the aggregate report")?;
    let a = geonav_report::aggregate::write(&args.runs, &out, report_one)?;
    if args.json {
        println!("{}", serde_json::to_string(&a)?);
    } else {
        println!("report over {} runs: {}", a.runs.len(), out.join("aggregate.md").display());
    }
    Ok(())
}
