//! `geonav report RUN1 RUN2 ...`: the tables of several runs (seeds) in one report, every cell
//! as the mean and the range (min-max) over the runs, plus, for the headline cells (each
//! teacher in its own region, the student in the unknown region and on long tasks), the
//! interquartile mean with a 95% bootstrap interval, as rliable computes them:
//!
//! - the scores of a headline cell form a runs x tasks matrix (every run is scored on the same
//!   seeded tasks), one value per episode (SPL, or success as 0/1);
//! - IQM: the mean of the middle half of all the matrix's values (scipy's `trim_mean(x, 0.25)`:
//!   `floor(n / 4)` values cut from each end); for SR, whose values are 0 or 1, the plain mean
//!   is reported, since a trimmed mean of a 0/1 variable is 0 or 1;
//! - the interval: a stratified bootstrap, for each task a draw of runs with replacement, 2000
//!   resamples, the 2.5th and 97.5th percentiles of the statistic (seeded, so reproducible).
//!
//! Each run's own `results.json` (written by `geonav report RUN` or `geonav run`) is used as it
//! is; a run without one is evaluated first.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use geonav_common::task::derive_seed;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

use crate::results::{EpisodeScores, ReportResults, Row, markdown_table};

/// Bootstrap resamples of a headline interval.
const RESAMPLES: usize = 2000;

/// Mean and range of one cell over the runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Spread {
    pub mean: f64,
    pub min: f64,
    pub max: f64,
}

impl Spread {
    pub fn of(values: &[f64]) -> Self {
        let mean = values.iter().sum::<f64>() / values.len().max(1) as f64;
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Self { mean, min, max }
    }
}

/// One aggregated cell: SR and SPL over the runs.
#[derive(Clone, Debug, Serialize)]
pub struct Cell {
    pub suite: String,
    pub sr: Spread,
    pub spl: Spread,
}

/// One aggregated row.
#[derive(Clone, Debug, Serialize)]
pub struct AggregateRow {
    pub method: String,
    pub cells: Vec<Cell>,
}

/// A headline cell's pooled statistics, per mille.
#[derive(Clone, Debug, Serialize)]
pub struct Headline {
    pub method: String,
    pub suite: String,
    pub runs: usize,
    pub tasks: usize,
    pub sr_mean: f64,
    pub sr_ci95: (f64, f64),
    pub spl_iqm: f64,
    pub spl_iqm_ci95: (f64, f64),
}

/// The aggregate report.
#[derive(Clone, Debug, Serialize)]
pub struct Aggregate {
    pub runs: Vec<String>,
    pub table_3_1: Vec<AggregateRow>,
    pub table_3_2: Vec<AggregateRow>,
    pub long_distance: Vec<AggregateRow>,
    pub headlines: Vec<Headline>,
}

/// scipy's `trim_mean(values, 0.25)`: the mean after cutting `floor(n / 4)` values from each
/// end of the sorted values.
pub fn iqm(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let cut = values.len() / 4;
    let middle = &values[cut..values.len() - cut];
    middle.iter().sum::<f64>() / middle.len().max(1) as f64
}

fn mean(values: &mut [f64]) -> f64 {
    values.iter().sum::<f64>() / values.len().max(1) as f64
}

/// A 95% stratified-bootstrap interval of `statistic` over a runs x tasks matrix: each resample
/// draws, for every task, as many runs as there are with replacement.
pub fn bootstrap_ci(matrix: &[Vec<f64>], statistic: fn(&mut [f64]) -> f64, seed: u64) -> (f64, f64) {
    let runs = matrix.len();
    let tasks = matrix.first().map_or(0, Vec::len);
    if runs == 0 || tasks == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut sample = vec![0.0; runs * tasks];
    let mut stats: Vec<f64> = (0..RESAMPLES)
        .map(|_| {
            for t in 0..tasks {
                for r in 0..runs {
                    sample[t * runs + r] = matrix[rng.random_range(0..runs)][t];
                }
            }
            statistic(&mut sample)
        })
        .collect();
    stats.sort_by(f64::total_cmp);
    let at = |q: f64| stats[((q * (RESAMPLES - 1) as f64).round() as usize).min(RESAMPLES - 1)];
    (at(0.025), at(0.975))
}

