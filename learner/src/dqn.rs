//! DQN (Mnih et al. 2015) as Stable-Baselines3 runs it, for the paper's §2.3 study: a Q-network
//! of candle-nn `Linear` layers (ReLU hidden layers, one output per discrete action) trained by
//! Candle's autograd, a target network copied from it every `dqn.target_update_interval` env
//! steps, the Huber loss on the taken action's value, gradients clipped to a global norm, and
//! the project's Adam (PyTorch's, no weight decay; [`geonav_common::nn::Adam`]).
//!
//! The target is plain DQN's `r + gamma (1 - terminated) max_a Q_target(s', a)` or, with
//! `dqn.double`, double DQN's `r + gamma (1 - terminated) Q_target(s', argmax_a Q(s', a))`
//! ([`td_targets`], checked against hand-computed values in the tests).

use candle_core::{D, DType, Device, Tensor, Var};
use candle_nn::{Linear, Module};
use geonav_common::config::DqnConfig;
use geonav_common::nn::NnError;
use geonav_common::nn::adam::Adam;
use rand::RngExt;

use crate::replay::Batch;

/// Parameter names of the Q-network, PyTorch's layout (`fc1.weight [out, in]`).
pub const Q_PARAM_NAMES: [&str; 6] = ["fc1.weight", "fc1.bias", "fc2.weight", "fc2.bias", "fc3.weight", "fc3.bias"];

/// A Q-network: observation in, one value per action out.
#[derive(Clone, Debug)]
pub struct QNetwork {
    /// The parameters, in [`Q_PARAM_NAMES`] order.
    pub params: Vec<Var>,
    layers: [Linear; 3],
}

impl QNetwork {
    /// PyTorch's default `nn.Linear` initialisation (weights and biases uniform in
    /// `±1/sqrt(fan_in)`), from `rng`, so a seed fixes the network.
    pub fn init<R: rand::Rng + ?Sized>(obs_dim: usize, hidden: [usize; 2], actions: usize, rng: &mut R) -> Result<Self, NnError> {
        let sizes = [(obs_dim, hidden[0]), (hidden[0], hidden[1]), (hidden[1], actions)];
        let mut params = Vec::with_capacity(6);
        for (fan_in, fan_out) in sizes {
            let bound = 1.0 / (fan_in as f32).sqrt();
            let mut uniform = |n: usize| (0..n).map(|_| rng.random_range(-bound..bound)).collect::<Vec<f32>>();
            params.push(Var::from_tensor(&Tensor::from_vec(uniform(fan_in * fan_out), (fan_out, fan_in), &Device::Cpu)?)?);
            params.push(Var::from_tensor(&Tensor::from_vec(uniform(fan_out), fan_out, &Device::Cpu)?)?);
        }
        Self::from_params(params)
    }

    /// A network from its six parameters, whose shapes must chain.
    pub fn from_params(params: Vec<Var>) -> Result<Self, NnError> {
        let shape_error = |message: String| NnError::Parameter { name: "q-network".into(), message };
        if params.len() != 6 {
            return Err(shape_error(format!("{} parameters, expected 6", params.len())));
        }
        let mut fan_in = None;
        for (i, pair) in params.chunks(2).enumerate() {
            let (w, b) = (pair[0].dims(), pair[1].dims());
            let ok = w.len() == 2 && b == [w[0]] && fan_in.is_none_or(|n| n == w[1]);
            if !ok {
                return Err(shape_error(format!("layer {}: weight {w:?} and bias {b:?} do not chain", i + 1)));
            }
            fan_in = Some(w[0]);
        }
        let layer = |i: usize| Linear::new(params[2 * i].as_tensor().clone(), Some(params[2 * i + 1].as_tensor().clone()));
        let layers = [layer(0), layer(1), layer(2)];
        Ok(Self { params, layers })
    }

    pub fn obs_dim(&self) -> usize {
        self.params[0].dims()[1]
    }

    pub fn actions(&self) -> usize {
        self.params[4].dims()[0]
    }

    /// Q-values `[B, actions]` of observations `[B, obs_dim]`.
    pub fn forward(&self, obs: &Tensor) -> candle_core::Result<Tensor> {
        let h = self.layers[0].forward(obs)?.relu()?;
        let h = self.layers[1].forward(&h)?.relu()?;
        self.layers[2].forward(&h)
    }

    /// A copy with parameters of its own.
    pub fn deep_copy(&self) -> Result<Self, NnError> {
        let params = self.params.iter().map(|p| Var::from_tensor(&p.as_tensor().copy()?)).collect::<candle_core::Result<_>>()?;
        Self::from_params(params)
    }

    /// Overwrites this network's parameters with `other`'s (the target update, tau = 1).
    pub fn copy_from(&self, other: &QNetwork) -> candle_core::Result<()> {
        for (p, o) in self.params.iter().zip(&other.params) {
            p.set(o.as_tensor())?;
        }
        Ok(())
    }

    /// The action with the highest value for one observation (ties: the lowest index).
    pub fn greedy(&self, obs: &[f32]) -> candle_core::Result<usize> {
        let q = self.forward(&Tensor::from_slice(obs, (1, obs.len()), &Device::Cpu)?)?.flatten_all()?.to_vec1::<f32>()?;
        Ok(argmax(&q))
    }
}

