//! `geonav plot ...`: figures from logs.

use clap::{Args, Subcommand};

use std::path::PathBuf;

use geonav_report::curves::{Curve, draw_reward_curves, read_episodes_csv};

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

pub fn run(args: PlotArgs) -> anyhow::Result<()> {
    match args.what {
        PlotCommand::Curves { runs, out, title, window } => {
            let mut curves = Vec::new();
            for run in runs {
                let csv: PathBuf = if run.is_dir() { run.join("episodes.csv") } else { run.clone() };
                let label = if run.is_dir() { run.file_name() } else { run.parent().and_then(|p| p.file_name()) }
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_else(|| csv.display().to_string());
                curves.push(Curve { label, points: read_episodes_csv(&csv)? });
            }
            draw_reward_curves(&out, &curves, &title, window.max(1))?;
            println!("{}", out.display());
            Ok(())
        }
    }
}
