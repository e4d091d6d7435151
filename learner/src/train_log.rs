//! The CSV logs every training loop writes (serial and distributed): `progress.csv` with
//! cleanrl's metric names (and, with `train.tensorboard`, the same rows as TensorBoard
//! scalars in an event file beside it), and `episodes.csv`, one row per episode.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::Path;

use geonav_common::error_context::Context;
use geonav_common::tensorboard::{EventWriter, row_scalars};

use crate::evaluation::Evaluation;
use crate::td3::UpdateStats;

/// Column names of `progress.csv` (the distributed learner appends [`SYSTEM_COLUMNS`]).
/// `eval/sr` and `eval/spl` (per mille, on the validation set) are empty in rows without an
/// evaluation.
pub const PROGRESS_COLUMNS: [&str; 11] = [
    "global_step",
    "updates",
    "episodes",
    "charts/episodic_return",
    "charts/success_rate",
    "losses/qf1_loss",
    "losses/qf2_loss",
    "losses/actor_loss",
    "charts/SPS",
    "eval/sr",
    "eval/spl",
];

/// The distributed learner's extra `progress.csv` columns: throughput, policy lag, and what
/// the transport dropped or refused.
pub const SYSTEM_COLUMNS: [&str; 7] = [
    "charts/updates_per_s",
    "charts/policy_lag",
    "transport/duplicates",
    "transport/gaps",
    "transport/rejected",
    "transport/send_failures",
    "actors/alive",
];

/// Column names of `episodes.csv`.
pub const EPISODE_COLUMNS: [&str; 5] = ["episode", "global_step", "return", "length", "success"];

/// Means over the updates and episodes since the last log row.
#[derive(Default)]
pub struct Window {
    returns: (f64, u64),
    qf1: (f64, u64),
    qf2: (f64, u64),
    actor: (f64, u64),
    eval: Option<Evaluation>,
}

fn add(acc: &mut (f64, u64), x: f64) {
    acc.0 += x;
    acc.1 += 1;
}

fn mean((sum, n): (f64, u64)) -> String {
    if n == 0 { String::new() } else { format!("{}", sum / n as f64) }
}

impl Window {
    pub fn record_update(&mut self, u: &UpdateStats) {
        add(&mut self.qf1, u.qf1_loss as f64);
        add(&mut self.qf2, u.qf2_loss as f64);
        if let Some(a) = u.actor_loss {
            add(&mut self.actor, a as f64);
        }
    }

    /// An evaluation on the validation set (the row shows the last one of its interval).
    pub fn record_eval(&mut self, e: Evaluation) {
        self.eval = Some(e);
    }

    pub fn record_return(&mut self, r: f64) {
        add(&mut self.returns, r);
    }

    /// The first [`PROGRESS_COLUMNS`] of a row, comma-separated.
    pub fn row(&self, env_steps: u64, updates: u64, episodes: u64, success_rate: f64, sps: f64) -> String {
        let (eval_sr, eval_spl) =
            self.eval.map_or((String::new(), String::new()), |e| (format!("{}", e.sr_permille), format!("{:.1}", e.spl_permille)));
        format!(
            "{env_steps},{updates},{episodes},{},{success_rate},{},{},{},{sps:.1},{eval_sr},{eval_spl}",
            mean(self.returns),
            mean(self.qf1),
            mean(self.qf2),
            mean(self.actor)
        )
    }
}

/// Opens a CSV log, writing `header` unless appending to an existing file.
pub fn open_csv(path: &Path, header: &[&str], append: bool) -> crate::error::Result<File> {
    let exists = append && path.exists();
    let mut f = OpenOptions::new()
        .create(true)
        .append(append)
        .write(true)
        .truncate(!append)
        .open(path)
        .context_of(|| format!("opening {}", path.display()))?;
    if !exists {
        writeln!(f, "{}", header.join(",")).context_of(|| format!("writing {}", path.display()))?;
    }
    Ok(f)
}

/// `progress.csv`, and its rows again as TensorBoard scalars (tags the column names, step the
/// first column) when an event writer is attached.
pub struct ProgressLog {
    csv: File,
    path: std::path::PathBuf,
    header: Vec<String>,
    events: Option<EventWriter>,
}

impl ProgressLog {
    /// Opens `dir/progress.csv` (appending on resume) and, with `tensorboard`, a new event
    /// file in `dir`.
    pub fn open(dir: &Path, header: &[&str], append: bool, tensorboard: bool) -> crate::error::Result<Self> {
        let path = dir.join("progress.csv");
        let csv = open_csv(&path, header, append)?;
        let events = if tensorboard {
            Some(EventWriter::create(dir).context_of(|| format!("creating an event file in {}", dir.display()))?)
        } else {
            None
        };
        Ok(Self { csv, path, header: header.iter().map(|h| h.to_string()).collect(), events })
    }

    /// Appends one row (comma-separated, in the header's order) and flushes both files.
    pub fn write_row(&mut self, row: &str) -> crate::error::Result<()> {
        writeln!(self.csv, "{row}").and_then(|()| self.csv.flush()).context_of(|| format!("writing {}", self.path.display()))?;
        if let Some(events) = &mut self.events
            && let Some((step, values)) = row_scalars(&self.header, row)
        {
            events
                .scalars(step, &values)
                .and_then(|()| events.flush())
                .context_of(|| format!("writing the event file beside {}", self.path.display()))?;
        }
        Ok(())
    }
}
