//! The distillation loop: rounds of collect (the student in every region, states labelled by
//! that region's teacher) then train (MSE, batches interleaved round robin over the regions'
//! datasets), validated on a seeded task set per region; it stops when the mean validation SR
//! (or SPL, `distill.select`) has not improved for `distill.patience` rounds (or after
//! `distill.max_rounds`). The best student is `policy.safetensors`.
//!
//! Outputs in `out_dir`: `policy.safetensors` (the best student so far), a TensorBoard event
//! file (`train.tensorboard`: `distill/<region>/train_loss`, `validation_sr`, `validation_spl`,
//! `distill/validation`, `distill/dagger_beta` by round), `distill.csv` (per
//! round and region: dataset size, training loss, validation SR and SPL), `checkpoints/`
//! (student, Adam, datasets and counters after every round, atomic, the newest usable one is
//! resumed), `summary.json`.

use geonav_common::shutdown::Shutdown;
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use candle_core::{Device, Tensor};
use geonav_common::World;
use geonav_common::config::{DistillConfig, DistillerConfig, StudentSelection};
use geonav_common::env::EnvSpec;
use geonav_common::error_context::Context;
use geonav_common::evaluate::evaluate;
use geonav_common::metrics::SuiteSummary;
use geonav_common::nn::network_file::{
    self, CheckpointError, POLICY_FILE, expect_format_version, invalid, load_policy, named_adam, named_mlp, read, read_adam, read_mlp,
    save_policy_file, write_atomic,
};
use geonav_common::nn::policy::{NetworkPolicy, PolicyNet, PolicyShape, PolicySnapshot};
use geonav_common::seed_streams::SeedStreams;
use geonav_common::task::Task;
use geonav_common::tensorboard::EventWriter;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::collect::{RegionEnv, collect};
use crate::dataset::Dataset;
use crate::error::{DistillError, Result};
use crate::interleave::dataset_of;
use crate::student::Student;

/// Where the teachers are and where the student goes.
#[derive(Clone, Debug)]
pub struct DistillOptions {
    /// `(region, teacher)`: a checkpoint file, a run directory or a policy file per region.
    pub teachers: Vec<(String, PathBuf)>,
    pub out_dir: PathBuf,
    pub resume: bool,
}

/// One region's validation result.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RegionScore {
    pub region: String,
    pub sr_permille: f64,
    pub spl_permille: f64,
}

/// What a distillation reports.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DistillSummary {
    pub rounds: u32,
    pub best_round: u32,
    /// Mean validation SR of the best student over the regions, per mille.
    pub best_validation_sr: f64,
    pub validation: Vec<RegionScore>,
    pub states_per_region: Vec<(String, usize)>,
    pub wall_s: f64,
    pub policy: PathBuf,
    /// Stopped by a signal before converging.
    pub interrupted: bool,
}

const FORMAT_VERSION: u32 = 1;

/// Counters of a distillation, kept in its checkpoints.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct DistillState {
    format_version: u32,
    /// Rounds completed.
    round: u32,
    /// The best round's mean validation score (`distill.select`).
    best_score: f64,
    best_round: u32,
    since_best: u32,
    rng: Pcg64Mcg,
    adam_t: u64,
    shape: PolicyShape,
    regions: Vec<String>,
    /// Per region: the dataset's ring position.
    next: Vec<usize>,
    best_validation: Vec<RegionScore>,
}

/// The mean of one metric over the regions' scores (0 when there are none).
fn mean_over(scores: &[RegionScore], metric: fn(&RegionScore) -> f64) -> f64 {
    scores.iter().map(metric).sum::<f64>() / scores.len().max(1) as f64
}

