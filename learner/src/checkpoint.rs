//! Checkpoints: one safetensors file per checkpoint holding every network (actor, twin critics,
//! both targets) and both optimisers' moments, with the counters, RNG states and config as JSON
//! in the file's metadata (`geonav` key). Written atomically (temp file, fsync, rename, fsync of
//! the directory) as `checkpoints/step-<env steps>.safetensors`; the newest `keep` are kept.
//! Optionally the replay buffer goes beside it as `step-<env steps>.replay.safetensors`.
//!
//! Loading validates the metadata, every tensor's name, dtype, shape and finiteness, and says
//! exactly what is wrong; [`load_latest`] falls back to older checkpoints when the newest is
//! unusable, logging why.

use std::collections::HashMap;
use std::fs;
use std::path::{Path, PathBuf};

use candle_core::{Device, Tensor};
use geonav_common::config::TeacherConfig;
use geonav_common::metrics::SuccessTracker;
use geonav_common::nn::NnError;
use geonav_common::nn::mlp::Head;
pub use geonav_common::nn::network_file::{CheckpointError, FORMAT_VERSION, checkpoint_dir, list, prune, replay_path};
use geonav_common::nn::network_file::{
    META_KEY, expect_format_version, invalid, io, named_adam, named_mlp, newest_usable, read, read_adam, read_mlp, write_atomic,
};
use geonav_common::nn::policy::{PolicyNet, PolicyShape, check_tensor};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::replay::ReplayBuffer;
use crate::td3::{Profile, Td3};

/// Everything besides tensors that a resumed run needs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrainState {
    pub format_version: u32,
    pub env_steps: u64,
    pub episodes: u64,
    pub first_success_episode: Option<u64>,
    #[serde(default)]
    pub first_policy_success_episode: Option<u64>,
    pub updates: u64,
    pub actor_adam_t: u64,
    pub critic_adam_t: u64,
    pub noise_rng: Pcg64Mcg,
    pub explore_rng: Pcg64Mcg,
    pub shape: PolicyShape,
    /// The teacher's sections of the run's config ([`TeacherConfig::to_toml`]).
    pub config_toml: String,
    /// Successes of the last episodes (oldest first), for the sliding success rate.
    pub recent_successes: Vec<bool>,
    /// Whether a replay file was written beside this checkpoint.
    pub has_replay: bool,
}

impl TrainState {
    /// The state of a run at `env_steps`.
    pub fn capture(
        td3: &Td3,
        env_steps: u64,
        tracker: &SuccessTracker,
        first_policy_success_episode: Option<u64>,
        explore_rng: &Pcg64Mcg,
        config: &TeacherConfig,
    ) -> Self {
        Self {
            format_version: FORMAT_VERSION,
            env_steps,
            episodes: tracker.episodes,
            first_success_episode: tracker.first_success_episode,
            first_policy_success_episode,
            updates: td3.updates,
            actor_adam_t: td3.actor_opt.t,
            critic_adam_t: td3.critic_opt.t,
            noise_rng: td3.rng.clone(),
            explore_rng: explore_rng.clone(),
            shape: td3.shape,
            config_toml: config.to_toml(),
            recent_successes: tracker.window(),
            has_replay: false,
        }
    }
}

/// The replay file's metadata.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct ReplayMeta {
    capacity: usize,
    obs_dim: usize,
    act_dim: usize,
    len: usize,
    pos: usize,
    rng: Pcg64Mcg,
}

/// A loaded checkpoint.
pub struct Loaded {
    pub path: PathBuf,
    pub td3: Td3,
    pub state: TrainState,
    pub replay: Option<ReplayBuffer>,
}

/// Saves a checkpoint into `dir` and prunes old ones; returns its path.
pub fn save(dir: &Path, td3: &Td3, state: &TrainState, replay: Option<&ReplayBuffer>, keep: usize) -> Result<PathBuf, CheckpointError> {
    fs::create_dir_all(dir).map_err(io(dir))?;
    let path = dir.join(format!("step-{:012}.safetensors", state.env_steps));
    let to_err = |e: NnError| invalid(&path, e.to_string());
    let mut tensors = named_mlp("actor.", &td3.actor.mlp);
    tensors.extend(named_mlp("actor_target.", &td3.actor_target.mlp));
    tensors.extend(named_mlp("critic.", &td3.critic));
    tensors.extend(named_mlp("critic_target.", &td3.critic_target));
    tensors.extend(named_adam("adam.actor.", &td3.actor_opt, &td3.actor.mlp).map_err(to_err)?);
    tensors.extend(named_adam("adam.critic.", &td3.critic_opt, &td3.critic).map_err(to_err)?);
    let state = TrainState { has_replay: replay.is_some(), ..state.clone() };
    let meta = HashMap::from([(META_KEY.to_string(), serde_json::to_string(&state).map_err(|e| invalid(&path, e.to_string()))?)]);
    if let Some(rb) = replay {
        save_replay(&replay_path(&path), rb)?;
    }
    let written =
        safetensors::serialize(tensors, Some(meta)).map_err(|e| invalid(&path, e.to_string())).and_then(|b| write_atomic(&path, &b));
    if let Err(e) = written {
        // No replay is left beside a checkpoint that was not written (a full disk, say).
        let _ = fs::remove_file(replay_path(&path));
        return Err(e);
    }
    prune(dir, keep, &path);
    Ok(path)
}

