//! Networks in safetensors files, shared by every role that saves or loads one: the named
//! tensors of an MLP and of Adam's moments, reading that checks every tensor's name, dtype,
//! shape and finiteness and says what is wrong, atomic writing, bare policy files (a distilled
//! student), and the policy out of a learner's checkpoint, checkpoint directory or run
//! directory. The learner's whole checkpoint (critics, targets, counters, replay) is
//! `geonav_learner::checkpoint`, written with these pieces.

use std::collections::HashMap;
use std::fs;
use std::path::{Path, PathBuf};

use candle_core::{Device, Tensor};
use serde::{Deserialize, Serialize};

use super::NnError;
use super::adam::Adam;
use super::mlp::{Head, Mlp, MlpShape, PARAM_NAMES};
use super::policy::{PolicyNet, PolicyShape, check_tensor};
use super::torch_layout::{self, TorchPolicyMeta};
use crate::atomic_file;

/// Bumped when the layout changes; older files are refused by name.
pub const FORMAT_VERSION: u32 = 1;

/// The safetensors metadata key under which geonav keeps a file's JSON metadata.
pub const META_KEY: &str = "geonav";

/// Errors from saving or loading checkpoints.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("checkpoint {path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("checkpoint {path} is unusable: {reason}")]
    Invalid { path: PathBuf, reason: String },
    #[error("no usable checkpoint in {dir}{details}")]
    NoneUsable { dir: PathBuf, details: String },
}

/// Refuses a checkpoint whose metadata is not of format `current` before anything else is
/// read from it, so that a file of an older (or newer) geonav is refused by its version, never
/// by the first field it happens to lack, and never misread. There is no migration: a run is
/// finished with the build that started it, or started again.
pub fn expect_format_version(path: &Path, meta: &str, current: u32) -> Result<(), CheckpointError> {
    #[derive(Deserialize)]
    struct Versioned {
        format_version: Option<u32>,
    }
    let versioned: Versioned = serde_json::from_str(meta).map_err(|e| invalid(path, format!("bad metadata: {e}")))?;
    match versioned.format_version {
        Some(v) if v == current => Ok(()),
        Some(v) => Err(invalid(
            path,
            format!(
                "checkpoint format version {v}, this build reads {current}: finish the run with the geonav that wrote it, or start it again"
            ),
        )),
        None => Err(invalid(path, format!("no checkpoint format version (this build reads {current})"))),
    }
}

/// Maps an I/O error on `path` into a [`CheckpointError`] naming it.
pub fn io(path: &Path) -> impl FnOnce(std::io::Error) -> CheckpointError + '_ {
    move |source| CheckpointError::Io { path: path.to_path_buf(), source }
}

pub fn invalid(path: &Path, reason: impl Into<String>) -> CheckpointError {
    CheckpointError::Invalid { path: path.to_path_buf(), reason: reason.into() }
}

