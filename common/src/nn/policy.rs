//! The policy network: observation -> action in [-1, 1]^act_dim through a 400-300 ReLU MLP with a
//! tanh head (the paper's actor). The learner trains it, actor processes run it, the distiller
//! distils into it; all three agree on these parameter names and layouts, which are also what
//! policy files and checkpoints hold (a batch of one network, `k = 1`, as [`super::mlp`]
//! stores it):
//!
//! | name | shape |
//! |---|---|
//! | `fc1.weight` | `[1, obs_dim, h1]` |
//! | `fc1.bias` | `[1, 1, h1]` |
//! | `fc2.weight` | `[1, h1, h2]` |
//! | `fc2.bias` | `[1, 1, h2]` |
//! | `fc3.weight` | `[1, h2, act_dim]` |
//! | `fc3.bias` | `[1, 1, act_dim]` |
//!
//! (weights are `[in, out]`, the transpose of PyTorch's `[out, in]`; `geonav export --format torch`
//! writes PyTorch's layout, [`super::torch_layout`]), optionally under a prefix such as `actor.`. [`PolicySnapshot`] runs one observation at a time in plain Rust, without
//! Candle's per-op overhead or allocation, for actors and evaluation.

use std::collections::HashMap;

use candle_core::{DType, Tensor};

use super::NnError;
use super::mlp::{Head, Mlp, MlpShape, PARAM_NAMES};
use crate::env::NavEnv;
use crate::observation::Observation;
use crate::policy::Policy;

/// Sizes of a policy network.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct PolicyShape {
    pub obs_dim: usize,
    pub act_dim: usize,
    pub hidden: [usize; 2],
}

impl PolicyShape {
    pub fn mlp(&self) -> MlpShape {
        MlpShape { k: 1, input: self.obs_dim, hidden: self.hidden, output: self.act_dim }
    }

    /// How many parameters the network has (the length of its flat weights).
    pub fn param_count(&self) -> usize {
        self.mlp().param_shapes().iter().map(|s| s.iter().product::<usize>()).sum()
    }
}

/// The policy network on Candle.
#[derive(Clone, Debug)]
pub struct PolicyNet {
    pub shape: PolicyShape,
    pub mlp: Mlp,
}

impl PolicyNet {
    /// A freshly initialised network.
    pub fn init<R: rand::Rng + ?Sized>(shape: PolicyShape, rng: &mut R) -> Result<Self, NnError> {
        Ok(Self { shape, mlp: Mlp::init(shape.mlp(), Head::Tanh, rng)? })
    }

    /// Sets the output layer's weights and bias to zero, so that the network outputs the zero
    /// action for every observation (`td3.actor_output_init = "zero"`).
    pub fn zero_output_layer(&mut self) -> Result<(), NnError> {
        for p in &mut self.mlp.params[4..] {
            *p = p.zeros_like()?;
        }
        Ok(())
    }

    /// Actions for a batch of observations `[batch, obs_dim]` -> `[batch, act_dim]`.
    pub fn act_batch(&self, obs: &Tensor) -> Result<Tensor, NnError> {
        Ok(self.mlp.forward(&obs.unsqueeze(0)?)?.y.squeeze(0)?)
    }

    /// The parameters under `prefix` (e.g. `"actor."`), in the documented layout.
    pub fn named_tensors(&self, prefix: &str) -> Result<Vec<(String, Tensor)>, NnError> {
        PARAM_NAMES
            .iter()
            .zip(&self.mlp.params)
            .map(|(n, p)| {
                let t = if n.ends_with("bias") { p.flatten_all()? } else { p.squeeze(0)? };
                Ok((format!("{prefix}{n}"), t))
            })
            .collect()
    }

    /// A network from tensors named as documented under `prefix`, checking names, dtypes,
    /// shapes and finiteness; the error names the offending tensor.
    pub fn from_named_tensors(tensors: &HashMap<String, Tensor>, prefix: &str, shape: PolicyShape) -> Result<Self, NnError> {
        let mut params = Vec::with_capacity(6);
        for (name, want) in PARAM_NAMES.iter().zip(shape.mlp().param_shapes()) {
            let full = format!("{prefix}{name}");
            let t = tensors.get(&full).ok_or_else(|| NnError::Parameter { name: full.clone(), message: "missing".into() })?;
            let flat: Vec<usize> = if name.ends_with("bias") { vec![want[2]] } else { want[1..].to_vec() };
            check_tensor(&full, t, &flat)?;
            params.push(t.reshape(want.as_slice())?.copy()?);
        }
        Ok(Self { shape, mlp: Mlp::from_params(shape.mlp(), Head::Tanh, params)? })
    }