fn save_replay(path: &Path, rb: &ReplayBuffer) -> Result<(), CheckpointError> {
    let dev = Device::Cpu;
    let err = |e: candle_core::Error| invalid(path, e.to_string());
    let (c, o, a) = (rb.capacity, rb.obs_dim, rb.act_dim);
    let tensors = vec![
        ("obs", Tensor::from_slice(&rb.obs, (c, o), &dev).map_err(err)?),
        ("next_obs", Tensor::from_slice(&rb.next_obs, (c, o), &dev).map_err(err)?),
        ("actions", Tensor::from_slice(&rb.actions, (c, a), &dev).map_err(err)?),
        ("rewards", Tensor::from_slice(&rb.rewards, c, &dev).map_err(err)?),
        ("terminated", Tensor::from_slice(&rb.terminated, c, &dev).map_err(err)?),
    ];
    let meta = ReplayMeta { capacity: c, obs_dim: o, act_dim: a, len: rb.len, pos: rb.pos, rng: rb.rng.clone() };
    let meta = serde_json::to_string(&meta).map_err(|e| invalid(path, e.to_string()))?;
    let bytes =
        safetensors::serialize(tensors, Some(HashMap::from([(META_KEY.to_string(), meta)]))).map_err(|e| invalid(path, e.to_string()))?;
    write_atomic(path, &bytes)
}

/// Loads one checkpoint file.
pub fn load(path: &Path) -> Result<Loaded, CheckpointError> {
    let (tensors, meta) = read(path)?;
    expect_format_version(path, &meta, FORMAT_VERSION)?;
    let state: TrainState = serde_json::from_str(&meta).map_err(|e| invalid(path, format!("bad metadata: {e}")))?;
    let config: geonav_common::Config =
        toml::from_str(&state.config_toml).map_err(|e| invalid(path, format!("bad config in metadata: {e}")))?;
    let shape = state.shape;
    if shape.hidden != config.td3.hidden {
        return Err(invalid(path, format!("hidden sizes {:?} do not match the config's {:?}", shape.hidden, config.td3.hidden)));
    }
    let mlp = |prefix: &str, head: Head, k_shape| read_mlp(&tensors, path, prefix, head, k_shape);
    let critic_shape = Td3::critic_shape(&shape);
    let actor = mlp("actor.", Head::Tanh, shape.mlp())?;
    let actor_target = mlp("actor_target.", Head::Tanh, shape.mlp())?;
    let critic = mlp("critic.", Head::Linear, critic_shape)?;
    let critic_target = mlp("critic_target.", Head::Linear, critic_shape)?;
    let actor_opt = read_adam(&tensors, path, "adam.actor.", &actor, config.td3.actor_lr(), state.actor_adam_t)?;
    let critic_opt = read_adam(&tensors, path, "adam.critic.", &critic, config.td3.learning_rate, state.critic_adam_t)?;
    let td3 = Td3 {
        cfg: config.td3.clone(),
        shape,
        actor: PolicyNet { shape, mlp: actor },
        actor_target: PolicyNet { shape, mlp: actor_target },
        critic,
        critic_target,
        actor_opt,
        critic_opt,
        rng: state.noise_rng.clone(),
        updates: state.updates,
        profile: Profile::default(),
    };
    let replay = if state.has_replay { Some(load_replay(&replay_path(path), shape)?) } else { None };
    Ok(Loaded { path: path.to_path_buf(), td3, state, replay })
}

