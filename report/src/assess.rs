//! The impact assessment (`geonav assess`, and a section of every report): every method at
//! every world level (`world.level`, L0 ideal ... L4 extreme) on the unknown and long suites,
//! with SR, SPL, NE and heading MAE; every method on the same seeded tasks, and so (the draws
//! are the task's) the same disturbances. Then a breakdown at L2 with each source alone, so
//! that a reader sees which disturbance hurts which method.
//!
//! Methods: the run's teachers and student when a run directory is given (its config's
//! observation and motion), then the map-free parallel controller, the bionic methods without
//! a map and with one, the map-matching navigator (which reads the map) and the oracle.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use geonav_common::config::{GoalKnowledge, WorldConfig, WorldLevel};
use geonav_common::{Config, World};
use serde::{Deserialize, Serialize};

use crate::level_curves::{LevelPanel, LevelSeries, draw_level_curves};
use crate::report::{CHAIN_LESS_STUDENT_LABEL, COMPOSITE_LABEL, MAP_FREE_LABEL, Methods, chain_less_student, composite_shown, score};

/// What to assess.
#[derive(Clone, Debug)]
pub struct AssessOptions {
    pub levels: Vec<WorldLevel>,
    pub suites: Vec<String>,
    pub tasks: usize,
    pub seed: u64,
    /// Also the breakdown at L2, each source alone.
    pub breakdown: bool,
}

/// One method on one suite in one world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AssessCell {
    pub method: String,
    /// The level (`L0` ...) or, in the breakdown, `L2: <source> only`.
    pub world: String,
    pub suite: String,
    pub sr_permille: f64,
    pub spl_permille: f64,
    pub ne_km: f64,
    pub heading_mae_deg: f64,
}

/// The whole assessment.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Assessment {
    pub tasks: usize,
    pub seed: u64,
    pub levels: Vec<String>,
    pub suites: Vec<String>,
    pub cells: Vec<AssessCell>,
    pub breakdown: Vec<AssessCell>,
    /// The policy expressions behind rows of a short name (`report.composite_policy`,
    /// `report.map_free_policy`), as `(row, expression)`.
    #[serde(default)]
    pub expressions: Vec<(String, String)>,
}

/// The L2 world with one source alone, by name: the crust (WMMHR), the small-scale anomalies,
/// the daily variation, the storm, the sensor, and the goal told by the main field.
pub fn sources_alone(config: &Config) -> Vec<(String, Config)> {
    let l2 = config.at_world_level(WorldLevel::L2);
    let ideal = config.at_world_level(WorldLevel::L0).world;
    let alone = |name: &str, set: &dyn Fn(&mut WorldConfig)| {
        let mut c = l2.clone();
        let mut w = ideal.clone();
        set(&mut w);
        c.world = w;
        (format!("L2: {name} only"), c)
    };
    let l = &l2.world;
    vec![
        alone("lithosphere", &|w| w.lithosphere = l.lithosphere.clone()),
        alone("anomalies", &|w| w.anomalies = l.anomalies.clone()),
        alone("sq", &|w| w.sq = l.sq.clone()),
        alone("storm", &|w| w.storm = l.storm.clone()),
        alone("sensor", &|w| w.sensor = l.sensor.clone()),
        alone("model goal", &|w| w.goal = GoalKnowledge::Model),
    ]
}

/// Scores `methods` in the world of `config` on every suite.
fn score_world(config: &Config, world_name: &str, methods: &Methods, opts: &AssessOptions) -> anyhow::Result<Vec<AssessCell>> {
    let world = World::new(config.clone()).with_context(|| format!("setting up world {world_name}"))?;
    let mut out = Vec::new();
    for suite in &opts.suites {
        for (label, policy) in methods {
            let (s, _) = score(&world, suite, label, policy, opts.tasks, opts.seed)?;
            tracing::info!(world = world_name, suite = %suite, method = %label, sr = s.sr_permille, ne_km = s.ne_km, "assessed");
            out.push(AssessCell {
                method: label.clone(),
                world: world_name.to_string(),
                suite: suite.clone(),
                sr_permille: s.sr_permille,
                spl_permille: s.spl_permille,
                ne_km: s.ne_km,
                heading_mae_deg: s.heading_mae_deg,
            });
        }
    }
    Ok(out)
}