/// The index of the largest value (the first of equal ones; NaN never wins).
pub fn argmax(values: &[f32]) -> usize {
    let mut best = 0;
    for (i, v) in values.iter().enumerate() {
        if *v > values[best] || values[best].is_nan() {
            best = i;
        }
    }
    best
}

/// TD targets for a batch: `rewards` and `terminated` `[B]`, `next_target` and (double DQN)
/// `next_online` the Q-values of the next observations `[B * actions]`, row-major.
pub fn td_targets(rewards: &[f32], terminated: &[f32], next_target: &[f32], next_online: Option<&[f32]>, gamma: f32) -> Vec<f32> {
    let actions = next_target.len() / rewards.len().max(1);
    (0..rewards.len())
        .map(|i| {
            let row = &next_target[i * actions..(i + 1) * actions];
            let next = match next_online {
                Some(online) => row[argmax(&online[i * actions..(i + 1) * actions])],
                None => row.iter().copied().fold(f32::NEG_INFINITY, f32::max),
            };
            rewards[i] + gamma * (1.0 - terminated[i]) * next
        })
        .collect()
}

/// The mean Huber loss (PyTorch's `smooth_l1_loss`, beta 1) of `error`.
pub fn huber_loss(error: &Tensor) -> candle_core::Result<Tensor> {
    let abs = error.abs()?;
    let quadratic = abs.minimum(1.0)?;
    let linear = (&abs - &quadratic)?;
    ((quadratic.sqr()? * 0.5)? + linear)?.mean_all()
}

/// What one gradient step measured.
#[derive(Clone, Copy, Debug, Default)]
pub struct DqnUpdate {
    pub td_loss: f32,
    /// Mean Q-value of the taken actions.
    pub q_mean: f32,
    /// The gradients' global L2 norm before clipping.
    pub grad_norm: f32,
}

/// The learning agent: the network, its target, the optimiser.
pub struct Dqn {
    pub q: QNetwork,
    pub target: QNetwork,
    pub adam: Adam,
    pub gamma: f32,
    pub double: bool,
    pub max_grad_norm: f64,
}

impl Dqn {
    pub fn new<R: rand::Rng + ?Sized>(obs_dim: usize, cfg: &DqnConfig, rng: &mut R) -> Result<Self, NnError> {
        let q = QNetwork::init(obs_dim, cfg.hidden, cfg.actions(), rng)?;
        let target = q.deep_copy()?;
        let sizes: Vec<usize> = q.params.iter().map(|p| p.elem_count()).collect();
        Ok(Self {
            adam: Adam::new(cfg.learning_rate, &sizes),
            q,
            target,
            gamma: cfg.gamma as f32,
            double: cfg.double,
            max_grad_norm: cfg.max_grad_norm,
        })
    }

    /// One gradient step on `batch` (its actions are action indices stored as floats).
    pub fn update(&mut self, batch: &Batch) -> Result<DqnUpdate, NnError> {
        let rows = batch.rewards.dims()[0];
        let next_target = self.target.forward(&batch.next_obs)?.flatten_all()?.to_vec1::<f32>()?;
        let next_online = if self.double { Some(self.q.forward(&batch.next_obs)?.flatten_all()?.to_vec1::<f32>()?) } else { None };
        let rewards = batch.rewards.flatten_all()?.to_vec1::<f32>()?;
        let terminated = batch.terminated.flatten_all()?.to_vec1::<f32>()?;
        let targets = td_targets(&rewards, &terminated, &next_target, next_online.as_deref(), self.gamma);
        let targets = Tensor::from_vec(targets, (rows, 1), &Device::Cpu)?;

        let actions = batch.actions.to_dtype(DType::U32)?;
        let taken = self.q.forward(&batch.obs)?.gather(&actions, D::Minus1)?;
        let loss = huber_loss(&(&taken - &targets)?)?;
        let grads = loss.backward()?;
        let mut gradients = Vec::with_capacity(self.q.params.len());
        for (p, name) in self.q.params.iter().zip(Q_PARAM_NAMES) {
            match grads.get(p.as_tensor()) {
                Some(g) => gradients.push(g.clone()),
                None => return Err(NnError::Parameter { name: name.into(), message: "no gradient".into() }),
            }
        }
        let norm = gradients.iter().map(|g| g.sqr()?.sum_all()?.to_scalar::<f32>()).sum::<candle_core::Result<f32>>()?.sqrt();
        // PyTorch's clip_grad_norm_: scale by max_norm / (norm + 1e-6) when that is below 1.
        let scale = (self.max_grad_norm / (norm as f64 + 1e-6)).min(1.0);
        if scale < 1.0 {
            gradients = gradients.iter().map(|g| g * scale).collect::<candle_core::Result<_>>()?;
        }
        let tensors: Vec<Tensor> = self.q.params.iter().map(|p| p.as_tensor().clone()).collect();
        self.adam.step(&tensors, &gradients)?;
        Ok(DqnUpdate { td_loss: loss.to_scalar::<f32>()?, q_mean: taken.mean_all()?.to_scalar::<f32>()?, grad_norm: norm })
    }

