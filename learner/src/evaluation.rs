//! Evaluation during training and best-policy selection, as Stable-Baselines3's
//! `EvalCallback` does it: every `train.eval_every` env steps the deterministic policy (no
//! exploration noise) flies a fixed, seeded validation set of the teacher's own region; its
//! SR and SPL are logged (`eval/sr`, `eval/spl` in `progress.csv`), and the best policy so far
//! is kept as `best.safetensors` beside `best.json` (its evaluation). One implementation for
//! `geonav train` and the distributed learner.
//!
//! Two switches make selection harder to fool: `train.eval_regions` pools the validation sets
//! of several regions (a residual on a controller that works everywhere must not unlearn that
//! elsewhere), and `train.selection_margin` replaces the best policy only when the candidate's
//! lead is more than that many standard errors of the paired per-task SPL differences (the
//! same tasks flown by both), so a lead within the validation set's noise is not taken.
//!
//! The validation tasks come from a stream of their own (`validation_seed`), so they are
//! never tasks of an evaluation suite (`geonav eval`, the report), whatever the seeds: selection
//! never sees the tasks it is reported on. "Best" ranks by SPL, then SR: SPL already counts
//! only successes, so it is the finer of the two.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use geonav_common::World;
use geonav_common::config::{TeacherChoice, TeacherConfig, TrainConfig};
use geonav_common::env::EnvSpec;
use geonav_common::error_context::Context;
use geonav_common::evaluate::evaluate;
use geonav_common::metrics::SuiteSummary;
use geonav_common::nn::policy::{NetworkPolicy, PolicyNet};
use geonav_common::task::{Task, derive_seed};
use serde::{Deserialize, Serialize};

use geonav_common::nn::network_file::save_policy_file;

/// The best policy of a training run, in its run directory.
pub const BEST_POLICY_FILE: &str = "best.safetensors";
/// The evaluation that made it the best.
pub const BEST_JSON: &str = "best.json";

/// The stream index of the validation tasks ("VALIDATE"): apart from the streams of every
/// evaluation suite, which index tasks by their position 0, 1, 2, ...
const VALIDATION_STREAM: u64 = 0x5641_4c49_4441_5445;

/// The seed the validation tasks are drawn with.
pub fn validation_seed(eval_seed: u64) -> u64 {
    derive_seed(eval_seed, VALIDATION_STREAM)
}

/// The validation set of `region`: `train.eval_tasks` tasks of its suite.
pub fn validation_tasks(world: &World, region: &str, train: &TrainConfig) -> crate::error::Result<(Arc<EnvSpec>, Vec<Task>)> {
    let spec = world.env_spec(region)?;
    let tasks = world.tasks(&spec, validation_seed(train.eval_seed), train.eval_tasks)?;
    Ok((spec, tasks))
}

/// The regions a teacher of `region` is validated on: `train.eval_regions`, or its own.
pub fn validation_regions(region: &str, train: &TrainConfig) -> Vec<String> {
    if train.eval_regions.is_empty() { vec![region.to_string()] } else { train.eval_regions.clone() }
}

/// One evaluation on the validation set.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    pub env_steps: u64,
    pub sr_permille: f64,
    pub spl_permille: f64,
}

impl Evaluation {
    /// Higher SPL, or equal SPL and higher SR.
    pub fn better_than(&self, other: &Evaluation) -> bool {
        (self.spl_permille, self.sr_permille) > (other.spl_permille, other.sr_permille)
    }
}

/// What `best.json` holds: the best evaluation and the SPL of each of its validation tasks
/// (for the paired comparison of `train.selection_margin`; absent in older records).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BestRecord {
    #[serde(flatten)]
    pub evaluation: Evaluation,
    #[serde(default)]
    pub task_spl: Vec<f64>,
}