/// Runs (or resumes) a distillation of `opts.teachers` into one student.
pub fn distill(config: &DistillerConfig, opts: &DistillOptions, shutdown: &Shutdown) -> Result<DistillSummary> {
    let c = &config.distill;
    std::fs::create_dir_all(&opts.out_dir).context_of(|| format!("creating {}", opts.out_dir.display()))?;
    let world = World::new(config.env.clone())?;
    // The rollouts' worlds: `train.world_levels` in turn, round by round (or this one).
    let levels = world.training_worlds(&config.train.world_levels)?;
    let rollout_worlds: Vec<&World> = if levels.is_empty() { vec![&world] } else { levels.iter().collect() };
    let (mut teachers, shape) = load_teachers(&world, &opts.teachers)?;
    let regions: Vec<String> = opts.teachers.iter().map(|(r, _)| r.clone()).collect();
    let ckpt_dir = network_file::checkpoint_dir(&opts.out_dir);
    let (mut student, mut datasets, mut state) = match opts.resume.then(|| load_latest(&ckpt_dir, c, shape, &regions)).transpose()? {
        Some(Some(loaded)) => loaded,
        _ => fresh(c, shape, &regions)?,
    };
    let mut validation = Vec::new();
    let seeds = SeedStreams::new(c.seed);
    for region in &regions {
        let spec = world.env_spec(region)?;
        let tasks = world.tasks(&spec, seeds.distill_validation(region), c.validation_tasks)?;
        validation.push((region.clone(), spec, tasks));
    }
    let mut log = open_log(&opts.out_dir.join("distill.csv"), opts.resume, state.round)?;
    let mut events = if config.train.tensorboard {
        Some(EventWriter::create(&opts.out_dir).context_of(|| format!("creating an event file in {}", opts.out_dir.display()))?)
    } else {
        None
    };
    let start = Instant::now();
    let mut interrupted = false;
    while state.round < c.max_rounds && state.since_best < c.patience {
        if shutdown.requested() {
            interrupted = true;
            break;
        }
        let beta = c.dagger_beta * c.dagger_decay.powi(state.round as i32);
        let mut snapshot = student.net.snapshot()?;
        // Each round's episodes come from an env seeded by the round, so that a round is the
        // same whether its process started at round 0 or resumed just before it.
        for (i, region) in regions.iter().enumerate() {
            let w = rollout_worlds[state.round as usize % rollout_worlds.len()];
            let mut env = RegionEnv::new(w.env(region, seeds.distill_env(region, state.round))?)?;
            collect(&mut env, &mut snapshot, &mut teachers[i], c.states_per_round, beta, &mut state.rng, &mut datasets[i])?;
        }
        let losses = train_round(&mut student, &datasets, c, &mut state.rng)?;
        let scores = validate(&student, &validation)?;
        let score = match c.select {
            StudentSelection::Sr => mean_over(&scores, |s| s.sr_permille),
            StudentSelection::Spl => mean_over(&scores, |s| s.spl_permille),
        };
        let round = Round { index: state.round, scores: &scores, losses: &losses, datasets: &datasets, score, beta };
        log_round(&mut log, events.as_mut(), &round)?;
        tracing::info!(round = state.round, select = ?c.select, validation = score, "distillation round done");
        if score > state.best_score {
            (state.best_score, state.best_round, state.since_best, state.best_validation) = (score, state.round, 0, scores);
            save_policy_file(&opts.out_dir.join(POLICY_FILE), &student.net)?;
        } else {
            state.since_best += 1;
        }
        state.round += 1;
        state.adam_t = student.opt.t;
        state.next = datasets.iter().map(|d| d.next).collect();
        save(&ckpt_dir, &student, &datasets, &state)?;
    }
    let summary = DistillSummary {
        rounds: state.round,
        best_round: state.best_round,
        best_validation_sr: mean_over(&state.best_validation, |s| s.sr_permille),
        validation: state.best_validation.clone(),
        states_per_region: regions.iter().cloned().zip(datasets.iter().map(Dataset::len)).collect(),
        wall_s: start.elapsed().as_secs_f64(),
        policy: opts.out_dir.join(POLICY_FILE),
        interrupted,
    };
    let json = serde_json::to_string_pretty(&summary).context_of(|| "the distillation summary".into())?;
    geonav_common::atomic_file::write_atomic(&opts.out_dir.join("summary.json"), &[json.as_bytes()])
        .context_of(|| format!("writing {}/summary.json", opts.out_dir.display()))?;
    Ok(summary)
}