/// The checkpoint directory of a run directory.
pub fn checkpoint_dir(run_dir: &Path) -> PathBuf {
    run_dir.join("checkpoints")
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CheckpointError> {
    atomic_file::write_atomic(path, &[bytes]).map_err(io(path))
}

pub fn named_mlp(prefix: &str, mlp: &Mlp) -> Vec<(String, Tensor)> {
    PARAM_NAMES.iter().zip(&mlp.params).map(|(n, p)| (format!("{prefix}{n}"), p.clone())).collect()
}

pub fn named_adam(prefix: &str, adam: &Adam, mlp: &Mlp) -> Result<Vec<(String, Tensor)>, NnError> {
    let mut out = Vec::new();
    for (i, (n, p)) in PARAM_NAMES.iter().zip(&mlp.params).enumerate() {
        out.push((format!("{prefix}m.{n}"), Tensor::from_slice(&adam.m[i], p.dims(), &Device::Cpu)?));
        out.push((format!("{prefix}v.{n}"), Tensor::from_slice(&adam.v[i], p.dims(), &Device::Cpu)?));
    }
    Ok(out)
}

/// Checkpoint files in `dir`, newest first.
pub fn list(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = fs::read_dir(dir).map(|rd| rd.filter_map(|e| e.ok().map(|e| e.path())).collect()).unwrap_or_default();
    files.retain(|p| {
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        name.starts_with("step-") && name.ends_with(".safetensors") && !name.ends_with(".replay.safetensors")
    });
    files.sort();
    files.reverse();
    files
}

/// The replay file beside a checkpoint.
pub fn replay_path(checkpoint: &Path) -> PathBuf {
    checkpoint.with_extension("replay.safetensors")
}

/// Removes all but the `keep` newest checkpoints up to `newest` (the one just written). Files
/// named after a later step are not counted and left alone: a stray or hostile
/// `step-999999999999` must not make a run delete its own checkpoints.
/// Also removes the temporary files of checkpoint writes that never finished because their
/// writer was killed.
pub fn prune(dir: &Path, keep: usize, newest: &Path) {
    let ours = list(dir).into_iter().filter(|p| p.file_name() <= newest.file_name());
    for old in ours.skip(keep) {
        let _ = fs::remove_file(replay_path(&old));
        let _ = fs::remove_file(&old);
    }
    remove_abandoned_writes(dir);
}

/// Removes `step-<n>.tmp.<pid>` and `step-<n>.replay.tmp.<pid>` files whose writer is no longer
/// running: what a process killed in the middle of a checkpoint leaves (a checkpoint and its
/// replay can be tens of MB, and a run killed again and again would pile them up). A file of a
/// live process (`/proc/<pid>`) is left alone, so that a write still under way is never cut.
fn remove_abandoned_writes(dir: &Path) {
    let Ok(entries) = fs::read_dir(dir) else { return };
    for path in entries.filter_map(|e| e.ok().map(|e| e.path())) {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let writer = if name.starts_with("step-") { atomic_file::writer_pid(name) } else { None };
        if let Some(pid) = writer
            && !Path::new("/proc").join(pid.to_string()).exists()
        {
            let _ = fs::remove_file(&path);
        }
    }
}

/// Reads a file's tensors and `geonav` metadata, refusing anything malformed.
pub fn read(path: &Path) -> Result<(HashMap<String, Tensor>, String), CheckpointError> {
    let bytes = fs::read(path).map_err(io(path))?;
    let (_, metadata) =
        safetensors::SafeTensors::read_metadata(&bytes).map_err(|e| invalid(path, format!("not a safetensors file: {e}")))?;
    let meta = metadata
        .metadata()
        .as_ref()
        .and_then(|m| m.get(META_KEY))
        .cloned()
        .ok_or_else(|| invalid(path, "no geonav metadata (not a geonav checkpoint)"))?;
    let tensors =
        candle_core::safetensors::load_buffer(&bytes, &Device::Cpu).map_err(|e| invalid(path, format!("bad tensor data: {e}")))?;
    Ok((tensors, meta))
}

/// Adam's moments for `net` stored under `prefix` (`<prefix>m.<name>`, `<prefix>v.<name>`),
/// every tensor checked.
pub fn read_adam(
    tensors: &HashMap<String, Tensor>,
    path: &Path,
    prefix: &str,
    net: &Mlp,
    lr: f64,
    t: u64,
) -> Result<Adam, CheckpointError> {
    let mut opt = Adam::new(lr, &net.param_sizes());
    opt.t = t;
    for (i, (n, p)) in PARAM_NAMES.iter().zip(&net.params).enumerate() {
        for (which, slot) in [("m", &mut opt.m[i]), ("v", &mut opt.v[i])] {
            let name = format!("{prefix}{which}.{n}");
            let t = tensors.get(&name).ok_or_else(|| invalid(path, format!("tensor {name} is missing")))?;
            check_tensor(&name, t, p.dims()).map_err(|e| invalid(path, e.to_string()))?;
            *slot = t.flatten_all().and_then(|t| t.to_vec1::<f32>()).map_err(|e| invalid(path, e.to_string()))?;
        }
    }
    Ok(opt)
}

/// The network stored under `prefix`, every tensor checked.
pub fn read_mlp(tensors: &HashMap<String, Tensor>, path: &Path, prefix: &str, head: Head, shape: MlpShape) -> Result<Mlp, CheckpointError> {
    let mut params = Vec::new();
    for (n, want) in PARAM_NAMES.iter().zip(shape.param_shapes()) {
        let name = format!("{prefix}{n}");
        let t = tensors.get(&name).ok_or_else(|| invalid(path, format!("tensor {name} is missing")))?;
        check_tensor(&name, t, &want).map_err(|e| invalid(path, e.to_string()))?;
        params.push(t.clone());
    }
    Mlp::from_params(shape, head, params).map_err(|e| invalid(path, e.to_string()))
}

/// The file name of a bare policy (a distilled student) in its directory.
pub const POLICY_FILE: &str = "policy.safetensors";

/// What a policy file's metadata must hold (a TD3 checkpoint's holds more).
#[derive(Serialize, Deserialize)]
struct PolicyMeta {
    shape: PolicyShape,
    /// A checkpoint's layout version (a bare policy file has none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    format_version: Option<u32>,
}

/// Saves a bare policy (its `actor.` tensors and shape) atomically: what `geonav eval` and the
/// report read for a distilled student.
pub fn save_policy_file(path: &Path, net: &PolicyNet) -> Result<(), CheckpointError> {
    let meta = serde_json::to_string(&PolicyMeta { shape: net.shape, format_version: None }).map_err(|e| invalid(path, e.to_string()))?;
    let bytes = safetensors::serialize(named_mlp("actor.", &net.mlp), Some(HashMap::from([(META_KEY.to_string(), meta)])))
        .map_err(|e| invalid(path, e.to_string()))?;
    if let Some(dir) = path.parent() {
        fs::create_dir_all(dir).map_err(io(dir))?;
    }
    write_atomic(path, &bytes)
}

/// Loads only the policy (the actor) of a checkpoint file, of a policy file (geonav's or an
/// exported one in PyTorch's layout, [`super::torch_layout`]), or of a directory:
/// the newest checkpoint of a run directory or checkpoint directory whose actor reads (older
/// ones are tried when newer ones fail, with a warning saying why), or the
/// `policy.safetensors` of a distillation's directory. For evaluation and actor processes.
pub fn load_policy(path: &Path) -> Result<(PolicyNet, PathBuf), CheckpointError> {
    if !path.is_dir() {
        if !path.exists() {
            return Err(invalid(path, "no such file or directory"));
        }
        return read_policy(path).map(|net| (net, path.to_path_buf()));
    }
    if path.join(POLICY_FILE).is_file() {
        let file = path.join(POLICY_FILE);
        return read_policy(&file).map(|net| (net, file));
    }
    let dir = if checkpoint_dir(path).is_dir() { checkpoint_dir(path) } else { path.to_path_buf() };
    newest_usable(&dir, read_policy)
}

/// The newest checkpoint in `dir` that `load` accepts, with its path; older ones are tried when
/// newer ones fail (each failure logged, and named in the warning when an older one is used
/// or in the error when none is).
pub fn newest_usable<T>(dir: &Path, load: impl Fn(&Path) -> Result<T, CheckpointError>) -> Result<(T, PathBuf), CheckpointError> {
    let mut reasons = Vec::new();
    for file in list(dir) {
        match load(&file) {
            Ok(loaded) => {
                if !reasons.is_empty() {
                    tracing::warn!(path = %file.display(), skipped = %reasons.join("; "), "using an older checkpoint");
                }
                return Ok((loaded, file));
            }
            Err(e) => {
                tracing::warn!("{e}");
                reasons.push(e.to_string());
            }
        }
    }
    let details = if reasons.is_empty() { String::new() } else { format!(": {}", reasons.join("; ")) };
    Err(CheckpointError::NoneUsable { dir: dir.to_path_buf(), details })
}

/// The `actor.` network of one policy or checkpoint file, every tensor checked.
fn read_policy(file: &Path) -> Result<PolicyNet, CheckpointError> {
    read_policy_file(file).map(|(net, _)| net)
}

/// A policy file's network, read once: geonav's own layout (a bare policy file or a
/// checkpoint's actor), or an exported one in PyTorch's layout, whose metadata comes with it.
pub fn read_policy_file(file: &Path) -> Result<(PolicyNet, Option<TorchPolicyMeta>), CheckpointError> {
    let (tensors, meta) = read(file)?;
    if let Some(exported) = torch_layout::exported_meta(&meta) {
        return torch_layout::from_tensors(tensors, exported, file).map(|(net, meta)| (net, Some(meta)));
    }
    let meta: PolicyMeta = serde_json::from_str(&meta).map_err(|e| invalid(file, format!("bad metadata: {e}")))?;
    if let Some(version) = meta.format_version.filter(|&v| v != FORMAT_VERSION) {
        return Err(invalid(file, format!("format version {version}, this build reads {FORMAT_VERSION}")));
    }
    let mlp = read_mlp(&tensors, file, "actor.", Head::Tanh, meta.shape.mlp())?;
    Ok((PolicyNet { shape: meta.shape, mlp }, None))
}

#[cfg(test)]
mod tests {
    use super::remove_abandoned_writes;

    #[test]
    fn only_the_temporary_files_of_dead_writers_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        // 4294967295 is above any Linux pid_max: a writer that is surely gone.
        let dead = ["step-000000000002.tmp.4294967295", "step-000000000002.replay.tmp.4294967295"];
        let alive = format!("step-000000000003.tmp.{}", std::process::id());
        let others = ["step-000000000001.safetensors", "step-000000000001.replay.safetensors", "notes.tmp.4294967295", "step-4.tmp."];
        for name in dead.iter().copied().chain(others).chain([alive.as_str()]) {
            std::fs::write(dir.path().join(name), b"x").unwrap();
        }
        remove_abandoned_writes(dir.path());
        for name in dead {
            assert!(!dir.path().join(name).exists(), "{name} was left");
        }
        for name in others.iter().copied().chain([alive.as_str()]) {
            assert!(dir.path().join(name).exists(), "{name} was removed");
        }
    }
}
