//! `geonav report RUN_DIR` (also the last stage of `geonav run`): every method on the same
//! seeded tasks of every suite, the paper's tables and figures, `report.md` and
//! `results.json` in the run directory.
//!
//! Methods: the teachers (TD3-ST, one per region, `<run>/<region>`), the student (TD3-STEPD,
//! `<run>/student`), the bionic baselines without a map (AFSA, DE, GA, PSO: every fitness
//! evaluation a flown step, as the paper's) and with map look-ahead (AFSA+map, ...: an upper
//! bound of what a map buys), the map-free parallel-approach controller (Parallel, beyond the
//! paper) and the straight-line oracle.
//! Table 3-1: SR and SPL of each teacher and of the student in every training region.
//! Table 3-2: SR and SPL of every method in the unknown region; the same on the long-distance
//! unknown suite (200-500 km), beyond the paper.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::box_plots::draw_box_plots;
use crate::curves::{Curve, draw_reward_curve_panels, read_episodes_csv};
use crate::field_map::{LabelledRegion, draw_field_map};
use crate::trajectories::{TaskPaths, draw_trajectories};
use anyhow::Context;
use geonav_common::config::{BaselinesConfig, Sensing, with_student, without_student};
use geonav_common::evaluate::{evaluate, run_episode};
use geonav_common::metrics::{EpisodeMetrics, SuiteSummary};
use geonav_common::policy::Policy;
use geonav_common::{Config, NavEnv, World};

use crate::assess::{AssessOptions, assess, write_assessment};
use crate::named_policy::{NamedPolicy, policy_by_name};
use crate::results::{EpisodeScores, ReportResults, Row, markdown_table};
use geonav_common::config::WorldLevel;

/// The teachers of a run that have checkpoints: `(label, directory)`, e.g.
/// `("TD3-ST A", <run>/A)`, `("TD3-SR A", <run>/A-sparse)`.
pub fn teacher_dirs(run_dir: &Path, config: &Config) -> Vec<(String, PathBuf)> {
    let mut out = Vec::new();
    for r in &config.system.regions {
        for reward in std::iter::once(None).chain(config.system.ablations.iter().copied().map(Some)) {
            let dir = run_dir.join(geonav_common::config::teacher_id(r, reward));
            if dir.join("checkpoints").is_dir() {
                out.push((format!("{} {r}", reward.unwrap_or(config.reward.mode).method()), dir));
            }
        }
    }
    out
}

/// The row of `report.composite_policy` (the student within a chain) in every table.
pub const COMPOSITE_LABEL: &str = "TD3-STEPD chain";
/// The row of `report.map_free_policy` (the map-free bar) in every table.
pub const MAP_FREE_LABEL: &str = "Map-free bar";
/// The row of `report.composite_policy` less its student (its map-free stages alone, where they
/// are all map-free): what the chain scores without its learned part.
pub const CHAIN_LESS_STUDENT_LABEL: &str = "Chain less student";

/// `report.composite_policy` as the tables show it under [`COMPOSITE_LABEL`]: the student named
/// as its own row is.
pub fn composite_shown(config: &Config) -> Option<String> {
    config.report.composite_policy.as_ref().map(|e| with_student(e, "TD3-STEPD"))
}

/// `report.composite_policy` less its student, the row [`CHAIN_LESS_STUDENT_LABEL`] (where its
/// other stages are all map-free).
pub fn chain_less_student(config: &Config) -> Option<String> {
    config.report.composite_policy.as_deref().and_then(without_student)
}

/// The methods Fig. 5.3 draws (all of them go into `fig5_3_trajectories_all.png`): the
/// student, the map-free controller, a bionic method without a map, and the oracle.
const READABLE_PATHS: [&str; 4] = ["TD3-STEPD", "Parallel", "PSO", "Oracle"];

/// The bionic methods the report's impact assessment leaves to `geonav assess` (it keeps PSO and
/// PSO+map), so that the section costs minutes, not a quarter of an hour.
const ASSESS_LEAVES_OUT: [&str; 6] = ["AFSA", "DE", "GA", "AFSA+map", "DE+map", "GA+map"];