/// The teachers' policies, checked against their regions' observations and against each
/// other (a student has one architecture), and that architecture.
fn load_teachers(world: &World, teachers: &[(String, PathBuf)]) -> Result<(Vec<PolicySnapshot>, PolicyShape)> {
    let mut snapshots = Vec::new();
    let mut shape = None;
    for (region, path) in teachers {
        let (net, file) = load_policy(path).map_err(|source| DistillError::Teacher { region: region.clone(), source })?;
        let obs_dim = world.env_spec(region)?.obs_dim();
        if net.shape.obs_dim != obs_dim {
            return Err(DistillError::Mismatch(format!(
                "teacher {} observes {} values; region {region} has {obs_dim} (check observation.mode)",
                file.display(),
                net.shape.obs_dim
            )));
        }
        if shape.is_some_and(|s| s != net.shape) {
            return Err(DistillError::Mismatch(format!(
                "teacher {} has shape {:?}, the others {:?}: a student needs one architecture",
                file.display(),
                net.shape,
                shape
            )));
        }
        shape = Some(net.shape);
        snapshots.push(net.snapshot()?);
    }
    let shape = shape.ok_or(DistillError::NoTeachers)?;
    Ok((snapshots, shape))
}

/// A new student, empty datasets, and round 0.
fn fresh(c: &DistillConfig, shape: PolicyShape, regions: &[String]) -> Result<(Student, Vec<Dataset>, DistillState)> {
    let mut rng = Pcg64Mcg::seed_from_u64(c.seed);
    let student = Student::new(shape, c.learning_rate, &mut rng)?;
    let datasets = regions.iter().map(|_| Dataset::new(shape.obs_dim, shape.act_dim, c.dataset_capacity)).collect();
    let state = DistillState {
        format_version: FORMAT_VERSION,
        round: 0,
        best_score: -1.0,
        best_round: 0,
        since_best: 0,
        rng,
        adam_t: 0,
        shape,
        regions: regions.to_vec(),
        next: vec![0; regions.len()],
        best_validation: Vec::new(),
    };
    Ok((student, datasets, state))
}

/// What one round logs.
struct Round<'a> {
    index: u32,
    scores: &'a [RegionScore],
    losses: &'a [f64],
    datasets: &'a [Dataset],
    /// The selection score (mean validation SR or SPL).
    score: f64,
    beta: f64,
}

/// A round's rows of `distill.csv` (one per region) and, with `train.tensorboard`, its
/// scalars: `distill/<region>/train_loss`, `validation_sr`, `validation_spl`,
/// `distill/validation` and `distill/dagger_beta` at step `round`.
fn log_round(log: &mut std::fs::File, events: Option<&mut EventWriter>, r: &Round) -> Result<()> {
    let mut scalars = vec![("distill/validation".to_string(), r.score as f32), ("distill/dagger_beta".to_string(), r.beta as f32)];
    for ((s, loss), dataset) in r.scores.iter().zip(r.losses).zip(r.datasets) {
        writeln!(log, "{},{},{},{loss},{},{},{}", r.index, s.region, dataset.len(), s.sr_permille, s.spl_permille, r.beta)
            .context_of(|| "writing distill.csv".into())?;
        for (name, v) in [("train_loss", *loss), ("validation_sr", s.sr_permille), ("validation_spl", s.spl_permille)] {
            scalars.push((format!("distill/{}/{name}", s.region), v as f32));
        }
    }
    log.flush().context_of(|| "writing distill.csv".into())?;
    if let Some(events) = events {
        let tagged: Vec<(&str, f32)> = scalars.iter().filter(|(_, v)| v.is_finite()).map(|(t, v)| (t.as_str(), *v)).collect();
        events.scalars(r.index as i64, &tagged).and_then(|()| events.flush()).context_of(|| "writing the distiller's event file".into())?;
    }
    Ok(())
}

/// `distill.csv` for appending: with its header when new, without the rows of rounds a
/// resumed distillation runs again.
fn open_log(log_path: &Path, resume: bool, round: u32) -> Result<std::fs::File> {
    let has_header = resume && log_path.exists() && keep_rounds_before(log_path, round)?;
    let mut log =
        std::fs::OpenOptions::new().create(true).append(true).open(log_path).context_of(|| format!("opening {}", log_path.display()))?;
    if !has_header {
        writeln!(log, "round,region,dataset_states,train_loss,validation_sr,validation_spl,dagger_beta")
            .context_of(|| format!("writing {}", log_path.display()))?;
    }
    Ok(log)
}

