//! What a report holds (`results.json`): its tables' rows, the headline cells' episodes, and
//! the markdown table both the report of one run and the aggregate over several write.

use std::fmt::Write as _;
use std::path::PathBuf;

use geonav_common::metrics::{EpisodeMetrics, SuiteSummary};
use serde::{Deserialize, Serialize};

/// One row of a table: a method's SR and SPL per suite.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Row {
    pub method: String,
    pub cells: Vec<(String, f64, f64)>,
}

/// The episodes of a headline cell (each teacher in its own region, the student in the
/// unknown region and on long tasks), in task order: what a report over several runs pools.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EpisodeScores {
    pub method: String,
    pub suite: String,
    pub success: Vec<u8>,
    pub spl: Vec<f64>,
}

impl EpisodeScores {
    pub fn of(method: &str, suite: &str, episodes: &[EpisodeMetrics]) -> Self {
        Self {
            method: method.into(),
            suite: suite.into(),
            success: episodes.iter().map(|e| u8::from(e.success)).collect(),
            spl: episodes.iter().map(|e| e.spl).collect(),
        }
    }
}

/// Everything the report holds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ReportResults {
    pub run: String,
    pub tasks_per_suite: usize,
    pub suite_seed: u64,
    pub table_3_1: Vec<Row>,
    pub table_3_2: Vec<Row>,
    pub long_distance: Vec<Row>,
    pub evaluations: Vec<SuiteSummary>,
    pub figures: Vec<PathBuf>,
    #[serde(default)]
    pub headline_episodes: Vec<EpisodeScores>,
    /// The §2.3 DQN study (`dqn.study`), in `<run>/dqn/`.
    #[serde(default)]
    pub dqn_study: Option<crate::dqn_study::DqnStudy>,
    /// The impact assessment (`report.assess_tasks` above 0): every method at every world level.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub assessment: Option<crate::assess::Assessment>,
    /// The disturbed world's targets, for a config with a chain and a map-free bar.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub targets: Vec<crate::targets::TargetRow>,
}

/// A markdown table: a row per method, an SR and an SPL column per suite of `suites`, with the
/// cells as given (`(SR, SPL)` text per suite).
pub fn markdown_table(out: &mut String, suites: &[&str], rows: &[(String, Vec<(String, String)>)]) {
    if rows.is_empty() {
        return;
    }
    let _ = write!(out, "| method |");
    for suite in suites {
        let _ = write!(out, " {suite} SR ‰ | {suite} SPL ‰ |");
    }
    out.push('\n');
    out.push_str(&"|---".repeat(1 + 2 * suites.len()));
    out.push_str("|\n");
    for (method, cells) in rows {
        let _ = write!(out, "| {method} |");
        for (sr, spl) in cells {
            let _ = write!(out, " {sr} | {spl} |");
        }
        out.push('\n');
    }
}