/// Every method of `methods` at every level of `opts`, and the breakdown.
pub fn assess(config: &Config, methods: &Methods, opts: &AssessOptions) -> anyhow::Result<Assessment> {
    let mut cells = Vec::new();
    for &level in &opts.levels {
        cells.extend(score_world(&config.at_world_level(level), level.name(), methods, opts)?);
    }
    let mut breakdown = Vec::new();
    if opts.breakdown {
        for (name, c) in sources_alone(config) {
            breakdown.extend(score_world(&c, &name, methods, opts)?);
        }
    }
    let expressions = [
        (COMPOSITE_LABEL, composite_shown(config)),
        (CHAIN_LESS_STUDENT_LABEL, chain_less_student(config)),
        (MAP_FREE_LABEL, config.report.map_free_policy.clone()),
    ]
    .into_iter()
    .filter(|(label, _)| methods.iter().any(|(l, _)| l == label))
    .filter_map(|(label, expression)| Some((label.to_string(), expression?)))
    .collect();
    Ok(Assessment {
        tasks: opts.tasks,
        seed: opts.seed,
        levels: opts.levels.iter().map(|l| l.name().to_string()).collect(),
        suites: opts.suites.clone(),
        cells,
        breakdown,
        expressions,
    })
}

/// Writes `assess.json`, `assess.md` and `figures/fig_assess_levels.png` into `dir`.
pub fn write_assessment(dir: &Path, a: &Assessment) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir.join("figures")).with_context(|| format!("creating {}", dir.join("figures").display()))?;
    let figure = dir.join("figures").join("fig_assess_levels.png");
    draw_figure(&figure, a)?;
    let mut written = Vec::new();
    for (name, text) in [("assess.json", serde_json::to_string_pretty(a)?), ("assess.md", markdown(a))] {
        let path = dir.join(name);
        geonav_common::atomic_file::write_atomic(&path, &[text.as_bytes()]).with_context(|| format!("writing {}", path.display()))?;
        written.push(path);
    }
    written.push(figure);
    Ok(written)
}

/// The distinct values of `key` over `cells`, in order of first appearance.
fn distinct(cells: &[AssessCell], key: fn(&AssessCell) -> &String) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for c in cells {
        if !out.contains(key(c)) {
            out.push(key(c).clone());
        }
    }
    out
}

fn methods_of(cells: &[AssessCell]) -> Vec<String> {
    distinct(cells, |c| &c.method)
}

fn draw_figure(path: &Path, a: &Assessment) -> anyhow::Result<()> {
    let methods = methods_of(&a.cells);
    let panel = |suite: &str, what: &str, y_desc: &str, value: fn(&AssessCell) -> f64| LevelPanel {
        title: format!("{what}, {suite} suite"),
        y_desc: y_desc.to_string(),
        series: methods
            .iter()
            .map(|m| LevelSeries {
                method: m.clone(),
                values: a
                    .levels
                    .iter()
                    .map(|l| a.cells.iter().find(|c| &c.method == m && &c.world == l && c.suite == suite).map(value))
                    .collect(),
            })
            .collect(),
    };
    let mut panels: Vec<LevelPanel> = a.suites.iter().map(|s| panel(s, "Success rate", "SR (per mille)", |c| c.sr_permille)).collect();
    panels.extend(a.suites.iter().map(|s| panel(s, "Navigation error", "NE (km, mean)", |c| c.ne_km)));
    let title = format!("Every method against the world level ({} tasks per suite, seed {})", a.tasks, a.seed);
    draw_level_curves(path, &title, &a.levels, &panels, a.suites.len().max(1))?;
    Ok(())
}

