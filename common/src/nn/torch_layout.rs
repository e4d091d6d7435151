//! Policies in PyTorch's layout, for `geonav export --format torch` and the Python package.
//!
//! The file is safetensors with the names and shapes of a PyTorch `nn.Sequential`-free module
//! of three `nn.Linear` layers, weights `[out, in]`:
//!
//! | name | shape |
//! |---|---|
//! | `fc1.weight` | `[h1, obs_dim]` |
//! | `fc1.bias` | `[h1]` |
//! | `fc2.weight` | `[h2, h1]` |
//! | `fc2.bias` | `[h2]` |
//! | `fc3.weight` | `[act_dim, h2]` |
//! | `fc3.bias` | `[act_dim]` |
//!
//! with `action = tanh(fc3(relu(fc2(relu(fc1(obs))))))`. Its metadata key `geonav` holds
//! [`TorchPolicyMeta`] as JSON: the format name, the shape, the activations, and the
//! `[observation]` and `[motion]` config sections the policy was trained with (how
//! observations are normalised and how actions scale to a turn and a step).

use std::collections::HashMap;
use std::path::Path;

use candle_core::Tensor;
use serde::{Deserialize, Serialize};

use super::mlp::PARAM_NAMES;
use super::network_file::{CheckpointError, META_KEY, invalid, read, write_atomic};
use super::policy::{PolicyNet, PolicyShape};
use crate::config::{MotionConfig, ObservationConfig};

/// The `format` of an exported policy's metadata.
pub const TORCH_FORMAT: &str = "geonav-torch-policy/1";

/// What an exported policy file says about itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorchPolicyMeta {
    /// Always [`TORCH_FORMAT`].
    pub format: String,
    pub shape: PolicyShape,
    /// The hidden layers' activation (`"relu"`).
    pub activation: String,
    /// The output's squashing (`"tanh"`).
    pub head: String,
    /// How observations are built and normalised.
    pub observation: ObservationConfig,
    /// How an action maps to a turn and a step.
    pub motion: MotionConfig,
}

impl TorchPolicyMeta {
    pub fn new(shape: PolicyShape, observation: &ObservationConfig, motion: &MotionConfig) -> Self {
        Self {
            format: TORCH_FORMAT.to_string(),
            shape,
            activation: "relu".into(),
            head: "tanh".into(),
            observation: observation.clone(),
            motion: motion.clone(),
        }
    }
}

/// The network's tensors named and shaped as PyTorch's `nn.Linear` holds them.
pub fn torch_tensors(net: &PolicyNet) -> Result<Vec<(String, Tensor)>, CheckpointError> {
    let convert = |name: &str, p: &Tensor| -> Result<Tensor, candle_core::Error> {
        if name.ends_with("bias") { p.flatten_all() } else { p.squeeze(0)?.t()?.contiguous() }
    };
    PARAM_NAMES
        .iter()
        .zip(&net.mlp.params)
        .map(|(name, p)| {
            convert(name, p)
                .map(|t| (name.to_string(), t))
                .map_err(|e| CheckpointError::Invalid { path: "(in memory)".into(), reason: e.to_string() })
        })
        .collect()
}

/// Writes `net` to `path` in PyTorch's layout with `meta`, atomically.
pub fn write_torch_policy(path: &Path, net: &PolicyNet, meta: &TorchPolicyMeta) -> Result<(), CheckpointError> {
    let json = serde_json::to_string(meta).map_err(|e| invalid(path, e.to_string()))?;
    let bytes = safetensors::serialize(torch_tensors(net)?, Some(HashMap::from([(META_KEY.to_string(), json)])))
        .map_err(|e| invalid(path, e.to_string()))?;
    write_atomic(path, &bytes)
}

/// The metadata of an exported policy, if `json` (a file's `geonav` metadata) is one's.
pub fn exported_meta(json: &str) -> Option<TorchPolicyMeta> {
    serde_json::from_str(json).ok()
}

/// Reads a file written by [`write_torch_policy`], checking every tensor (names, dtypes,
/// shapes, finiteness) against the shape its metadata gives.
pub fn read_torch_policy(path: &Path) -> Result<(PolicyNet, TorchPolicyMeta), CheckpointError> {
    let (tensors, json) = read(path)?;
    let meta: TorchPolicyMeta =
        serde_json::from_str(&json).map_err(|e| invalid(path, format!("metadata is not an exported policy's: {e}")))?;
    from_tensors(tensors, meta, path)
}

/// The network of an exported file's `tensors` under its `meta` (`path` names it in errors).
pub fn from_tensors(
    tensors: HashMap<String, Tensor>,
    meta: TorchPolicyMeta,
    path: &Path,
) -> Result<(PolicyNet, TorchPolicyMeta), CheckpointError> {
    if meta.format != TORCH_FORMAT {
        return Err(invalid(path, format!("format {:?}, this build reads {TORCH_FORMAT:?}", meta.format)));
    }
    let mut ours = HashMap::with_capacity(tensors.len());
    for (name, t) in tensors {
        let t = if name.ends_with("weight") && t.rank() == 2 {
            t.t().and_then(|t| t.contiguous()).map_err(|e| invalid(path, format!("{name}: {e}")))?
        } else {
            t
        };
        ours.insert(name, t);
    }
    let net = PolicyNet::from_named_tensors(&ours, "", meta.shape).map_err(|e| invalid(path, e.to_string()))?;
    Ok((net, meta))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use rand::SeedableRng;

    fn net() -> PolicyNet {
        let shape = PolicyShape { obs_dim: 9, act_dim: 2, hidden: [16, 8] };
        PolicyNet::init(shape, &mut rand_pcg::Pcg64Mcg::seed_from_u64(3)).unwrap()
    }

    #[test]
    fn the_written_layout_is_pytorchs_and_reads_back_to_the_same_actions() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("policy.torch.safetensors");
        let net = net();
        let c = Config::default();
        write_torch_policy(&path, &net, &TorchPolicyMeta::new(net.shape, &c.observation, &c.motion)).unwrap();
        let (tensors, _) = read(&path).unwrap();
        assert_eq!(tensors["fc1.weight"].dims(), &[16, 9]);
        assert_eq!(tensors["fc1.bias"].dims(), &[16]);
        assert_eq!(tensors["fc2.weight"].dims(), &[8, 16]);
        assert_eq!(tensors["fc3.weight"].dims(), &[2, 8]);
        // fc1.weight[j, i] is the ours [0, i, j].
        let ours = net.mlp.params[0].squeeze(0).unwrap().to_vec2::<f32>().unwrap();
        let theirs = tensors["fc1.weight"].to_vec2::<f32>().unwrap();
        assert_eq!(ours[3][5], theirs[5][3]);
        let (back, meta) = read_torch_policy(&path).unwrap();
        assert_eq!(super::super::network_file::read_policy_file(&path).unwrap().1.as_ref(), Some(&meta));
        assert_eq!(meta.shape, net.shape);
        assert_eq!(meta.observation, c.observation);
        let obs: Vec<f32> = (0..9).map(|i| i as f32 * 0.3 - 1.0).collect();
        assert_eq!(net.snapshot().unwrap().act2(&obs), back.snapshot().unwrap().act2(&obs));
    }

    #[test]
    fn a_geonav_policy_file_is_not_an_exported_one_and_says_so() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("policy.safetensors");
        super::super::network_file::save_policy_file(&path, &net()).unwrap();
        assert!(super::super::network_file::read_policy_file(&path).unwrap().1.is_none());
        let err = read_torch_policy(&path).unwrap_err().to_string();
        assert!(err.contains("not an exported policy"), "{err}");
    }
}
