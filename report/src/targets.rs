//! The disturbed world's targets, scored in every report whose config names both a chain for
//! its student (`report.composite_policy`) and a map-free bar (`report.map_free_policy`), as
//! the `robust` preset does: the student's chain at L1 (unknown SR >= 990 and SPL >= 900, long
//! SR >= 950) and at L2 (unknown SR >= 950, long SR >= 850), and its lead on unknown-region SR
//! over the strongest map-free method scored here (the bar and the parallel controller) at L2
//! and L3 (at least 50 per mille), with the most any method could lead by (1000 less the
//! rival's SR). The bionic methods without a map are far behind both and are not scored again.
//! Each level is the config's world at that level (`Config::at_world_level`, which keeps its
//! calibration), on the report's tasks and seed; the level that is the config's own world takes
//! the report's tables as they are. docs/disturbed-world.md says where the numbers come from.

use std::fmt::Write as _;

use anyhow::Context;
use geonav_common::config::WorldLevel;
use geonav_common::metrics::SuiteSummary;
use geonav_common::{Config, World};
use serde::{Deserialize, Serialize};

use crate::report::{CHAIN_LESS_STUDENT_LABEL, COMPOSITE_LABEL, MAP_FREE_LABEL, Methods, score};

/// Map-free methods whose SR the lead is measured against, by their rows: the bar, the
/// controller, and the chain less its student (its map-free stages alone).
const MAP_FREE_RIVALS: [&str; 3] = [MAP_FREE_LABEL, "Parallel", CHAIN_LESS_STUDENT_LABEL];

/// One target: what it asks, what was measured, and whether that meets it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TargetRow {
    pub target: String,
    /// Per mille: SR, SPL, or a lead of SR.
    pub measured: f64,
    pub threshold: f64,
    pub met: bool,
    /// What `measured` is (e.g. the rival a lead is over).
    pub note: String,
}

impl TargetRow {
    fn new(target: &str, measured: f64, threshold: f64, note: String) -> Self {
        Self { target: target.into(), measured, threshold, met: measured >= threshold, note }
    }
}

/// The targets for `methods` (the report's, the chain and the rivals among them), on `n`
/// tasks of suite seed `seed`; empty if the chain or the bar is not among them. `known`: the
/// report's own evaluations (in the config's world, on the same tasks), taken as they are at
/// the level that is the config's world rather than scored again.
pub fn score_targets(config: &Config, methods: &Methods, known: &[SuiteSummary], n: usize, seed: u64) -> anyhow::Result<Vec<TargetRow>> {
    let find = |label: &str| methods.iter().find(|(l, _)| l == label);
    let (Some(chain), Some(_)) = (find(COMPOSITE_LABEL), find(MAP_FREE_LABEL)) else {
        return Ok(Vec::new());
    };
    let rivals: Vec<_> = MAP_FREE_RIVALS.iter().filter_map(|r| find(r)).collect();
    let mut rows = Vec::new();
    for level in [WorldLevel::L1, WorldLevel::L2, WorldLevel::L3] {
        let at_level = config.at_world_level(level);
        let known_here = if at_level.world == config.world { known } else { &[] };
        let world = World::new(at_level).with_context(|| format!("setting up world {}", level.name()))?;
        let sr = |label: &str, policy: &crate::named_policy::NamedPolicy, suite: &str| -> anyhow::Result<(f64, f64)> {
            if let Some(s) = known_here.iter().find(|s| s.policy == label && s.suite == suite) {
                return Ok((s.sr_permille, s.spl_permille));
            }
            let (s, _) = score(&world, suite, label, policy, n, seed)?;
            Ok((s.sr_permille, s.spl_permille))
        };
        let (unknown_sr, unknown_spl) = sr(&chain.0, &chain.1, "unknown")?;
        let l = level.name();
        if matches!(level, WorldLevel::L1 | WorldLevel::L2) {
            let (long_sr, _) = sr(&chain.0, &chain.1, "long")?;
            let [unknown_asked, long_asked] = if level == WorldLevel::L1 { [990.0, 950.0] } else { [950.0, 850.0] };
            rows.push(TargetRow::new(&format!("{l} unknown SR"), unknown_sr, unknown_asked, String::new()));
            if level == WorldLevel::L1 {
                rows.push(TargetRow::new("L1 unknown SPL", unknown_spl, 900.0, String::new()));
            }
            rows.push(TargetRow::new(&format!("{l} long SR"), long_sr, long_asked, String::new()));
        }
        if matches!(level, WorldLevel::L2 | WorldLevel::L3) {
            let mut best: Option<(f64, &str)> = None;
            for rival in &rivals {
                let (rival_sr, _) = sr(&rival.0, &rival.1, "unknown")?;
                if best.is_none_or(|(b, _)| rival_sr > b) {
                    best = Some((rival_sr, rival.0.as_str()));
                }
            }
            if let Some((rival_sr, rival)) = best {
                // No method scores more than every task, so no lead exceeds 1000 less the rival's SR.
                let note =
                    format!("{unknown_sr:.0} against {rival_sr:.0} ({rival}); no method could lead by more than {:+.0}", 1000.0 - rival_sr);
                rows.push(TargetRow::new(&format!("{l} lead over every map-free method"), unknown_sr - rival_sr, 50.0, note));
            }
        }
    }
    Ok(rows)
}