/// Labelled policies, in table order.
pub type Methods = Vec<(String, NamedPolicy)>;

/// The teachers, then every other method.
pub fn methods(run_dir: &Path, config: &Config, obs_dim: usize) -> anyhow::Result<(Methods, Methods)> {
    let mut teachers = Vec::new();
    for (label, dir) in teacher_dirs(run_dir, config) {
        let p = geonav_learner::evaluation::teacher_policy(&dir, config.train.teacher);
        teachers.push((
            label,
            policy_by_name(p.to_str().context("path is not UTF-8")?, obs_dim, &config.baselines, config.motion.max_step_km)?,
        ));
    }
    let mut others = Vec::new();
    let student = run_dir.join("student");
    if student.join(geonav_common::nn::network_file::POLICY_FILE).is_file() {
        let p = policy_by_name(student.to_str().context("path is not UTF-8")?, obs_dim, &config.baselines, config.motion.max_step_km)?;
        if let Some(expression) = &config.report.composite_policy {
            let student = student.to_str().context("path is not UTF-8")?;
            let composite = policy_by_name(&with_student(expression, student), obs_dim, &config.baselines, config.motion.max_step_km)
                .with_context(|| format!("report.composite_policy {expression:?}"))?;
            others.push((COMPOSITE_LABEL.to_string(), composite));
            if let Some(ablation) = chain_less_student(config) {
                let p = policy_by_name(&ablation, obs_dim, &config.baselines, config.motion.max_step_km)
                    .with_context(|| format!("report.composite_policy {expression:?} less its student"))?;
                others.push((CHAIN_LESS_STUDENT_LABEL.to_string(), p));
            }
        }
        others.insert(0, ("TD3-STEPD".to_string(), p));
    }
    others.extend(built_in_methods(config, obs_dim)?);
    Ok((teachers, others))
}

/// The methods every assessment has without a run: the bionic methods without a map and with
/// one, the map-free parallel controller, the map-matching navigator and the oracle.
pub fn built_in_methods(config: &Config, obs_dim: usize) -> anyhow::Result<Methods> {
    let mut out = Vec::new();
    // The bionic methods without a map (the paper's), then with map look-ahead (`PSO+map`, an
    // upper bound of what a map buys).
    let map_free = BaselinesConfig { sensing: Sensing::MapFree, ..config.baselines.clone() };
    for (name, baselines) in ["afsa", "de", "ga", "pso"]
        .into_iter()
        .map(|n| (n.to_string(), &map_free))
        .chain(["afsa", "de", "ga", "pso"].into_iter().map(|n| (format!("{n}+map"), &config.baselines)))
    {
        let p = policy_by_name(&name, obs_dim, baselines, config.motion.max_step_km)?;
        out.push((p.name(), p));
    }
    out.push(("Parallel".to_string(), policy_by_name("parallel", obs_dim, &config.baselines, config.motion.max_step_km)?));
    if let Some(expression) = &config.report.map_free_policy {
        let p = policy_by_name(expression, obs_dim, &map_free, config.motion.max_step_km)
            .with_context(|| format!("report.map_free_policy {expression:?}"))?;
        out.push((MAP_FREE_LABEL.to_string(), p));
    }
    for (label, name) in [("MapMatch+map", "map_matching"), ("Oracle", "oracle")] {
        out.push((label.to_string(), policy_by_name(name, obs_dim, &config.baselines, config.motion.max_step_km)?));
    }
    Ok(out)
}

/// A suite's summary and its episodes in task order.
pub type Scored = (SuiteSummary, Vec<EpisodeMetrics>);

/// A method that decides a heading and a length (`NamedPolicy::decides_motions`) is scored
/// with actions that name that motion, a network with the run's own (`World::env_spec_for`).
pub fn score(world: &World, suite: &str, label: &str, policy: &NamedPolicy, n: usize, seed: u64) -> anyhow::Result<Scored> {
    let spec = world.env_spec_for(suite, policy.decides_motions())?;
    let tasks = world.tasks(&spec, seed, n)?;
    let episodes = evaluate(&spec, &tasks, || policy.clone());
    let mut s = SuiteSummary::new(suite, label, &episodes);
    s.policy = label.to_string();
    Ok((s, episodes))
}