fn aggregate_rows(tables: &[&[Row]]) -> Vec<AggregateRow> {
    // Methods and suites in the first run's order; a cell takes the runs that have it.
    let mut values: BTreeMap<(String, String), Vec<(f64, f64)>> = BTreeMap::new();
    for rows in tables {
        for row in rows.iter() {
            for (suite, sr, spl) in &row.cells {
                values.entry((row.method.clone(), suite.clone())).or_default().push((*sr, *spl));
            }
        }
    }
    let Some(first) = tables.first() else { return Vec::new() };
    first
        .iter()
        .map(|row| AggregateRow {
            method: row.method.clone(),
            cells: row
                .cells
                .iter()
                .map(|(suite, _, _)| {
                    let v = &values[&(row.method.clone(), suite.clone())];
                    let (sr, spl): (Vec<f64>, Vec<f64>) = v.iter().copied().unzip();
                    Cell { suite: suite.clone(), sr: Spread::of(&sr), spl: Spread::of(&spl) }
                })
                .collect(),
        })
        .collect()
}

fn headlines(runs: &[ReportResults]) -> anyhow::Result<Vec<Headline>> {
    let Some(first) = runs.first() else { return Ok(Vec::new()) };
    let mut out = Vec::new();
    for (k, e) in first.headline_episodes.iter().enumerate() {
        let mut of_runs: Vec<&EpisodeScores> = Vec::new();
        for r in runs {
            let found = r.headline_episodes.iter().find(|x| x.method == e.method && x.suite == e.suite);
            let found = found.with_context(|| format!("run {} has no episodes of {} on {}", r.run, e.method, e.suite))?;
            anyhow::ensure!(found.spl.len() == e.spl.len(), "runs {} and {} scored different numbers of tasks", first.run, r.run);
            of_runs.push(found);
        }
        let success: Vec<Vec<f64>> = of_runs.iter().map(|s| s.success.iter().map(|x| 1000.0 * f64::from(*x)).collect()).collect();
        let spl: Vec<Vec<f64>> = of_runs.iter().map(|s| s.spl.iter().map(|x| 1000.0 * x).collect()).collect();
        let seed = derive_seed(0x4247_5354, k as u64);
        out.push(Headline {
            method: e.method.clone(),
            suite: e.suite.clone(),
            runs: runs.len(),
            tasks: e.spl.len(),
            sr_mean: mean(&mut success.concat()),
            sr_ci95: bootstrap_ci(&success, mean, seed),
            spl_iqm: iqm(&mut spl.concat()),
            spl_iqm_ci95: bootstrap_ci(&spl, iqm, seed),
        });
    }
    Ok(out)
}

/// Aggregates the reports of several runs.
pub fn aggregate(runs: &[ReportResults]) -> anyhow::Result<Aggregate> {
    anyhow::ensure!(!runs.is_empty(), "no runs to aggregate");
    let t = |f: fn(&ReportResults) -> &[Row]| runs.iter().map(f).collect::<Vec<_>>();
    Ok(Aggregate {
        runs: runs.iter().map(|r| r.run.clone()).collect(),
        table_3_1: aggregate_rows(&t(|r| &r.table_3_1)),
        table_3_2: aggregate_rows(&t(|r| &r.table_3_2)),
        long_distance: aggregate_rows(&t(|r| &r.long_distance)),
        headlines: headlines(runs)?,
    })
}

/// A run's `results.json`.
pub fn read_results(run_dir: &Path) -> anyhow::Result<ReportResults> {
    let path = run_dir.join("results.json");
    let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_slice(&bytes).with_context(|| format!("{} is not a geonav report (or was written by an older geonav)", path.display()))
}