/// Whether a candidate whose per-task SPL is `candidate` should replace the best so far.
/// With `margin` 0 it is [`Evaluation::better_than`]; above 0 it must also lead by more
/// than `margin` standard errors of the paired differences over the same tasks. A record of
/// another task count (another validation set) is compared by the plain rule.
pub fn replaces_best(candidate: (&Evaluation, &[f64]), best: &BestRecord, margin: f64) -> bool {
    let (e, spl) = candidate;
    if !e.better_than(&best.evaluation) {
        return false;
    }
    if margin == 0.0 || spl.len() != best.task_spl.len() || spl.len() < 2 {
        return true;
    }
    let n = spl.len() as f64;
    let d: Vec<f64> = spl.iter().zip(&best.task_spl).map(|(a, b)| a - b).collect();
    let mean = d.iter().sum::<f64>() / n;
    let var = d.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    mean > margin * (var / n).sqrt()
}

/// Evaluates a learner's policy on schedule and keeps the best one.
pub struct Evaluator {
    /// One validation set per region of `train.eval_regions` (pooled).
    sets: Vec<(Arc<EnvSpec>, Vec<Task>)>,
    every: u64,
    /// No evaluation before this many env steps (the policy is not trained yet).
    learning_starts: u64,
    margin: f64,
    out_dir: PathBuf,
    best: Option<BestRecord>,
}

impl Evaluator {
    /// The evaluator of a teacher of `region` writing into `out_dir`, or `None` when
    /// `train.eval_every` is 0. On `resume` it continues from the `best.json` it finds.
    pub fn new(world: &World, region: &str, config: &TeacherConfig, out_dir: &Path, resume: bool) -> crate::error::Result<Option<Self>> {
        let train = &config.train;
        if train.eval_every == 0 {
            return Ok(None);
        }
        let sets = validation_regions(region, train)
            .iter()
            .map(|r| validation_tasks(world, r, train))
            .collect::<crate::error::Result<Vec<_>>>()?;
        let best_json = out_dir.join(BEST_JSON);
        let best = if resume && best_json.is_file() && out_dir.join(BEST_POLICY_FILE).is_file() {
            let text = std::fs::read(&best_json).context_of(|| format!("reading {}", best_json.display()))?;
            Some(serde_json::from_slice(&text).context_of(|| format!("{} is not a best-policy record", best_json.display()))?)
        } else {
            None
        };
        let (every, learning_starts, margin) = (train.eval_every, config.td3.learning_starts, train.selection_margin);
        Ok(Some(Self { sets, every, learning_starts, margin, out_dir: out_dir.to_path_buf(), best }))
    }

    /// Whether an evaluation is due on the way from `from` to `to` env steps: the end of the
    /// random warm-up of `td3.learning_starts` steps, or a multiple of `train.eval_every` crossed
    /// after it. The first evaluation is thus of the policy as it starts to learn, so a run
    /// never hands on a policy worse on validation than its starting point (which matters with
    /// `td3.actor_output_init = "zero"`, whose untrained actor is a controller).
    pub fn due(&self, from: u64, to: u64) -> bool {
        let warm_up_ends = from < self.learning_starts && to >= self.learning_starts;
        warm_up_ends || (to >= self.learning_starts && to / self.every > from / self.every)
    }

    /// The best evaluation so far.
    pub fn best(&self) -> Option<Evaluation> {
        self.best.as_ref().map(|b| b.evaluation)
    }

    /// Evaluates `actor` at `env_steps`; if it is the best so far, saves it as
    /// `best.safetensors` and its evaluation as `best.json` (both atomically).
    pub fn evaluate(&mut self, env_steps: u64, actor: &PolicyNet) -> crate::error::Result<Evaluation> {
        let policy = NetworkPolicy { name: "validation".into(), snapshot: actor.snapshot()? };
        let episodes: Vec<_> = self.sets.iter().flat_map(|(spec, tasks)| evaluate(spec, tasks, || policy.clone())).collect();
        let summary = SuiteSummary::new("validation", "validation", &episodes);
        let e = Evaluation { env_steps, sr_permille: summary.sr_permille, spl_permille: summary.spl_permille };
        let task_spl: Vec<f64> = episodes.iter().map(|m| m.spl).collect();
        if self.best.as_ref().is_none_or(|b| replaces_best((&e, &task_spl), b, self.margin)) {
            let record = BestRecord { evaluation: e, task_spl };
            save_policy_file(&self.out_dir.join(BEST_POLICY_FILE), actor)?;
            geonav_common::atomic_file::write_atomic(
                &self.out_dir.join(BEST_JSON),
                &[serde_json::to_string_pretty(&record).context_of(|| "the best-policy record".into())?.as_bytes()],
            )
            .context_of(|| format!("writing {}", self.out_dir.join(BEST_JSON).display()))?;
            tracing::info!(env_steps, sr = e.sr_permille, spl = e.spl_permille, "new best policy on the validation set");
            self.best = Some(record);
        }
        Ok(e)
    }
}