    /// A plain-Rust copy of the weights for fast single-observation inference.
    pub fn snapshot(&self) -> Result<PolicySnapshot, NnError> {
        let mut w = Vec::with_capacity(6);
        for p in &self.mlp.params {
            w.push(p.flatten_all()?.to_vec1::<f32>()?);
        }
        let [h1, h2] = self.shape.hidden;
        Ok(PolicySnapshot { shape: self.shape, w, a1: vec![0.0; h1], a2: vec![0.0; h2] })
    }
}

/// Checks dtype, shape and finiteness of a loaded tensor.
pub fn check_tensor(name: &str, t: &Tensor, shape: &[usize]) -> Result<(), NnError> {
    let bad = |message: String| Err(NnError::Parameter { name: name.to_string(), message });
    if t.dtype() != DType::F32 {
        return bad(format!("dtype {:?}, expected f32", t.dtype()));
    }
    if t.dims() != shape {
        return bad(format!("shape {:?}, expected {shape:?}", t.dims()));
    }
    let values = t.flatten_all()?.to_vec1::<f32>()?;
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return bad(format!("non-finite value {} at element {i}", values[i]));
    }
    Ok(())
}

/// The policy's weights as plain vectors: `act` costs no allocation and no Candle dispatch.
#[derive(Clone, Debug)]
pub struct PolicySnapshot {
    pub shape: PolicyShape,
    /// `[w1, b1, w2, b2, w3, b3]`, weights row-major `[in, out]`.
    w: Vec<Vec<f32>>,
    /// Hidden activations, reused between calls.
    a1: Vec<f32>,
    a2: Vec<f32>,
}

impl PolicySnapshot {
    /// Every parameter, flattened in the order of `mlp().param_shapes()` (the wire form of a
    /// policy: `wire::message::PolicyWeights::params`).
    pub fn to_flat(&self) -> Vec<f32> {
        self.w.concat()
    }

    /// A snapshot from flat parameters (as [`PolicySnapshot::to_flat`] writes them); `None`
    /// when the count does not match the shape.
    pub fn from_flat(shape: PolicyShape, params: &[f32]) -> Option<Self> {
        let sizes: Vec<usize> = shape.mlp().param_shapes().iter().map(|s| s.iter().product()).collect();
        if sizes.iter().sum::<usize>() != params.len() {
            return None;
        }
        let mut w = Vec::with_capacity(sizes.len());
        let mut at = 0;
        for n in sizes {
            w.push(params[at..at + n].to_vec());
            at += n;
        }
        let [h1, h2] = shape.hidden;
        Some(Self { shape, w, a1: vec![0.0; h1], a2: vec![0.0; h2] })
    }

    /// The deterministic action for one observation, written to `action`.
    pub fn act_into(&mut self, obs: &[f32], action: &mut [f32]) {
        let [h1, h2] = self.shape.hidden;
        self.a1.copy_from_slice(&self.w[1]);
        dense_relu(obs, &self.w[0], &mut self.a1, h1);
        self.a2.copy_from_slice(&self.w[3]);
        dense_relu(&self.a1, &self.w[2], &mut self.a2, h2);
        action.copy_from_slice(&self.w[5]);
        for (i, x) in self.a2.iter().enumerate() {
            let row = &self.w[4][i * self.shape.act_dim..(i + 1) * self.shape.act_dim];
            for (o, w) in action.iter_mut().zip(row) {
                *o += x * w;
            }
        }
        for o in action.iter_mut() {
            *o = o.tanh();
        }
    }

    /// The action of a 2-D policy (the navigation task).
    pub fn act2(&mut self, obs: &[f32]) -> [f32; 2] {
        let mut a = [0.0f32; 2];
        self.act_into(obs, &mut a);
        a
    }
}

