//! A trained (or untrained) Q-network as a navigation policy: the greedy action, mapped to the
//! env's continuous action through the discrete action table of `[dqn]`; and its file,
//! `dqn.safetensors`: the network's six tensors in PyTorch's layout (`fc1.weight [out, in]`,
//! ...), with the action table in the metadata so that the file says what its outputs mean.
//! Written atomically; a file that is not one, or whose table or sizes do not match the
//! config, is refused by name.

use std::collections::HashMap;
use std::path::Path;

use candle_core::{Device, Tensor, Var};
use geonav_common::atomic_file::write_atomic;
use geonav_common::config::DqnConfig;
use geonav_common::env::NavEnv;
use geonav_common::observation::Observation;
use geonav_common::policy::Policy;

use crate::dqn::{Q_PARAM_NAMES, QNetwork};

/// The `format` metadata value of a DQN file.
pub const DQN_FORMAT: &str = "geonav-dqn-1";

/// Why a DQN file could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum DqnFileError {
    #[error("{path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("{path}: not a geonav DQN file: {message}")]
    Invalid { path: String, message: String },
    #[error("{path}: {message}")]
    Mismatch { path: String, message: String },
}

/// The greedy policy of a Q-network.
#[derive(Clone, Debug)]
pub struct DqnPolicy {
    pub q: QNetwork,
    /// (turn as a fraction of the yaw limit, step km) of each action.
    pub table: Vec<(f64, f64)>,
    pub label: String,
}

impl DqnPolicy {
    pub fn new(q: QNetwork, cfg: &DqnConfig, label: &str) -> Self {
        let table = (0..cfg.actions()).filter_map(|i| cfg.action(i)).collect();
        Self { q, table, label: label.to_string() }
    }
}

impl Policy for DqnPolicy {
    fn name(&self) -> String {
        self.label.clone()
    }

    fn act(&mut self, obs: &Observation, env: &NavEnv) -> [f32; 2] {
        // A forward pass on finite inputs of the right size does not fail; should it, turn
        // nothing and step the shortest length.
        let index = self.q.greedy(obs.as_slice()).unwrap_or(0);
        let (turn, step_km) = self.table[index.min(self.table.len() - 1)];
        env.action_for(turn * env.spec().max_yaw, step_km)
    }
}

/// Writes `q` and the action table of `cfg` to `path`, atomically.
pub fn save(path: &Path, q: &QNetwork, cfg: &DqnConfig) -> Result<(), DqnFileError> {
    let io = |source| DqnFileError::Io { path: path.display().to_string(), source };
    let meta = HashMap::from([
        ("format".to_string(), DQN_FORMAT.to_string()),
        ("turns".to_string(), serde_json::to_string(&cfg.turns).unwrap_or_default()),
        ("steps_km".to_string(), serde_json::to_string(&cfg.steps_km).unwrap_or_default()),
    ]);
    let tensors: Vec<(&str, Tensor)> = Q_PARAM_NAMES.iter().zip(&q.params).map(|(n, p)| (*n, p.as_tensor().clone())).collect();
    let bytes = safetensors::serialize(tensors, Some(meta))
        .map_err(|e| DqnFileError::Invalid { path: path.display().to_string(), message: e.to_string() })?;
    write_atomic(path, &[&bytes]).map_err(io)
}

/// Reads a Q-network from `path`, checking it against the config: its action table must be
/// `cfg`'s and its input `obs_dim`.
pub fn load(path: &Path, cfg: &DqnConfig, obs_dim: usize) -> Result<QNetwork, DqnFileError> {
    let name = path.display().to_string();
    let invalid = |message: String| DqnFileError::Invalid { path: name.clone(), message };
    let bytes = std::fs::read(path).map_err(|source| DqnFileError::Io { path: name.clone(), source })?;
    let (_, header) = safetensors::SafeTensors::read_metadata(&bytes).map_err(|e| invalid(e.to_string()))?;
    let meta = header.metadata().clone().unwrap_or_default();
    if meta.get("format").map(String::as_str) != Some(DQN_FORMAT) {
        return Err(invalid(format!("metadata format is {:?}, expected {DQN_FORMAT:?}", meta.get("format"))));
    }
    let list = |key: &str| -> Result<Vec<f64>, DqnFileError> {
        let text = meta.get(key).ok_or_else(|| invalid(format!("no {key} in the metadata")))?;
        serde_json::from_str(text).map_err(|e| invalid(format!("{key}: {e}")))
    };
    let (turns, steps_km) = (list("turns")?, list("steps_km")?);
    if turns != cfg.turns || steps_km != cfg.steps_km {
        return Err(DqnFileError::Mismatch {
            path: name.clone(),
            message: format!(
                "trained with dqn.turns = {turns:?} and dqn.steps_km = {steps_km:?}, the config has {:?} and {:?}",
                cfg.turns, cfg.steps_km
            ),
        });
    }
    let tensors = safetensors::SafeTensors::deserialize(&bytes).map_err(|e| invalid(e.to_string()))?;
    let mut params = Vec::with_capacity(6);
    for n in Q_PARAM_NAMES {
        let view = tensors.tensor(n).map_err(|e| invalid(format!("{n}: {e}")))?;
        let t = candle_core::safetensors::Load::load(&view, &Device::Cpu).map_err(|e| invalid(format!("{n}: {e}")))?;
        let t = t.to_dtype(candle_core::DType::F32).map_err(|e| invalid(format!("{n}: {e}")))?;
        params.push(Var::from_tensor(&t).map_err(|e| invalid(format!("{n}: {e}")))?);
    }
    let q = QNetwork::from_params(params).map_err(|e| invalid(e.to_string()))?;
    if q.obs_dim() != obs_dim || q.actions() != cfg.actions() {
        return Err(DqnFileError::Mismatch {
            path: name,
            message: format!(
                "a network of {} inputs and {} actions, the config needs {obs_dim} and {}",
                q.obs_dim(),
                q.actions(),
                cfg.actions()
            ),
        });
    }
    if q.params
        .iter()
        .any(|p| p.as_tensor().flatten_all().and_then(|t| t.to_vec1::<f32>()).map_or(true, |v| v.iter().any(|x| !x.is_finite())))
    {
        return Err(DqnFileError::Invalid { path: path.display().to_string(), message: "a parameter is not finite".into() });
    }
    Ok(q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn a_saved_network_loads_back_and_bad_files_are_refused_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let cfg = DqnConfig::default();
        let q = QNetwork::init(9, [8, 8], cfg.actions(), &mut rand_pcg::Pcg64Mcg::seed_from_u64(1)).unwrap();
        let path = dir.path().join("dqn.safetensors");
        save(&path, &q, &cfg).unwrap();
        let back = load(&path, &cfg, 9).unwrap();
        let obs = [0.1f32, -0.2, 0.3, 0.0, 1.0, 0.5, -0.5, 0.2, 0.9];
        assert_eq!(back.greedy(&obs).unwrap(), q.greedy(&obs).unwrap());

        let e = load(&path, &cfg, 10).unwrap_err().to_string();
        assert!(e.contains("9 inputs") && e.contains("dqn.safetensors"), "{e}");
        let other = DqnConfig { turns: vec![0.0], ..cfg.clone() };
        assert!(load(&path, &other, 9).unwrap_err().to_string().contains("dqn.turns"));

        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        assert!(load(&path, &cfg, 9).unwrap_err().to_string().contains("not a geonav DQN file"));
        let missing = dir.path().join("none.safetensors");
        assert!(load(&missing, &cfg, 9).unwrap_err().to_string().contains("none.safetensors"));
    }
}