/// `distill.updates_per_round` MSE steps, batches interleaved round robin over the regions'
/// non-empty datasets; the mean loss per region (NaN for one that got no batch).
fn train_round(student: &mut Student, datasets: &[Dataset], c: &DistillConfig, rng: &mut Pcg64Mcg) -> Result<Vec<f64>> {
    let nonempty: Vec<usize> = (0..datasets.len()).filter(|&i| !datasets[i].is_empty()).collect();
    let mut losses = vec![(0.0f64, 0u64); datasets.len()];
    for u in 0..c.updates_per_round {
        let k = dataset_of(u, &nonempty);
        let (obs, act) = datasets[k].sample(c.batch_size, rng);
        losses[k].0 += student.step(&obs, &act)? as f64;
        losses[k].1 += 1;
    }
    Ok(losses.into_iter().map(|(sum, n)| if n == 0 { f64::NAN } else { sum / n as f64 }).collect())
}

/// The student on each region's validation tasks.
fn validate(student: &Student, validation: &[(String, Arc<EnvSpec>, Vec<Task>)]) -> Result<Vec<RegionScore>> {
    let snapshot = student.net.snapshot()?;
    let policy = NetworkPolicy { name: "student".into(), snapshot };
    Ok(validation
        .iter()
        .map(|(region, spec, tasks)| {
            let s = SuiteSummary::new(region, "student", &evaluate(spec, tasks, || policy.clone()));
            RegionScore { region: region.clone(), sr_permille: s.sr_permille, spl_permille: s.spl_permille }
        })
        .collect())
}

/// On resume: drops the rows of `distill.csv` from round `round` on. A round is logged before
/// its checkpoint is written, so a process killed in between logged a round that the resumed
/// one runs again; without this it would appear twice. False when not even the header was
/// complete (the log is then empty and wants its header again).
fn keep_rounds_before(log_path: &Path, round: u32) -> Result<bool> {
    let text = std::fs::read_to_string(log_path).context_of(|| format!("reading {}", log_path.display()))?;
    let kept = geonav_common::resumed_log::rows_where(&text, "round", |r| r < u64::from(round));
    geonav_common::atomic_file::write_atomic(log_path, &[kept.as_bytes()]).context_of(|| format!("rewriting {}", log_path.display()))?;
    Ok(!kept.is_empty())
}

fn tensor_err(path: &Path) -> impl Fn(candle_core::Error) -> CheckpointError + '_ {
    move |e| invalid(path, e.to_string())
}

/// Writes `checkpoints/step-<round>.safetensors`: the student, its Adam moments, every dataset
/// and the counters, in one atomic file; keeps the newest two.
fn save(dir: &Path, student: &Student, datasets: &[Dataset], state: &DistillState) -> Result<()> {
    std::fs::create_dir_all(dir).context_of(|| format!("creating {}", dir.display()))?;
    let path = dir.join(format!("step-{:012}.safetensors", state.round));
    let mut tensors = named_mlp("actor.", &student.net.mlp);
    tensors.extend(named_adam("adam.", &student.opt, &student.net.mlp)?);
    for (i, d) in datasets.iter().enumerate() {
        let n = d.len();
        tensors.push((format!("dataset.{i}.obs"), Tensor::from_slice(&d.obs, (n, d.obs_dim), &Device::Cpu).map_err(tensor_err(&path))?));
        tensors.push((
            format!("dataset.{i}.actions"),
            Tensor::from_slice(&d.actions, (n, d.act_dim), &Device::Cpu).map_err(tensor_err(&path))?,
        ));
    }
    let meta = HashMap::from([("geonav".to_string(), serde_json::to_string(state).context_of(|| "the distillation state".into())?)]);
    let bytes = safetensors::serialize(tensors, Some(meta)).map_err(|e| invalid(&path, e.to_string()))?;
    write_atomic(&path, &bytes)?;
    network_file::prune(dir, 2, &path);
    Ok(())
}

type Restored = (Student, Vec<Dataset>, DistillState);