/// The targets as a markdown section's body.
pub fn markdown(rows: &[TargetRow], n: usize, seed: u64) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "The `{COMPOSITE_LABEL}` row against the disturbed world's targets, on {n} tasks per suite (seed {seed}), each level \
         the config's world at that level (its calibration kept). The targets are asked of seeds not used in development: \
         `geonav eval` on a seed of your own checks them (docs/disturbed-world.md). At L0 the target is a loss of at most 10 \
         of SR to the `quick` preset's student, which this run does not have.\n"
    );
    let _ = writeln!(out, "| target | measured ‰ | asked ‰ | met |");
    let _ = writeln!(out, "|---|---|---|---|");
    for r in rows {
        let measured = if r.note.is_empty() { format!("{:.0}", r.measured) } else { format!("{:+.0}: {}", r.measured, r.note) };
        let asked = if r.target.contains("lead") { format!("+{:.0}", r.threshold) } else { format!("{:.0}", r.threshold) };
        let _ = writeln!(out, "| {} | {measured} | {asked} | {} |", r.target, if r.met { "yes" } else { "no" });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::named_policy::policy_by_name;

    #[test]
    fn a_chain_and_a_bar_are_scored_at_each_level_and_nothing_without_them() {
        let config = Config::default();
        let obs_dim = World::new(config.clone()).unwrap().env_spec("unknown").unwrap().obs_dim();
        let named = |name: &str| policy_by_name(name, obs_dim, &config.baselines, config.motion.max_step_km).unwrap();
        // The oracle stands in for the chain and the controller for the bar: 4 tasks a suite.
        let methods: Methods = vec![(COMPOSITE_LABEL.into(), named("oracle")), (MAP_FREE_LABEL.into(), named("parallel"))];
        let rows = score_targets(&config, &methods, &[], 4, 11).unwrap();
        let targets: Vec<&str> = rows.iter().map(|r| r.target.as_str()).collect();
        assert_eq!(
            targets,
            [
                "L1 unknown SR",
                "L1 unknown SPL",
                "L1 long SR",
                "L2 unknown SR",
                "L2 long SR",
                "L2 lead over every map-free method",
                "L3 lead over every map-free method"
            ]
        );
        // The referee judges by the truth, so the oracle arrives at every level.
        assert!(rows.iter().filter(|r| r.target.ends_with("SR")).all(|r| r.measured == 1000.0 && r.met), "{rows:?}");
        let lead = &rows[5];
        assert!(lead.note.starts_with("1000 against ") && lead.note.contains("(Map-free bar)"), "{lead:?}");
        // The oracle ends every task, so its lead is the most any method could have.
        assert!(lead.note.ends_with(&format!("no method could lead by more than {:+.0}", lead.measured)), "{lead:?}");
        assert_eq!(lead.met, lead.measured >= 50.0);
        assert!(score_targets(&config, &methods[..1].to_vec(), &[], 4, 11).unwrap().is_empty(), "no bar, no targets");
        // The chain less its student is a rival too: here the oracle stands in for it, so the
        // lead is over it, and nil.
        let mut with_ablation = methods.clone();
        with_ablation.push((CHAIN_LESS_STUDENT_LABEL.into(), named("oracle")));
        let rows = score_targets(&config, &with_ablation, &[], 4, 11).unwrap();
        let lead = &rows[5];
        assert!(lead.note.contains(&format!("({CHAIN_LESS_STUDENT_LABEL})")) && lead.measured == 0.0 && !lead.met, "{lead:?}");
        assert!(lead.note.ends_with("no method could lead by more than +0"), "the oracle's rival leaves no room: {lead:?}");
    }

    #[test]
    fn the_level_that_is_the_config_s_world_takes_the_report_s_own_evaluations() {
        let config = Config::default().at_world_level(WorldLevel::L2);
        let obs_dim = World::new(config.clone()).unwrap().env_spec("unknown").unwrap().obs_dim();
        let named = |name: &str| policy_by_name(name, obs_dim, &config.baselines, config.motion.max_step_km).unwrap();
        let methods: Methods = vec![(COMPOSITE_LABEL.into(), named("oracle")), (MAP_FREE_LABEL.into(), named("parallel"))];
        // What the report measured in its own world (L2): marked by an SR no oracle scores.
        let known = |suite: &str, sr: f64| {
            let (mut s, _) = score(&World::new(config.clone()).unwrap(), suite, COMPOSITE_LABEL, &methods[0].1, 2, 11).unwrap();
            s.sr_permille = sr;
            s
        };
        let rows = score_targets(&config, &methods, &[known("unknown", 123.0), known("long", 456.0)], 4, 11).unwrap();
        let measured = |target: &str| rows.iter().find(|r| r.target == target).unwrap().measured;
        assert_eq!((measured("L2 unknown SR"), measured("L2 long SR")), (123.0, 456.0), "{rows:?}");
        // The other levels are other worlds: scored afresh.
        assert_eq!((measured("L1 unknown SR"), measured("L1 long SR")), (1000.0, 1000.0), "{rows:?}");
    }

    #[test]
    fn a_row_is_met_at_its_threshold_and_a_lead_reads_signed() {
        let rows = vec![
            TargetRow::new("L1 unknown SPL", 900.0, 900.0, String::new()),
            TargetRow::new("L2 unknown SR", 949.0, 950.0, String::new()),
            TargetRow::new("L2 lead over every map-free method", -4.0, 50.0, "925 against 929 (Map-free bar)".into()),
        ];
        assert_eq!(rows.iter().map(|r| r.met).collect::<Vec<_>>(), [true, false, false]);
        let md = markdown(&rows, 1000, 7);
        assert!(md.contains("| L1 unknown SPL | 900 | 900 | yes |"), "{md}");
        assert!(md.contains("| L2 unknown SR | 949 | 950 | no |"), "{md}");
        assert!(md.contains("| L2 lead over every map-free method | -4: 925 against 929 (Map-free bar) | +50 | no |"), "{md}");
    }
}