fn table(out: &mut String, rows: &[AggregateRow]) {
    let Some(first) = rows.first() else { return };
    let suites: Vec<&str> = first.cells.iter().map(|c| c.suite.as_str()).collect();
    let show = |s: &Spread| format!("{:.0} ({:.0}-{:.0})", s.mean, s.min, s.max);
    let text = rows.iter().map(|r| (r.method.clone(), r.cells.iter().map(|c| (show(&c.sr), show(&c.spl))).collect())).collect::<Vec<_>>();
    markdown_table(out, &suites, &text);
}

/// `aggregate.md`: the tables with mean (min-max) cells and the headline statistics.
pub fn markdown(a: &Aggregate) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# geonav report over {} runs\n", a.runs.len());
    let _ = writeln!(
        s,
        "Runs: {}. Every cell: mean over the runs (min-max).\n",
        a.runs.iter().map(|r| format!("`{r}`")).collect::<Vec<_>>().join(", ")
    );
    let _ = writeln!(s, "## Table 3-1: the training regions\n");
    table(&mut s, &a.table_3_1);
    let _ = writeln!(s, "\n## Table 3-2: the unknown region\n");
    table(&mut s, &a.table_3_2);
    let _ = writeln!(s, "\n## Long-distance tasks (200-500 km) in the unknown region\n");
    table(&mut s, &a.long_distance);
    let _ = writeln!(s, "\n## Headline cells: episodes pooled over the runs\n");
    let _ = writeln!(s, "SR: mean; SPL: interquartile mean; each with a 95% stratified-bootstrap interval ({RESAMPLES} resamples).\n");
    let _ = writeln!(s, "| method | suite | runs x tasks | SR ‰ | 95% CI | SPL IQM ‰ | 95% CI |\n|---|---|---|---|---|---|---|");
    for h in &a.headlines {
        let _ = writeln!(
            s,
            "| {} | {} | {} x {} | {:.1} | {:.1}-{:.1} | {:.1} | {:.1}-{:.1} |",
            h.method, h.suite, h.runs, h.tasks, h.sr_mean, h.sr_ci95.0, h.sr_ci95.1, h.spl_iqm, h.spl_iqm_ci95.0, h.spl_iqm_ci95.1
        );
    }
    s
}