/// The policy of the teacher in `run_dir` that `choice` hands on: its `best.safetensors` when
/// `Best` and there is one, else the run directory (its newest checkpoint).
pub fn teacher_policy(run_dir: &Path, choice: TeacherChoice) -> PathBuf {
    let best = run_dir.join(BEST_POLICY_FILE);
    if choice == TeacherChoice::Best && best.is_file() { best } else { run_dir.to_path_buf() }
}

#[cfg(test)]
mod tests {
    use geonav_common::nn::policy::PolicyShape;
    use rand::SeedableRng;

    use super::*;
    use geonav_common::Config;
    use geonav_common::nn::network_file::load_policy;

    fn world() -> World {
        World::new(Config::default()).unwrap()
    }

    #[test]
    fn best_policy_is_the_one_of_the_best_logged_evaluation() {
        let world = world();
        let dir = tempfile::tempdir().unwrap();
        let mut config = Config { train: TrainConfig { eval_every: 1, eval_tasks: 30, ..TrainConfig::default() }, ..Config::default() };
        config.td3.learning_starts = 10;
        let mut ev = Evaluator::new(&world, "A", &config.teacher(None), dir.path(), false).unwrap().unwrap();
        let obs_dim = world.env_spec("A").unwrap().obs_dim();
        let shape = PolicyShape { obs_dim, act_dim: 2, hidden: [16, 16] };
        let mut logged = Vec::new();
        let mut nets = Vec::new();
        for k in 0..6u64 {
            let net = PolicyNet::init(shape, &mut rand_pcg::Pcg64Mcg::seed_from_u64(k)).unwrap();
            logged.push(ev.evaluate(100 * (k + 1), &net).unwrap());
            nets.push(net);
        }
        let best_k = (0..logged.len()).fold(0, |b, k| if logged[k].better_than(&logged[b]) { k } else { b });
        let record: Evaluation = serde_json::from_slice(&std::fs::read(dir.path().join(BEST_JSON)).unwrap()).unwrap();
        assert_eq!(record, logged[best_k], "best.json is the best logged evaluation");
        let (saved, _) = load_policy(&dir.path().join(BEST_POLICY_FILE)).unwrap();
        let obs: Vec<f32> = (0..obs_dim).map(|i| (i as f32 * 0.7).cos()).collect();
        assert_eq!(saved.snapshot().unwrap().act2(&obs), nets[best_k].snapshot().unwrap().act2(&obs), "best.safetensors is that policy");
        // A resumed evaluator keeps the record, and a worse policy does not replace it.
        let mut again = Evaluator::new(&world, "A", &config.teacher(None), dir.path(), true).unwrap().unwrap();
        assert_eq!(again.best(), Some(logged[best_k]));
        assert_eq!(again.best.as_ref().unwrap().task_spl.len(), 30, "best.json keeps the per-task SPL");
        let worst_k = (0..logged.len()).fold(0, |w, k| if logged[w].better_than(&logged[k]) { k } else { w });
        if logged[best_k].better_than(&logged[worst_k]) {
            again.evaluate(10_000, &nets[worst_k]).unwrap();
            assert_eq!(again.best(), Some(logged[best_k]));
        }
        assert!(ev.due(99, 100) && !ev.due(5, 6), "due every step, but not in the warm-up");
        assert!(ev.due(9, 10) && !ev.due(8, 9), "due at the end of the warm-up, before any update");
        let sparse = Evaluator { every: 50, ..again };
        assert!(!sparse.due(120, 149) && sparse.due(149, 150));
        assert!(sparse.due(9, 10) && !sparse.due(10, 11), "the warm-up's end even off the schedule");
    }