/// The assessment as markdown: per suite, SR / SPL / NE per method and level, then the
/// breakdown.
pub fn markdown(a: &Assessment) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Every method on the same {} tasks per suite (seed {}) at every world level; `+map` methods read the field map.\n",
        a.tasks, a.seed
    );
    for (row, expression) in &a.expressions {
        let _ = writeln!(out, "{row}: `{expression}`.\n");
    }
    let grid = |out: &mut String, cells: &[AssessCell], worlds: &[String], suite: &str| {
        let _ = writeln!(out, "| method | {} |", worlds.join(" | "));
        let _ = writeln!(out, "|---|{}", "---|".repeat(worlds.len()));
        for m in methods_of(cells) {
            let row: Vec<String> = worlds
                .iter()
                .map(|w| {
                    cells
                        .iter()
                        .find(|c| c.method == m && &c.world == w && c.suite == suite)
                        .map_or("-".into(), |c| format!("{:.0} / {:.0} / {:.1}", c.sr_permille, c.spl_permille, c.ne_km))
                })
                .collect();
            let _ = writeln!(out, "| {m} | {} |", row.join(" | "));
        }
    };
    for suite in &a.suites {
        let _ = writeln!(out, "**{suite}** (SR / SPL per mille / mean NE km)\n");
        grid(&mut out, &a.cells, &a.levels, suite);
        let _ = writeln!(out);
    }
    if !a.breakdown.is_empty() {
        let worlds = distinct(&a.breakdown, |c| &c.world);
        for suite in &a.suites {
            let _ = writeln!(out, "**{suite}, L2 with each source alone** (SR / SPL / NE)\n");
            grid(&mut out, &a.breakdown, &worlds, suite);
            let _ = writeln!(out);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_of_a_short_name_say_their_expression_under_the_intro() {
        let cell = |method: &str| AssessCell {
            method: method.into(),
            world: "L2".into(),
            suite: "unknown".into(),
            sr_permille: 900.0,
            spl_permille: 400.0,
            ne_km: 5.0,
            heading_mae_deg: 30.0,
        };
        let expression = "parallel+search{parallel_search_jump_km=25}";
        let a = Assessment {
            tasks: 10,
            seed: 1,
            levels: vec!["L2".into()],
            suites: vec!["unknown".into()],
            cells: vec![cell(MAP_FREE_LABEL), cell("Oracle")],
            breakdown: Vec::new(),
            expressions: vec![(MAP_FREE_LABEL.into(), expression.into())],
        };
        let md = markdown(&a);
        assert!(md.contains(&format!("{MAP_FREE_LABEL}: `{expression}`.")), "{md}");
        assert!(md.contains(&format!("| {MAP_FREE_LABEL} | 900 / 400 / 5.0 |")), "{md}");
        // An assessment written before the expressions were kept still reads.
        let mut old: serde_json::Value = serde_json::to_value(&a).unwrap();
        old.as_object_mut().unwrap().remove("expressions");
        assert!(serde_json::from_value::<Assessment>(old).unwrap().expressions.is_empty());
    }

    #[test]
    fn levels_keep_the_world_keys_that_are_not_theirs_and_sources_stand_alone() {
        let mut config = Config::default();
        config.world.seed = 9;
        config.world.speed_kmh = 3.0;
        let c = config.at_world_level(WorldLevel::L3);
        assert_eq!((c.world.seed, c.world.speed_kmh, c.world.level), (9, 3.0, WorldLevel::L3));
        assert!(c.world.storm.enabled && c.world.lithosphere.enabled);
        let alone = sources_alone(&config);
        assert_eq!(alone.len(), 6);
        let (name, storm) = &alone[3];
        assert_eq!(name, "L2: storm only");
        assert!(storm.world.storm.enabled && !storm.world.lithosphere.enabled && !storm.world.sq.enabled);
        assert!(storm.world.sensor.noise_nt == 0.0 && storm.world.disturbed());
    }
}