/// Reads (or makes) each run's report, aggregates them and writes `aggregate.md` and
/// `aggregate.json` into `out`.
pub fn write(runs: &[PathBuf], out: &Path, evaluate_missing: impl Fn(&Path) -> anyhow::Result<ReportResults>) -> anyhow::Result<Aggregate> {
    let results = runs
        .iter()
        .map(|r| if r.join("results.json").is_file() { read_results(r) } else { evaluate_missing(r) })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let a = aggregate(&results)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    geonav_common::atomic_file::write_atomic(&out.join("aggregate.json"), &[serde_json::to_string_pretty(&a)?.as_bytes()])?;
    geonav_common::atomic_file::write_atomic(&out.join("aggregate.md"), &[markdown(&a).as_bytes()])?;
    Ok(a)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(name: &str, a_sr: f64, a_spl: f64, success: Vec<u8>, spl: Vec<f64>) -> ReportResults {
        let row = |m: &str, sr, spl| Row { method: m.into(), cells: vec![("A".into(), sr, spl)] };
        ReportResults {
            run: name.into(),
            tasks_per_suite: success.len(),
            suite_seed: 0,
            table_3_1: vec![row("TD3-ST A", a_sr, a_spl)],
            table_3_2: vec![Row { method: "TD3-STEPD".into(), cells: vec![("unknown".into(), a_sr - 10.0, a_spl - 10.0)] }],
            long_distance: vec![],
            evaluations: vec![],
            figures: vec![],
            headline_episodes: vec![EpisodeScores { method: "TD3-STEPD".into(), suite: "unknown".into(), success, spl }],
            dqn_study: None,
            assessment: None,
            targets: Vec::new(),
        }
    }

    /// Three hand-made result files: means, ranges and the pooled statistics are known.
    #[test]
    fn aggregates_hand_made_results_with_known_means_and_ranges() {
        let dir = tempfile::tempdir().unwrap();
        let made = [
            run("s1", 990.0, 800.0, vec![1, 1, 0, 1], vec![0.9, 0.8, 0.0, 0.7]),
            run("s2", 1000.0, 900.0, vec![1, 1, 1, 1], vec![1.0, 0.6, 0.5, 0.9]),
            run("s3", 970.0, 850.0, vec![0, 1, 1, 1], vec![0.0, 0.9, 0.6, 0.8]),
        ];
        let dirs: Vec<PathBuf> = made
            .iter()
            .map(|r| {
                let d = dir.path().join(&r.run);
                std::fs::create_dir_all(&d).unwrap();
                std::fs::write(d.join("results.json"), serde_json::to_string(r).unwrap()).unwrap();
                d
            })
            .collect();
        let out = dir.path().join("agg");
        let a = write(&dirs, &out, |_| anyhow::bail!("every run has its results.json")).unwrap();
        assert_eq!(a.runs, ["s1", "s2", "s3"]);
        let c = &a.table_3_1[0].cells[0];
        assert_eq!((c.sr.mean, c.sr.min, c.sr.max), (2960.0 / 3.0, 970.0, 1000.0));
        assert_eq!((c.spl.mean, c.spl.min, c.spl.max), (850.0, 800.0, 900.0));
        let u = &a.table_3_2[0].cells[0];
        assert_eq!((u.sr.min, u.spl.max), (960.0, 890.0));

        let h = &a.headlines[0];
        assert_eq!((h.runs, h.tasks), (3, 4));
        // 10 successes of 12 episodes.
        assert!((h.sr_mean - 10_000.0 / 12.0).abs() < 1e-9);
        // SPL x 1000 sorted: 0 0 500 600 600 700 | 800 800 900 900 900 1000; cut 3 each end.
        let want_iqm = (600.0 + 600.0 + 700.0 + 800.0 + 800.0 + 900.0) / 6.0;
        assert!((h.spl_iqm - want_iqm).abs() < 1e-9, "{}", h.spl_iqm);
        assert!(h.sr_ci95.0 <= h.sr_mean && h.sr_mean <= h.sr_ci95.1, "{:?}", h.sr_ci95);
        assert!(h.spl_iqm_ci95.0 <= h.spl_iqm && h.spl_iqm <= h.spl_iqm_ci95.1 && h.spl_iqm_ci95.0 < h.spl_iqm_ci95.1);
        let md = std::fs::read_to_string(out.join("aggregate.md")).unwrap();
        assert!(md.contains("| TD3-ST A | 987 (970-1000) | 850 (800-900) |"), "{md}");
        assert!(out.join("aggregate.json").is_file());
    }

    #[test]
    fn iqm_is_scipys_trimmed_mean_and_identical_runs_have_no_spread() {
        assert_eq!(iqm(&mut [5.0, 1.0, 3.0]), 3.0, "n = 3 cuts nothing: the mean");
        assert_eq!(iqm(&mut [1.0, 2.0, 3.0, 100.0]), 2.5);
        let same = vec![vec![0.5, 0.7, 0.9]; 3];
        let (lo, hi) = bootstrap_ci(&same, mean, 1);
        assert!(lo == hi && (lo - 0.7).abs() < 1e-12, "{lo} {hi}");
    }

    #[test]
    fn runs_scored_on_different_task_counts_are_refused() {
        let a = run("s1", 990.0, 800.0, vec![1, 1], vec![0.9, 0.8]);
        let b = run("s2", 990.0, 800.0, vec![1], vec![0.9]);
        let err = aggregate(&[a, b]).unwrap_err().to_string();
        assert!(err.contains("different numbers of tasks"), "{err}");
    }
}
