//! The CSV logs every training loop writes (serial and distributed): `progress.csv` with
//! cleanrl's metric names (and, with `train.tensorboard`, the same rows as TensorBoard
//! scalars in an event file beside it), and `episodes.csv`, one row per episode.

use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::Path;

use geonav_common::atomic_file::replace_file;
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

/// Opens a CSV log: a new one with `header`, or, for a run resumed from a checkpoint at env
/// step `resumed_at`, the existing one cut back to what it held at that checkpoint (see
/// [`rows_up_to`]), to be appended to.
pub fn open_csv(path: &Path, header: &[&str], resumed_at: Option<u64>) -> crate::error::Result<File> {
    if let Some(step) = resumed_at
        && path.exists()
    {
        let text = fs::read_to_string(path).context_of(|| format!("reading {}", path.display()))?;
        let kept = rows_up_to(&text, step);
        if kept.len() != text.len() {
            tracing::info!(path = %path.display(), dropped_bytes = text.len() - kept.len(), "log cut back to its checkpoint");
            replace_file(path, kept.as_bytes())?;
        }
        if !kept.is_empty() {
            return Ok(OpenOptions::new().append(true).open(path).context_of(|| format!("opening {}", path.display()))?);
        }
    }
    let mut f = File::create(path).context_of(|| format!("creating {}", path.display()))?;
    writeln!(f, "{}", header.join(",")).context_of(|| format!("writing {}", path.display()))?;
    Ok(f)
}

/// What a log held when its run was checkpointed at env step `step`: the header and every
/// complete row whose `global_step` is at most `step`. A torn last line goes, and so do the rows
/// logged after the checkpoint, which the resumed run logs again.
pub fn rows_up_to(text: &str, step: u64) -> String {
    geonav_common::resumed_log::rows_where(text, "global_step", |s| s <= step)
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
    /// Opens `dir/progress.csv` (on resume, cut back to its checkpoint at `resumed_at` and
    /// appended to) and, with `tensorboard`, a new event file in `dir`.
    pub fn open(dir: &Path, header: &[&str], resumed_at: Option<u64>, tensorboard: bool) -> crate::error::Result<Self> {
        let path = dir.join("progress.csv");
        let csv = open_csv(&path, header, resumed_at)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_resumed_log_keeps_the_rows_up_to_its_checkpoint_and_drops_a_torn_line() {
        let text = "global_step,updates\n100,0\n200,100\n300,200\n40";
        assert_eq!(rows_up_to(text, 200), "global_step,updates\n100,0\n200,100\n");
        assert_eq!(rows_up_to(text, 1000), "global_step,updates\n100,0\n200,100\n300,200\n");
        // The step may be any column (episodes.csv has it second).
        assert_eq!(rows_up_to("episode,global_step\n1,50\n2,150\n", 100), "episode,global_step\n1,50\n");
        // A torn header is no log at all.
        assert_eq!(rows_up_to("global_st", 100), "");
    }

    #[test]
    fn open_csv_cuts_a_resumed_log_back_and_appends_after_it() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("progress.csv");
        std::fs::write(&path, "global_step,updates\n100,0\n200,100\n30").unwrap();
        let mut f = open_csv(&path, &["global_step", "updates"], Some(100)).unwrap();
        writeln!(f, "200,50").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "global_step,updates\n100,0\n200,50\n");
        // A fresh run starts the log again.
        drop(open_csv(&path, &["global_step", "updates"], None).unwrap());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "global_step,updates\n");
    }
}