/// The newest usable checkpoint (older ones are tried when newer ones fail; each failure is
/// logged with its reason). `None`: there is none.
fn load_latest(dir: &Path, config: &DistillConfig, shape: PolicyShape, regions: &[String]) -> Result<Option<Restored>> {
    let files = network_file::list(dir);
    for path in &files {
        match load(path, config, shape, regions) {
            Ok(r) => {
                tracing::info!(path = %path.display(), round = r.2.round, "resuming the distillation");
                return Ok(Some(r));
            }
            Err(e) => tracing::warn!("skipping a distillation checkpoint: {e}"),
        }
    }
    if !files.is_empty() {
        return Err(DistillError::NoUsableCheckpoint { dir: dir.to_path_buf(), count: files.len() });
    }
    Ok(None)
}

fn load(path: &Path, config: &DistillConfig, shape: PolicyShape, regions: &[String]) -> Result<Restored, CheckpointError> {
    let (tensors, meta) = read(path)?;
    expect_format_version(path, &meta, FORMAT_VERSION)?;
    let state: DistillState = serde_json::from_str(&meta).map_err(|e| invalid(path, format!("bad metadata: {e}")))?;
    if state.shape != shape || state.regions != regions {
        return Err(invalid(
            path,
            format!("distils {:?} with shape {:?}; asked for {regions:?} with {shape:?}", state.regions, state.shape),
        ));
    }
    let mlp = read_mlp(&tensors, path, "actor.", geonav_common::nn::mlp::Head::Tanh, shape.mlp())?;
    let opt = read_adam(&tensors, path, "adam.", &mlp, config.learning_rate, state.adam_t)?;
    let mut datasets = Vec::new();
    for i in 0..regions.len() {
        let mut d = Dataset::new(shape.obs_dim, shape.act_dim, config.dataset_capacity);
        for (name, dim, dst) in [("obs", shape.obs_dim, &mut d.obs), ("actions", shape.act_dim, &mut d.actions)] {
            let key = format!("dataset.{i}.{name}");
            let t = tensors.get(&key).ok_or_else(|| invalid(path, format!("tensor {key} is missing")))?;
            let dims = t.dims();
            if dims.len() != 2 || dims[1] != dim || dims[0] > d.capacity {
                return Err(invalid(path, format!("tensor {key} has shape {dims:?}, expected [at most {}, {dim}]", d.capacity)));
            }
            *dst = t.flatten_all().and_then(|t| t.to_vec1::<f32>()).map_err(tensor_err(path))?;
            if dst.iter().any(|x| !x.is_finite()) {
                return Err(invalid(path, format!("non-finite value in {key}")));
            }
        }
        if d.obs.len() / shape.obs_dim != d.len() {
            return Err(invalid(path, format!("dataset {i}: observations and actions differ in count")));
        }
        d.next = state.next.get(i).copied().unwrap_or(0) % d.capacity.max(1);
        datasets.push(d);
    }
    Ok((Student { net: PolicyNet { shape, mlp }, opt }, datasets, state))
}

#[cfg(test)]
mod log_tests {
    use super::keep_rounds_before;

    #[test]
    fn a_resumed_log_keeps_only_the_rounds_before_the_checkpoint() {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("distill.csv");
        std::fs::write(&log, "round,region\n0,A\n0,B\n1,A\n1,B\n2,A\n").unwrap();
        assert!(keep_rounds_before(&log, 1).unwrap());
        assert_eq!(std::fs::read_to_string(&log).unwrap(), "round,region\n0,A\n0,B\n");
        // A torn last line goes, even of a round before the checkpoint.
        std::fs::write(&log, "round,region\n0,A\n0,B\n1,A\n1").unwrap();
        keep_rounds_before(&log, 2).unwrap();
        assert_eq!(std::fs::read_to_string(&log).unwrap(), "round,region\n0,A\n0,B\n1,A\n");
        // A torn header leaves an empty log, which wants its header again.
        std::fs::write(&log, "roun").unwrap();
        assert!(!keep_rounds_before(&log, 2).unwrap());
        assert_eq!(std::fs::read_to_string(&log).unwrap(), "");
    }
}