/// Whether a (method, suite) cell is a headline: a teacher in its own region (`TD3-ST A` on
/// `A`), or the student in the unknown region or on long tasks.
fn headline(label: &str, suite: &str) -> bool {
    if label == "TD3-STEPD" {
        return suite == "unknown" || suite == "long";
    }
    label.starts_with("TD3-") && label.rsplit(' ').next() == Some(suite)
}

/// Evaluates, writes `report.md`, `results.json` and the figures into `run_dir`.
pub fn write_report(run_dir: &Path, config: &Config) -> anyhow::Result<ReportResults> {
    let world = World::new(config.clone())?;
    let rc = &config.report;
    let regions: Vec<String> = config.system.regions.iter().filter(|r| run_dir.join(r).join("checkpoints").is_dir()).cloned().collect();
    anyhow::ensure!(!regions.is_empty(), "{}: no teacher checkpoints (<region>/checkpoints) to report on", run_dir.display());
    let obs_dim = world.env_spec(&regions[0])?.obs_dim();
    let (teachers, others) = methods(run_dir, config, obs_dim)?;
    let tables = tables(&world, &regions, &teachers, &others, rc.tasks, rc.seed)?;
    let all: Methods = teachers.into_iter().chain(others).collect();
    let figures = figures(&world, run_dir, config, &regions, &all, &tables.unknown)?;
    let run = run_dir.file_name().and_then(|n| n.to_str()).unwrap_or("run").to_string();
    let dqn_study = if config.dqn.study { Some(crate::dqn_study::run_or_read(config, "atlantic", &run_dir.join("dqn"))?) } else { None };
    let mut figures = figures;
    let assessment = if rc.assess_tasks > 0 {
        let opts = AssessOptions {
            levels: WorldLevel::ALL.to_vec(),
            suites: vec!["unknown".into(), "long".into()],
            tasks: rc.assess_tasks,
            seed: rc.seed,
            breakdown: true,
        };
        // The run's policies and one bionic method without a map and with one (`geonav assess`
        // scores all four).
        let assessed: Methods = all.iter().filter(|(label, _)| !ASSESS_LEAVES_OUT.contains(&label.as_str())).cloned().collect();
        let a = assess(config, &assessed, &opts)?;
        figures.extend(write_assessment(run_dir, &a)?.into_iter().filter(|p| p.extension().is_some_and(|e| e == "png")));
        Some(a)
    } else {
        None
    };
    let targets = crate::targets::score_targets(config, &all, &tables.evaluations, rc.tasks, rc.seed)?;
    let r = ReportResults {
        run,
        tasks_per_suite: rc.tasks,
        suite_seed: rc.seed,
        table_3_1: tables.table_3_1,
        table_3_2: tables.table_3_2,
        long_distance: tables.long_distance,
        evaluations: tables.evaluations,
        figures,
        headline_episodes: tables.headline_episodes,
        dqn_study,
        assessment,
        targets,
    };
    for (name, text) in [("results.json", serde_json::to_string_pretty(&r)?), ("report.md", markdown(&r, config, run_dir))] {
        let path = run_dir.join(name);
        geonav_common::atomic_file::write_atomic(&path, &[text.as_bytes()]).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(r)
}

/// The report's tables, the evaluations behind them, and the unknown region's scores (for
/// the box plots).
struct Tables {
    table_3_1: Vec<Row>,
    table_3_2: Vec<Row>,
    long_distance: Vec<Row>,
    evaluations: Vec<SuiteSummary>,
    headline_episodes: Vec<EpisodeScores>,
    unknown: Vec<(String, SuiteSummary)>,
}

/// Table 3-1 (every teacher and the student in every training region), Table 3-2 (every
/// method in the unknown region) and the long-distance suite, on `n` tasks of suite seed `seed`.
fn tables(world: &World, regions: &[String], teachers: &Methods, others: &Methods, n: usize, seed: u64) -> anyhow::Result<Tables> {
    let mut t = Tables {
        table_3_1: Vec::new(),
        table_3_2: Vec::new(),
        long_distance: Vec::new(),
        evaluations: Vec::new(),
        headline_episodes: Vec::new(),
        unknown: Vec::new(),
    };
    for (label, p) in teachers.iter().chain(others.iter().filter(|(l, _)| l == "TD3-STEPD")) {
        let mut cells = Vec::new();
        for r in regions {
            let (s, episodes) = score(world, r, label, p, n, seed)?;
            cells.push((r.clone(), s.sr_permille, s.spl_permille));
            t.evaluations.push(s);
            if headline(label, r) {
                t.headline_episodes.push(EpisodeScores::of(label, r, &episodes));
            }
        }
        t.table_3_1.push(Row { method: label.clone(), cells });
    }
    for (label, p) in teachers.iter().chain(others.iter()) {
        for suite in ["unknown", "long"] {
            let (s, episodes) = score(world, suite, label, p, n, seed)?;
            let row = Row { method: label.clone(), cells: vec![(suite.into(), s.sr_permille, s.spl_permille)] };
            if suite == "unknown" {
                t.table_3_2.push(row);
                t.unknown.push((label.clone(), s.clone()));
            } else {
                t.long_distance.push(row);
            }
            if headline(label, suite) {
                t.headline_episodes.push(EpisodeScores::of(label, suite, &episodes));
            }
            t.evaluations.push(s);
        }
    }
    Ok(t)
}

/// Fig. 3.2 (the field map), Fig. 5.1 (the teachers' reward curves), Fig. 5.2 (box plots in
/// the unknown region) and Fig. 5.3 (trajectories of every method), under `<run>/figures`.
fn figures(
    world: &World,
    run_dir: &Path,
    config: &Config,
    regions: &[String],
    methods: &Methods,
    unknown: &[(String, SuiteSummary)],
) -> anyhow::Result<Vec<PathBuf>> {
    let rc = &config.report;
    let fig_dir = run_dir.join("figures");
    std::fs::create_dir_all(&fig_dir).with_context(|| format!("creating {}", fig_dir.display()))?;
    let mut figures = Vec::new();
    let c = world.config();
    let labelled: Vec<LabelledRegion> = c.map.regions.iter().map(|(name, b)| LabelledRegion { name, bounds: *b }).collect();
    let (grid, _) = world.grid(c.map.bounds)?;
    let f = fig_dir.join("fig3_2_field_map.png");
    let title = format!("Total intensity F, {} at {}", c.field.model.display_name(), c.field.date);
    draw_field_map(&f, &grid, c.map.bounds, &labelled, &title)?;
    figures.push(f);
    // Fig. 5.1: a panel per region with its teachers (every reward mode the run trained).
    let dirs = teacher_dirs(run_dir, config);
    let panels: Vec<(String, Vec<Curve>)> = regions
        .iter()
        .map(|r| {
            let curves = dirs
                .iter()
                .filter(|(label, _)| label.ends_with(&format!(" {r}")))
                .filter_map(|(label, dir)| {
                    read_episodes_csv(&dir.join("episodes.csv")).ok().map(|points| Curve { label: label.clone(), points })
                })
                .filter(|c| !c.points.is_empty())
                .collect();
            (format!("Region {r}"), curves)
        })
        .filter(|(_, c): &(String, Vec<Curve>)| !c.is_empty())
        .collect();
    if !panels.is_empty() {
        let f = fig_dir.join("fig5_1_reward_curves.png");
        draw_reward_curve_panels(&f, &panels, "Fig. 5.1: teachers' reward curves per region (moving average of 100 episodes)", 100)?;
        figures.push(f);
    }
    let f = fig_dir.join("fig5_2_box_plots.png");
    let boxes: Vec<_> = unknown.iter().filter(|(l, _)| l != "Oracle").cloned().collect();
    draw_box_plots(&f, &boxes, &format!("Fig. 5.2: the unknown region, {} tasks per method", rc.tasks))?;
    figures.push(f);
    if rc.trajectories > 0 {
        let spec = world.env_spec("unknown")?;
        let tasks = world.tasks(&spec, rc.seed, rc.trajectories)?;
        let mut learned = NavEnv::new(spec.clone(), 0)?;
        let mut physical = NavEnv::new(world.env_spec_for("unknown", true)?, 0)?;
        let mut panels = Vec::new();
        for t in &tasks {
            let mut paths = Vec::new();
            for (label, p) in methods {
                let mut p = p.clone();
                let env = if p.decides_motions() { &mut physical } else { &mut learned };
                paths.push((label.clone(), run_episode(env, &mut p, *t, true).1));
            }
            panels.push(TaskPaths { start: t.start, goal: t.goal, paths });
        }
        // Fifteen paths hide each other: the figure draws a readable few, a second one all.
        let readable: Vec<TaskPaths> = panels
            .iter()
            .map(|t| TaskPaths {
                start: t.start,
                goal: t.goal,
                paths: t.paths.iter().filter(|(label, _)| READABLE_PATHS.contains(&label.as_str())).cloned().collect(),
            })
            .collect();
        let f = fig_dir.join("fig5_3_trajectories.png");
        let title = "Fig. 5.3: trajectories in the unknown region: the student, the controller, a bionic method, the oracle (start: black dot, goal: red triangle)";
        draw_trajectories(&f, &grid, &readable, title)?;
        figures.push(f);
        let f = fig_dir.join("fig5_3_trajectories_all.png");
        draw_trajectories(
            &f,
            &grid,
            &panels,
            "Fig. 5.3, every method: trajectories in the unknown region (start: black dot, goal: red triangle)",
        )?;
        figures.push(f);
    }
    Ok(figures)
}

fn table(out: &mut String, rows: &[Row]) {
    let Some(first) = rows.first() else { return };
    let suites: Vec<&str> = first.cells.iter().map(|(suite, _, _)| suite.as_str()).collect();
    let text = rows
        .iter()
        .map(|r| (r.method.clone(), r.cells.iter().map(|(_, sr, spl)| (format!("{sr:.0}"), format!("{spl:.0}"))).collect()))
        .collect::<Vec<_>>();
    markdown_table(out, &suites, &text);
}

/// The data of Fig. 5.2 (and the outcomes) per method in the unknown region: means over the
/// suite's episodes, so the figure's claims can be checked.
fn fig_5_2_table(out: &mut String, evaluations: &[SuiteSummary]) {
    let _ = writeln!(out, "| method | heading MAE ° | heading RMSE ° | TNT (steps) | NE (km) | success / off the map / time limit |");
    let _ = writeln!(out, "|---|---|---|---|---|---|");
    for e in evaluations.iter().filter(|e| e.suite == "unknown") {
        let o = &e.outcomes;
        let _ = writeln!(
            out,
            "| {} | {:.1} | {:.1} | {:.1} | {:.2} | {} / {} / {} |",
            e.policy, e.heading_mae_deg, e.heading_rmse_deg, e.tnt_steps, e.ne_km, o.success, o.out_of_map, o.time_limit
        );
    }
}

fn markdown(r: &ReportResults, config: &Config, run_dir: &Path) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# geonav report: run `{}`\n", r.run);
    let wall = std::fs::read(run_dir.join("run_summary.json"))
        .ok()
        .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
        .and_then(|v| v["wall_s"].as_f64());
    let _ = writeln!(
        s,
        "Teachers: {} env steps each (seed {}, reward `{:?}`, observation `{:?}`); {} tasks per suite (suite seed {}), the same tasks for every method.{}\n",
        config.train.total_timesteps,
        config.train.seed,
        config.reward.mode,
        config.observation.mode,
        r.tasks_per_suite,
        r.suite_seed,
        wall.map_or(String::new(), |w| format!(" Training wall time: {w:.0} s."))
    );
    let _ = writeln!(s, "The config used is `config.toml`; every number below is in `results.json`.\n");
    let _ = writeln!(s, "## Table 3-1: the training regions\n");
    table(&mut s, &r.table_3_1);
    if !config.train.task_regions.is_empty() {
        let _ = writeln!(
            s,
            "\nEvery teacher here was trained on tasks of {} in turn (`train.task_regions`), so a teacher's label names \
             the learner it came from, not a region it alone knows.",
            config.train.task_regions.join(", ")
        );
    }
    let _ = writeln!(s, "\n## Table 3-2: the unknown region\n");
    table(&mut s, &r.table_3_2);
    let _ = writeln!(
        s,
        "\nAFSA, DE, GA, PSO: the bionic baselines without a map (`baselines.*`): each candidate heading is flown for \
         `baselines.step_km`, the change of F over that flight is its fitness (`baselines.trial_fitness`), and a flight that \
         raised F is flown back (`baselines.trial_return`). AFSA+map, ...: the same methods reading F from \
         the field map one step ahead, `baselines.evaluations_per_step` candidates per step (an upper bound of what a \
         map buys). Parallel: the map-free parallel-approach controller, \
         which fits the field's gradients to its own readings and steers along lambda' (beyond the paper). MapMatch+map: a \
         particle filter over the field map with dead reckoning from a known launch point, steering to the goal it \
         located on the map (it reads the map; beyond the paper). Oracle: straight at the goal from the true positions."
    );
    if let Some(expression) = composite_shown(config) {
        let _ = writeln!(
            s,
            "\n{COMPOSITE_LABEL}: `{expression}`, the student within a policy of its own (`report.composite_policy`; beyond the paper): `A>B` flies `A` \
             until its descent stalls (`baselines.parallel_search_stall_steps` readings without F falling below 0.9 of its \
             best, near its best reading) and `B` from there; `P+search` searches around `P` once it stalls; \
             `P{{key=value}}` sets `[baselines]` keys for `P` (docs/baselines.md)."
        );
    }
    if let Some(expression) = chain_less_student(config) {
        let _ = writeln!(
            s,
            "\n{CHAIN_LESS_STUDENT_LABEL}: `{expression}`, the same chain without its student: its map-free stages alone, which \
             show what the student adds (a map-free method, counted among the rivals of the disturbed-world targets' leads)."
        );
    }
    if let Some(expression) = &config.report.map_free_policy {
        let _ = writeln!(
            s,
            "\n{MAP_FREE_LABEL}: `{expression}`, a map-free method of its own (`report.map_free_policy`; beyond the paper), the bar the \
             disturbed-world targets' leads are measured against: `P+search` searches once the descent stalls, \
             `P{{key=value}}` sets `[baselines]` keys for `P` (docs/baselines.md)."
        );
    }
    let _ = writeln!(s, "\n## Fig. 5.2 in numbers: the unknown region\n");
    fig_5_2_table(&mut s, &r.evaluations);
    let _ = writeln!(s, "\n## Beyond the paper: long-distance tasks (200-500 km) in the unknown region\n");
    table(&mut s, &r.long_distance);
    if let Some(study) = &r.dqn_study {
        let _ = writeln!(s, "\n## §2.3: DQN in the Atlantic, trained and untrained, in and outside its region\n");
        s.push_str(&crate::dqn_study::markdown(study, config));
    }
    if let Some(a) = &r.assessment {
        let _ = writeln!(s, "\n## Impact assessment: every method at every world level\n");
        let _ = writeln!(
            s,
            "`world.level` L0 is the paper's ideal world; L1-L4 add the crust, the daily variation, a storm and sensor errors \
             (docs/disturbed-world.md). The run's policies were trained in the world of its config (`world.level = {}`).\n",
            config.world.level.name()
        );
        s.push_str(&crate::assess::markdown(a));
    }
    if !r.targets.is_empty() {
        let _ = writeln!(s, "\n## The disturbed world's targets\n");
        s.push_str(&crate::targets::markdown(&r.targets, r.tasks_per_suite, r.suite_seed));
    }
    let _ = writeln!(s, "\n## Figures\n");
    for f in &r.figures {
        let rel = f.strip_prefix(run_dir).unwrap_or(f);
        let _ = writeln!(s, "![{}]({})\n", rel.display(), rel.display());
    }
    s
}