    #[test]
    fn a_lead_within_the_paired_noise_does_not_replace_the_best() {
        let best_spl: Vec<f64> = (0..100).map(|k| 0.9 + 0.05 * ((k as f64) * 1.3).sin()).collect();
        let mean = |v: &[f64]| 1000.0 * v.iter().sum::<f64>() / v.len() as f64;
        let eval = |spl: &[f64]| Evaluation { env_steps: 1, sr_permille: 1000.0, spl_permille: mean(spl) };
        let best = BestRecord { evaluation: eval(&best_spl), task_spl: best_spl.clone() };
        // A uniform lead of 2 per mille: no noise at all, so any margin takes it.
        let steady: Vec<f64> = best_spl.iter().map(|s| s + 0.002).collect();
        assert!(replaces_best((&eval(&steady), &steady), &best, 3.0));
        // The same mean lead from one task far better and the rest a little worse: noise.
        let mut lucky: Vec<f64> = best_spl.iter().map(|s| s - 0.001).collect();
        lucky[0] += 0.3;
        assert!(mean(&lucky) > mean(&best_spl));
        assert!(replaces_best((&eval(&lucky), &lucky), &best, 0.0), "margin 0 is the plain rule");
        assert!(!replaces_best((&eval(&lucky), &lucky), &best, 2.0), "a one-task lead is within the noise");
        // Worse never replaces, and a record of another validation set falls back to the plain rule.
        let worse: Vec<f64> = best_spl.iter().map(|s| s - 0.01).collect();
        assert!(!replaces_best((&eval(&worse), &worse), &best, 0.0));
        let other = BestRecord { task_spl: vec![0.5; 7], ..best.clone() };
        assert!(replaces_best((&eval(&lucky), &lucky), &other, 2.0));
    }

    #[test]
    fn validation_pools_the_eval_regions() {
        let world = world();
        let dir = tempfile::tempdir().unwrap();
        let train = TrainConfig { eval_every: 1, eval_tasks: 5, eval_regions: vec!["A".into(), "C".into()], ..TrainConfig::default() };
        let config = Config { train, ..Config::default() };
        let ev = Evaluator::new(&world, "B", &config.teacher(None), dir.path(), false).unwrap().unwrap();
        let suites: Vec<&str> = ev.sets.iter().map(|(spec, tasks)| (tasks.len() == 5).then_some(spec.suite.as_str()).unwrap()).collect();
        assert_eq!(suites, ["A", "C"]);
        let own = Evaluator::new(
            &world,
            "B",
            &Config { train: TrainConfig { eval_every: 1, ..TrainConfig::default() }, ..Config::default() }.teacher(None),
            dir.path(),
            false,
        );
        assert_eq!(own.unwrap().unwrap().sets.iter().map(|(s, _)| s.suite.as_str()).collect::<Vec<_>>(), ["B"]);
    }

    #[test]
    fn validation_tasks_never_overlap_the_evaluation_suites() {
        let world = world();
        let config = Config::default();
        for eval_seed in [0, 1, config.train.eval_seed] {
            let train = TrainConfig { eval_seed, eval_tasks: 200, ..TrainConfig::default() };
            let (spec, validation) = validation_tasks(&world, "A", &train).unwrap();
            // The report's seed, `geonav eval`'s default (0) and the validation seed itself.
            for suite_seed in [config.report.seed, 0, 1, eval_seed] {
                let suite = world.tasks(&spec, suite_seed, 1000).unwrap();
                let shared = validation.iter().filter(|v| suite.iter().any(|t| t.start == v.start)).count();
                assert_eq!(shared, 0, "validation seed {eval_seed} shares {shared} starts with suite seed {suite_seed}");
            }
        }
    }

    #[test]
    fn the_teacher_choice_picks_best_only_when_there_is_one() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(teacher_policy(dir.path(), TeacherChoice::Best), dir.path());
        std::fs::write(dir.path().join(BEST_POLICY_FILE), b"x").unwrap();
        assert_eq!(teacher_policy(dir.path(), TeacherChoice::Best), dir.path().join(BEST_POLICY_FILE));
        assert_eq!(teacher_policy(dir.path(), TeacherChoice::Last), dir.path());
    }
}