fn load_replay(path: &Path, shape: PolicyShape) -> Result<ReplayBuffer, CheckpointError> {
    let (tensors, meta) = read(path)?;
    let meta: ReplayMeta = serde_json::from_str(&meta).map_err(|e| invalid(path, format!("bad metadata: {e}")))?;
    let ReplayMeta { capacity, len, pos, rng, .. } = meta;
    if meta.obs_dim != shape.obs_dim || meta.act_dim != shape.act_dim || len > capacity || capacity > 100_000_000 || pos >= capacity.max(1)
    {
        return Err(invalid(path, "replay dimensions do not match the checkpoint"));
    }
    let mut rb = ReplayBuffer::new(shape.obs_dim, shape.act_dim, capacity, 0);
    for (name, dst, dims) in [
        ("obs", &mut rb.obs, vec![capacity, shape.obs_dim]),
        ("next_obs", &mut rb.next_obs, vec![capacity, shape.obs_dim]),
        ("actions", &mut rb.actions, vec![capacity, shape.act_dim]),
        ("rewards", &mut rb.rewards, vec![capacity]),
        ("terminated", &mut rb.terminated, vec![capacity]),
    ] {
        let t = tensors.get(name).ok_or_else(|| invalid(path, format!("tensor {name} is missing")))?;
        check_tensor(name, t, &dims).map_err(|e| invalid(path, e.to_string()))?;
        *dst = t.flatten_all().and_then(|t| t.to_vec1::<f32>()).map_err(|e| invalid(path, e.to_string()))?;
    }
    rb.len = len;
    rb.pos = pos;
    rb.rng = rng;
    Ok(rb)
}

/// The newest checkpoint in `dir` that loads; older ones are tried when newer ones fail.
pub fn load_latest(dir: &Path) -> Result<Loaded, CheckpointError> {
    newest_usable(dir, load).map(|(loaded, _)| loaded)
}

#[cfg(test)]
mod tests {
    use super::*;
    use geonav_common::config::Td3Config;
    use geonav_common::nn::mlp::Mlp;
    use geonav_common::nn::network_file::load_policy;
    use rand::SeedableRng;

    fn state(td3: &Td3, env_steps: u64) -> TrainState {
        TrainState {
            format_version: FORMAT_VERSION,
            env_steps,
            episodes: 7,
            first_success_episode: Some(3),
            first_policy_success_episode: None,
            updates: td3.updates,
            actor_adam_t: td3.actor_opt.t,
            critic_adam_t: td3.critic_opt.t,
            noise_rng: td3.rng.clone(),
            explore_rng: Pcg64Mcg::seed_from_u64(1),
            shape: td3.shape,
            config_toml: geonav_common::Config { td3: td3.cfg.clone(), ..Default::default() }.to_toml(),
            recent_successes: vec![false, true],
            has_replay: false,
        }
    }

    fn small() -> Td3 {
        let cfg = Td3Config { hidden: [8, 6], batch_size: 4, buffer_size: 16, ..Td3Config::default() };
        let mut td3 = Td3::new(&cfg, 3, 2, 1).unwrap();
        let mut rb = ReplayBuffer::new(3, 2, 16, 2);
        for k in 0..16 {
            let v = k as f32 / 16.0;
            rb.push(&[v, -v, 0.5], &[v, 0.1], v, &[v, v, v], k % 5 == 0);
        }
        for _ in 0..4 {
            td3.update(&rb.sample(4).unwrap()).unwrap();
        }
        td3
    }

    fn values(t: &[Tensor]) -> Vec<Vec<f32>> {
        t.iter().map(|p| p.flatten_all().unwrap().to_vec1().unwrap()).collect()
    }

    #[test]
    fn a_checkpoint_round_trips_every_network_and_counter() {
        let dir = tempfile::tempdir().unwrap();
        let td3 = small();
        let mut rb = ReplayBuffer::new(3, 2, 16, 9);
        rb.push(&[1.0, 2.0, 3.0], &[0.5, -0.5], 1.5, &[3.0, 2.0, 1.0], true);
        let path = save(dir.path(), &td3, &state(&td3, 100), Some(&rb), 3).unwrap();
        let l = load(&path).unwrap();
        assert_eq!(values(&l.td3.actor.mlp.params), values(&td3.actor.mlp.params));
        assert_eq!(values(&l.td3.critic_target.params), values(&td3.critic_target.params));
        assert_eq!(l.td3.critic_opt.v, td3.critic_opt.v);
        assert_eq!((l.td3.updates, l.td3.actor_opt.t, l.state.env_steps, l.state.episodes), (4, 2, 100, 7));
        let r = l.replay.unwrap();
        assert_eq!((r.len, r.pos, r.rewards[0], r.terminated[0]), (1, 1, 1.5, 1.0));
        let (policy, _) = load_policy(dir.path()).unwrap();
        assert_eq!(values(&policy.mlp.params), values(&td3.actor.mlp.params));
    }