/// `out = relu(out + x W)` with `out` preloaded with the bias and `W` row-major `[in, n]`.
fn dense_relu(x: &[f32], w: &[f32], out: &mut [f32], n: usize) {
    for (i, xi) in x.iter().enumerate() {
        if *xi == 0.0 {
            continue;
        }
        for (o, wij) in out.iter_mut().zip(&w[i * n..(i + 1) * n]) {
            *o += xi * wij;
        }
    }
    for o in out.iter_mut() {
        *o = o.max(0.0);
    }
}

/// A trained network as a [`Policy`] (deterministic: no exploration noise).
#[derive(Clone, Debug)]
pub struct NetworkPolicy {
    pub name: String,
    pub snapshot: PolicySnapshot,
}

impl Policy for NetworkPolicy {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn act(&mut self, obs: &Observation, _env: &NavEnv) -> [f32; 2] {
        self.snapshot.act2(obs.as_slice())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;
    use rand::SeedableRng;

    #[test]
    fn snapshot_matches_the_network_and_names_round_trip() {
        let shape = PolicyShape { obs_dim: 8, act_dim: 2, hidden: [40, 30] };
        let net = PolicyNet::init(shape, &mut rand_pcg::Pcg64Mcg::seed_from_u64(3)).unwrap();
        let obs: Vec<f32> = (0..8).map(|i| (i as f32 * 0.37).sin()).collect();
        let batch = Tensor::from_slice(&obs, (1, 8), &Device::Cpu).unwrap();
        let want = net.act_batch(&batch).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let got = net.snapshot().unwrap().act2(&obs);
        assert!((want[0] - got[0]).abs() < 1e-5 && (want[1] - got[1]).abs() < 1e-5, "{want:?} vs {got:?}");

        let named: HashMap<String, Tensor> = net.named_tensors("actor.").unwrap().into_iter().collect();
        let back = PolicyNet::from_named_tensors(&named, "actor.", shape).unwrap();
        assert_eq!(back.snapshot().unwrap().act2(&obs), got);

        let flat = net.snapshot().unwrap().to_flat();
        assert_eq!(PolicySnapshot::from_flat(shape, &flat).unwrap().act2(&obs), got, "the wire form acts the same");
        assert!(PolicySnapshot::from_flat(shape, &flat[1..]).is_none());
    }

    #[test]
    fn a_zeroed_output_layer_gives_the_zero_action_and_keeps_the_hidden_layers() {
        let shape = PolicyShape { obs_dim: 8, act_dim: 2, hidden: [40, 30] };
        let mut net = PolicyNet::init(shape, &mut rand_pcg::Pcg64Mcg::seed_from_u64(3)).unwrap();
        let fc1 = net.mlp.params[0].flatten_all().unwrap().to_vec1::<f32>().unwrap();
        net.zero_output_layer().unwrap();
        assert_eq!(net.mlp.params[0].flatten_all().unwrap().to_vec1::<f32>().unwrap(), fc1);
        for i in 0..5 {
            let obs: Vec<f32> = (0..8).map(|j| ((i * 8 + j) as f32 * 0.71).sin() * 3.0).collect();
            assert_eq!(net.snapshot().unwrap().act2(&obs), [0.0, 0.0]);
        }
    }

    #[test]
    fn bad_tensors_are_named() {
        let shape = PolicyShape { obs_dim: 8, act_dim: 2, hidden: [40, 30] };
        let net = PolicyNet::init(shape, &mut rand_pcg::Pcg64Mcg::seed_from_u64(3)).unwrap();
        let mut named: HashMap<String, Tensor> = net.named_tensors("").unwrap().into_iter().collect();
        named.insert("fc2.bias".into(), Tensor::new(&[f32::NAN; 30], &Device::Cpu).unwrap());
        let err = PolicyNet::from_named_tensors(&named, "", shape).unwrap_err().to_string();
        assert!(err.contains("fc2.bias") && err.contains("non-finite"), "{err}");
        named.insert("fc2.bias".into(), Tensor::zeros(31, DType::F32, &Device::Cpu).unwrap());
        let err = PolicyNet::from_named_tensors(&named, "", shape).unwrap_err().to_string();
        assert!(err.contains("fc2.bias") && err.contains("shape"), "{err}");
        named.remove("fc1.weight");
        let err = PolicyNet::from_named_tensors(&named, "", shape).unwrap_err().to_string();
        assert!(err.contains("fc1.weight") && err.contains("missing"), "{err}");
    }
}