    /// The target update: the target network becomes a copy of the network.
    pub fn sync_target(&self) -> candle_core::Result<()> {
        self.target.copy_from(&self.q)
    }
}

/// SB3's linear schedule of epsilon: from `initial` to `final` over the first `fraction` of
/// `total` steps, then `final`.
pub fn epsilon(cfg: &DqnConfig, step: u64) -> f64 {
    let span = cfg.exploration_fraction * cfg.total_timesteps as f64;
    let progress = if span > 0.0 { (step as f64 / span).min(1.0) } else { 1.0 };
    cfg.exploration_initial_eps + (cfg.exploration_final_eps - cfg.exploration_initial_eps) * progress
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn targets_match_hand_computed_values() {
        // Two transitions, three actions; the second ends by termination.
        let rewards = [1.0, -2.0];
        let terminated = [0.0, 1.0];
        let next_target = [0.5, 3.0, -1.0, 10.0, 20.0, 30.0];
        let next_online = [9.0, 0.0, 0.0, 0.0, 0.0, 5.0];
        // DQN: 1 + 0.9 * max(0.5, 3, -1) = 3.7; terminated: the reward alone.
        let plain = td_targets(&rewards, &terminated, &next_target, None, 0.9);
        assert!((plain[0] - 3.7).abs() < 1e-6 && plain[1] == -2.0, "{plain:?}");
        // Double DQN: the online network picks action 0, the target values it: 1 + 0.9 * 0.5.
        let double = td_targets(&rewards, &terminated, &next_target, Some(&next_online), 0.9);
        assert!((double[0] - 1.45).abs() < 1e-6 && double[1] == -2.0, "{double:?}");
    }

    #[test]
    fn huber_loss_is_quadratic_inside_one_and_linear_outside() {
        let e = Tensor::new(&[0.5f32, -2.0, 3.0, 0.0], &Device::Cpu).unwrap();
        // 0.125, 1.5, 2.5, 0 -> mean 1.03125 (torch.nn.functional.smooth_l1_loss gives the same).
        assert!((huber_loss(&e).unwrap().to_scalar::<f32>().unwrap() - 1.031_25).abs() < 1e-6);
    }

    #[test]
    fn argmax_takes_the_first_of_equal_values() {
        assert_eq!(argmax(&[1.0, 3.0, 3.0, -1.0]), 1);
        assert_eq!(argmax(&[f32::NAN, 0.0]), 1);
    }

    #[test]
    fn epsilon_falls_linearly_then_stays() {
        let cfg = DqnConfig { total_timesteps: 1000, exploration_fraction: 0.1, ..DqnConfig::default() };
        assert_eq!(epsilon(&cfg, 0), 1.0);
        assert!((epsilon(&cfg, 50) - 0.525).abs() < 1e-12);
        assert!((epsilon(&cfg, 100) - 0.05).abs() < 1e-12 && (epsilon(&cfg, 900) - 0.05).abs() < 1e-12);
    }

    #[test]
    fn the_update_lowers_the_loss_on_a_fixed_batch_and_the_target_follows_only_when_synced() {
        let cfg = DqnConfig { hidden: [16, 16], turns: vec![-1.0, 1.0], steps_km: vec![1.0], learning_rate: 1e-2, ..DqnConfig::default() };
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let mut dqn = Dqn::new(3, &cfg, &mut rng).unwrap();
        let dev = Device::Cpu;
        let batch = Batch {
            obs: Tensor::new(&[[1.0f32, 0.0, 0.0], [0.0, 1.0, 0.0]], &dev).unwrap(),
            actions: Tensor::new(&[[0.0f32], [1.0]], &dev).unwrap(),
            rewards: Tensor::new(&[[1.0f32], [-1.0]], &dev).unwrap(),
            next_obs: Tensor::new(&[[0.0f32, 0.0, 1.0], [0.0, 0.0, 1.0]], &dev).unwrap(),
            terminated: Tensor::new(&[[1.0f32], [1.0]], &dev).unwrap(),
        };
        let before = dqn.target.params[0].as_tensor().to_vec2::<f32>().unwrap();
        let first = dqn.update(&batch).unwrap().td_loss;
        let mut last = first;
        for _ in 0..200 {
            last = dqn.update(&batch).unwrap().td_loss;
        }
        assert!(last < first * 0.01, "loss {first} -> {last}");
        assert_eq!(dqn.target.params[0].as_tensor().to_vec2::<f32>().unwrap(), before, "the target moved without a sync");
        dqn.sync_target().unwrap();
        assert_eq!(dqn.target.params[0].as_tensor().to_vec2::<f32>().unwrap(), dqn.q.params[0].as_tensor().to_vec2::<f32>().unwrap());
        // Terminal transitions: the values approach the rewards.
        let q = dqn.q.forward(&batch.obs).unwrap().to_vec2::<f32>().unwrap();
        assert!((q[0][0] - 1.0).abs() < 0.05 && (q[1][1] + 1.0).abs() < 0.05, "{q:?}");
    }
}