    #[test]
    fn corrupt_and_hostile_checkpoints_are_refused_by_name_and_the_previous_one_is_used() {
        let dir = tempfile::tempdir().unwrap();
        let td3 = small();
        save(dir.path(), &td3, &state(&td3, 100), None, 5).unwrap();
        let newer = save(dir.path(), &td3, &state(&td3, 200), None, 5).unwrap();
        let good = fs::read(&newer).unwrap();

        // Truncated: the newest is skipped, the older one loads.
        fs::write(&newer, &good[..good.len() / 2]).unwrap();
        let err = load(&newer).err().unwrap().to_string();
        assert!(err.contains("step-000000000200"), "{err}");
        assert_eq!(load_latest(dir.path()).unwrap().state.env_steps, 100);

        // A huge declared header length.
        let mut hostile = good.clone();
        hostile[..8].copy_from_slice(&u64::MAX.to_le_bytes());
        fs::write(&newer, &hostile).unwrap();
        assert!(load(&newer).err().unwrap().to_string().contains("not a safetensors file"));

        // A NaN in a weight: named.
        let mut t = td3.actor.mlp.params[2].flatten_all().unwrap().to_vec1::<f32>().unwrap();
        t[3] = f32::NAN;
        let bad = Td3 {
            actor: PolicyNet {
                shape: td3.shape,
                mlp: Mlp {
                    params: {
                        let mut p = td3.actor.mlp.params.clone();
                        p[2] = Tensor::from_vec(t, td3.actor.mlp.params[2].dims(), &Device::Cpu).unwrap();
                        p
                    },
                    ..td3.actor.mlp.clone()
                },
            },
            ..small()
        };
        let nan = save(dir.path(), &bad, &state(&bad, 300), None, 5).unwrap();
        let err = load(&nan).err().unwrap().to_string();
        assert!(err.contains("actor.fc2.weight") && err.contains("non-finite"), "{err}");

        // A file that is not a geonav checkpoint, and one with a future format version.
        fs::write(&newer, safetensors::serialize(Vec::<(&str, Tensor)>::new(), None).unwrap()).unwrap();
        assert!(load(&newer).err().unwrap().to_string().contains("no geonav metadata"));
        let mut st = state(&td3, 200);
        st.format_version = 99;
        save(dir.path(), &td3, &st, None, 5).unwrap();
        assert!(load(&newer).err().unwrap().to_string().contains("format version 99"));

        // Newest (300, NaN) and 200 (future version) are skipped; 100 is used.
        assert_eq!(load_latest(dir.path()).unwrap().state.env_steps, 100);
        let empty = tempfile::tempdir().unwrap();
        assert!(matches!(load_latest(empty.path()), Err(CheckpointError::NoneUsable { .. })));
    }

    #[test]
    fn a_checkpoint_of_an_older_format_is_refused_by_its_version_and_never_resumed_from() {
        let dir = tempfile::tempdir().unwrap();
        let td3 = small();
        // What an older geonav might have written: other fields, a lower version; and one
        // from before versions.
        let tensors = named_mlp("actor.", &td3.actor.mlp);
        for (step, meta) in [(500, r#"{"format_version": 0, "steps": 500, "net": "64x64"}"#), (400, r#"{"env_steps": 400}"#)] {
            let bytes = safetensors::serialize(tensors.clone(), Some(HashMap::from([(META_KEY.to_string(), meta.to_string())]))).unwrap();
            fs::create_dir_all(checkpoint_dir(dir.path())).unwrap();
            fs::write(checkpoint_dir(dir.path()).join(format!("step-{step:012}.safetensors")), bytes).unwrap();
        }
        let err = load_latest(&checkpoint_dir(dir.path())).err().unwrap().to_string();
        assert!(err.contains("checkpoint format version 0, this build reads 1"), "{err}");
        assert!(err.contains("no checkpoint format version"), "{err}");
        let resumed = crate::start::start(
            &geonav_common::Config::default().teacher(None),
            td3.shape.obs_dim,
            td3.shape.act_dim,
            &checkpoint_dir(dir.path()),
            true,
        );
        let err = resumed.err().expect("no resume from an older format").to_string();
        assert!(err.contains("format version 0"), "{err}");
    }

    #[test]
    fn old_checkpoints_are_pruned() {
        let dir = tempfile::tempdir().unwrap();
        let td3 = small();
        for s in 1..=5 {
            save(dir.path(), &td3, &state(&td3, s * 10), None, 2).unwrap();
        }
        let names: Vec<String> = list(dir.path()).iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
        assert_eq!(names, vec!["step-000000000050.safetensors", "step-000000000040.safetensors"]);
    }
}
