//! TD3 (Fujimoto et al. 2018): twin critics, clipped target policy smoothing, delayed actor and
//! target updates. The update reads in the paper's (and cleanrl's) order in [`Td3::update`].

use std::time::Instant;

use candle_core::{Device, Tensor};
use geonav_common::config::{OutputInit, Td3Config};
use geonav_common::exploration::gaussian;
use geonav_common::nn::NnError;
use geonav_common::nn::adam::Adam;
use geonav_common::nn::kernels::Polyak;
use geonav_common::nn::mlp::{Head, Mlp, MlpShape};
use geonav_common::nn::policy::{PolicyNet, PolicyShape};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

use crate::replay::Batch;

/// The learner's networks, optimisers and counters.
pub struct Td3 {
    pub cfg: Td3Config,
    pub shape: PolicyShape,
    pub actor: PolicyNet,
    pub actor_target: PolicyNet,
    /// Twin critics `Q1, Q2` as one batched network (`k = 2`), input `[obs, action]`.
    pub critic: Mlp,
    pub critic_target: Mlp,
    pub actor_opt: Adam,
    pub critic_opt: Adam,
    /// Target policy smoothing noise.
    pub rng: Pcg64Mcg,
    /// Critic updates done.
    pub updates: u64,
    /// Where the time of the last updates went (for `geonav bench td3`).
    pub profile: Profile,
}

/// Losses of one update.
#[derive(Clone, Copy, Debug, Default)]
pub struct UpdateStats {
    pub qf1_loss: f32,
    pub qf2_loss: f32,
    /// Present on the updates that also trained the actor.
    pub actor_loss: Option<f32>,
}

/// Accumulated seconds per phase.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct Profile {
    pub target_s: f64,
    pub critic_forward_backward_s: f64,
    pub critic_adam_s: f64,
    pub actor_forward_backward_s: f64,
    pub actor_adam_s: f64,
    pub polyak_s: f64,
}

impl Td3 {
    /// Fresh networks (targets equal to the online networks), seeded.
    pub fn new(cfg: &Td3Config, obs_dim: usize, act_dim: usize, seed: u64) -> Result<Self, NnError> {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let shape = PolicyShape { obs_dim, act_dim, hidden: cfg.hidden };
        let mut actor = PolicyNet::init(shape, &mut rng)?;
        if cfg.actor_output_init == OutputInit::Zero {
            actor.zero_output_layer()?;
        }
        let critic = Mlp::init(Self::critic_shape(&shape), Head::Linear, &mut rng)?;
        let actor_opt = Adam::new(cfg.actor_lr(), &actor.mlp.param_sizes());
        let critic_opt = Adam::new(cfg.learning_rate, &critic.param_sizes());
        Ok(Self {
            cfg: cfg.clone(),
            shape,
            actor_target: PolicyNet { shape, mlp: actor.mlp.deep_copy()? },
            critic_target: critic.deep_copy()?,
            actor,
            critic,
            actor_opt,
            critic_opt,
            rng,
            updates: 0,
            profile: Profile::default(),
        })
    }

    /// The twin critics' shape for a policy shape.
    pub fn critic_shape(shape: &PolicyShape) -> MlpShape {
        MlpShape { k: 2, input: shape.obs_dim + shape.act_dim, hidden: shape.hidden, output: 1 }
    }

    /// One TD3 update on a minibatch.
    pub fn update(&mut self, b: &Batch) -> Result<UpdateStats, NnError> {
        let c = self.cfg.clone();
        let batch = b.obs.dim(0)?;
        let t0 = Instant::now();
        // Target: clipped noise on the target policy's action, min of the twin target critics,
        // bootstrap masked by termination (not by truncation).
        let noise = self.smoothing_noise(batch)?;
        let next_actions = (self.actor_target.act_batch(&b.next_obs)? + noise)?.clamp(-1f32, 1f32)?;
        let q_next = self.critic_target.forward(&twin(&b.next_obs, &next_actions)?)?.y;
        let min_q = q_next.min(0)?;
        let y = (&b.rewards + (b.terminated.affine(-c.gamma, c.gamma)? * min_q)?)?;
        let t1 = Instant::now();
        // Critics: mean squared TD error of each, summed (cleanrl's qf_loss = qf1_loss + qf2_loss).
        let acts = self.critic.forward(&twin(&b.obs, &b.actions)?)?;
        let diff = acts.y.broadcast_sub(&y.unsqueeze(0)?)?;
        let losses = diff.sqr()?.mean_keepdim(1)?.flatten_all()?.to_vec1::<f32>()?;
        let (grads, _) = self.critic.backward(&acts, &(diff * (2.0 / batch as f64))?, true, false)?;
        let t2 = Instant::now();
        self.critic_opt.step(&self.critic.params, &grads)?;
        let t3 = Instant::now();
        self.profile.target_s += (t1 - t0).as_secs_f64();
        self.profile.critic_forward_backward_s += (t2 - t1).as_secs_f64();
        self.profile.critic_adam_s += (t3 - t2).as_secs_f64();
        self.updates += 1;
        let mut stats = UpdateStats { qf1_loss: losses[0], qf2_loss: losses[1], actor_loss: None };
        // Delayed policy update: maximise Q1(s, pi(s)) (once the critics' burn-in is over), then
        // move the targets.
        if self.updates.is_multiple_of(c.policy_frequency) {
            if self.updates > c.critic_burn_in {
                stats.actor_loss = Some(self.actor_step(&b.obs)?);
            }
            let t4 = Instant::now();
            let tau = Polyak { tau: c.tau as f32 };
            for (t, o) in self.actor_target.mlp.params.iter().zip(&self.actor.mlp.params) {
                t.inplace_op2(o, &tau)?;
            }
            for (t, o) in self.critic_target.params.iter().zip(&self.critic.params) {
                t.inplace_op2(o, &tau)?;
            }
            self.profile.polyak_s += t4.elapsed().as_secs_f64();
        }
        Ok(stats)
    }

    /// The actor's step: loss `-mean Q1(s, pi(s))`, gradient through Q1 into the actor. With
    /// `td3.zero_action_alpha = alpha > 0` the loss is TD3+BC's (Fujimoto and Gu 2021) with the
    /// zero action as the behaviour, `-alpha mean Q1 / mean |Q1| + mean(pi(s)^2)`.
    fn actor_step(&mut self, obs: &Tensor) -> Result<f32, NnError> {
        let t0 = Instant::now();
        let batch = obs.dim(0)?;
        let a = self.actor.mlp.forward(&obs.unsqueeze(0)?)?;
        let q1 = self.critic.select(0)?;
        let qa = q1.forward(&Tensor::cat(&[obs, &a.y.squeeze(0)?], 1)?.unsqueeze(0)?)?;
        let n = (batch * self.shape.act_dim) as f64;
        let alpha = self.cfg.zero_action_alpha;
        // The Q term's weight: 1, or alpha over the batch's mean |Q1| (not differentiated).
        let q_weight = if alpha > 0.0 { alpha / (qa.y.abs()?.mean_all()?.to_scalar::<f32>()? as f64).max(1e-6) } else { 1.0 };
        let mut loss = (-q_weight * qa.y.mean_all()?.to_scalar::<f32>()? as f64) as f32;
        let dq = Tensor::full((-q_weight / batch as f64) as f32, (1, batch, 1), &Device::Cpu)?;
        let (_, dx) = q1.backward(&qa, &dq, false, true)?;
        let mut da = dx.expect("input gradient requested").narrow(2, self.shape.obs_dim, self.shape.act_dim)?;
        if alpha > 0.0 {
            // mean(a^2) over batch and action: dL/da = 2 a / (B * act_dim).
            loss += a.y.sqr()?.mean_all()?.to_scalar::<f32>()?;
            da = (da + (&a.y * (2.0 / n))?)?;
        }
        // Optional penalty lambda * mean(z^2) on the pre-tanh output: dL/dz = 2 lambda z / (B * act_dim).
        let l2 = self.cfg.preactivation_l2;
        let dz = if l2 > 0.0 {
            loss += (l2 * a.z.sqr()?.mean_all()?.to_scalar::<f32>()? as f64) as f32;
            Some((&a.z * (2.0 * l2 / n))?)
        } else {
            None
        };
        let (grads, _) = self.actor.mlp.backward_with(&a, &da, dz.as_ref(), true, false)?;
        let t1 = Instant::now();
        self.actor_opt.step(&self.actor.mlp.params, &grads)?;
        self.profile.actor_forward_backward_s += (t1 - t0).as_secs_f64();
        self.profile.actor_adam_s += t1.elapsed().as_secs_f64();
        Ok(loss)
    }

    /// `clip(N(0, policy_noise), -noise_clip, noise_clip)` of shape `[batch, act_dim]`.
    fn smoothing_noise(&mut self, batch: usize) -> Result<Tensor, NnError> {
        let (std, clip) = (self.cfg.policy_noise, self.cfg.noise_clip);
        let v: Vec<f32> = (0..batch * self.shape.act_dim).map(|_| (gaussian(&mut self.rng) * std).clamp(-clip, clip) as f32).collect();
        Ok(Tensor::from_vec(v, (batch, self.shape.act_dim), &Device::Cpu)?)
    }

    /// Floating-point operations of one update (2 per multiply-add), counting the matmuls: the
    /// target actor and twin target critics forward, the twin critics forward and backward
    /// (weight and hidden-input gradients), and, every `policy_frequency` updates, the actor
    /// forward and backward through Q1.
    pub fn flops_per_update(&self) -> f64 {
        let b = self.cfg.batch_size;
        let critic = Self::critic_shape(&self.shape);
        let q1 = MlpShape { k: 1, ..critic };
        let actor = self.shape.mlp();
        let fwd = |s: MlpShape| s.forward_macs(b) as f64;
        // Backward: weight gradients cost one forward; input gradients of layers 2-3 (and of
        // layer 1 when the input gradient is needed) cost about another.
        let critic_step = fwd(actor) + fwd(critic) + fwd(critic) + 2.0 * fwd(critic);
        let actor_step = fwd(actor) + fwd(q1) + fwd(q1) + 2.0 * fwd(actor);
        2.0 * (critic_step + actor_step / self.cfg.policy_frequency as f64)
    }
}

/// `[obs, action]` stacked twice: the input of the twin critics, `[2, batch, obs + act]`.
fn twin(obs: &Tensor, actions: &Tensor) -> candle_core::Result<Tensor> {
    let x = Tensor::cat(&[obs, actions], 1)?;
    Tensor::stack(&[&x, &x], 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(t: &Tensor, values: &[f32]) {
        let src = Tensor::from_slice(values, t.dims(), &Device::Cpu).unwrap();
        t.inplace_op2(&src, &Polyak { tau: 1.0 }).unwrap();
    }

    /// The hand-computed case's networks and minibatch: every critic weight and hidden bias
    /// zero, online output biases Q1 = 0.5, Q2 = 2.0, target ones Q1' = 1.0, Q2' = 3.0.
    fn hand_case(cfg: &Td3Config) -> (Td3, Batch) {
        let td3 = Td3::new(cfg, 2, 1, 0).unwrap();
        for net in [&td3.critic, &td3.critic_target] {
            for p in &net.params {
                set(p, &vec![0.0; p.elem_count()]);
            }
        }
        set(&td3.critic.params[5], &[0.5, 2.0]);
        set(&td3.critic_target.params[5], &[1.0, 3.0]);
        let dev = Device::Cpu;
        let batch = Batch {
            obs: Tensor::new(&HAND_OBS, &dev).unwrap(),
            actions: Tensor::new(&[[0.5f32], [-0.5]], &dev).unwrap(),
            rewards: Tensor::new(&[[1.0f32], [-2.0]], &dev).unwrap(),
            next_obs: Tensor::new(&[[0.1f32, 0.1], [0.0, 0.2]], &dev).unwrap(),
            terminated: Tensor::new(&[[0.0f32], [1.0]], &dev).unwrap(),
        };
        (td3, batch)
    }

    const HAND_OBS: [[f32; 2]; 2] = [[0.3, -0.1], [0.2, 0.4]];

    /// A case computed by hand. All critic weights and hidden biases are zero, so each critic
    /// outputs its last bias whatever the input: online Q1 = 0.5, Q2 = 2.0; target Q1' = 1.0,
    /// Q2' = 3.0. Rewards [1, -2], terminated [0, 1], gamma 0.9:
    /// y = r + (1 - d) * gamma * min(Q1', Q2') = [1 + 0.9 * 1, -2] = [1.9, -2.0];
    /// qf1_loss = ((0.5 - 1.9)^2 + (0.5 + 2)^2) / 2 = 4.105; qf2_loss = ((2 - 1.9)^2 + (2 + 2)^2) / 2 = 8.005.
    /// Adam's first step moves each bias by lr * sign(grad): grad(b_Q1) = mean(2 (Q1 - y)) = 1.1,
    /// grad(b_Q2) = 4.1, so b_Q1 -> 0.5 - 0.01, b_Q2 -> 2.0 - 0.01; the zero weights get zero
    /// gradients and stay; the actor's loss is -Q1 = -0.49 after the critic step and its gradient
    /// is zero (Q1 ignores the action); with tau = 0.5
    /// the target biases move halfway: 1.0 -> 0.745, 3.0 -> 2.495.
    #[test]
    fn target_losses_and_first_step_match_hand_computation() {
        let cfg = Td3Config {
            hidden: [4, 3],
            gamma: 0.9,
            learning_rate: 0.01,
            tau: 0.5,
            policy_frequency: 1,
            batch_size: 2,
            ..Td3Config::default()
        };
        let (mut td3, batch) = hand_case(&cfg);
        let actor_before: Vec<Vec<f32>> = td3.actor.mlp.params.iter().map(|p| p.flatten_all().unwrap().to_vec1().unwrap()).collect();
        let s = td3.update(&batch).unwrap();
        assert!((s.qf1_loss - 4.105).abs() < 1e-5, "qf1_loss {}", s.qf1_loss);
        assert!((s.qf2_loss - 8.005).abs() < 1e-5, "qf2_loss {}", s.qf2_loss);
        // The actor step follows the critic step: -Q1 with Q1's bias already at 0.49.
        assert!((s.actor_loss.unwrap() + 0.49).abs() < 1e-5, "actor loss {:?}", s.actor_loss);
        let b = td3.critic.params[5].flatten_all().unwrap().to_vec1::<f32>().unwrap();
        assert!((b[0] - 0.49).abs() < 1e-5 && (b[1] - 1.99).abs() < 1e-5, "{b:?}");
        let w = td3.critic.params[4].abs().unwrap().max_all().unwrap().to_scalar::<f32>().unwrap();
        assert_eq!(w, 0.0);
        let bt = td3.critic_target.params[5].flatten_all().unwrap().to_vec1::<f32>().unwrap();
        assert!((bt[0] - 0.745).abs() < 1e-5 && (bt[1] - 2.495).abs() < 1e-5, "{bt:?}");
        let actor_after: Vec<Vec<f32>> = td3.actor.mlp.params.iter().map(|p| p.flatten_all().unwrap().to_vec1().unwrap()).collect();
        assert_eq!(actor_before, actor_after);
    }

    /// The case above with `zero_action_alpha = 2.5`: Q1 ignores the action, so the actor's loss
    /// is `-2.5 * Q1 / |Q1| + mean(a^2) = -2.5 + mean(a^2)` and its only gradient pulls the
    /// actions toward zero.
    #[test]
    fn the_zero_action_term_has_the_td3_bc_loss_and_pulls_the_actor_to_zero() {
        let cfg = Td3Config {
            hidden: [4, 3],
            learning_rate: 0.01,
            policy_frequency: 1,
            batch_size: 2,
            zero_action_alpha: 2.5,
            ..Td3Config::default()
        };
        let (mut td3, batch) = hand_case(&cfg);
        let obs = HAND_OBS;
        let act = |td3: &Td3| {
            obs.map(|o| {
                let mut a = [0.0f32];
                td3.actor.snapshot().unwrap().act_into(&o, &mut a);
                a[0]
            })
        };
        let before = act(&td3);
        let s = td3.update(&batch).unwrap();
        let mean_sq = (before[0] * before[0] + before[1] * before[1]) / 2.0;
        assert!((s.actor_loss.unwrap() - (-2.5 + mean_sq)).abs() < 1e-5, "actor loss {:?}, actions {before:?}", s.actor_loss);
        let after = act(&td3);
        assert!(after[0].abs() + after[1].abs() < before[0].abs() + before[1].abs(), "{before:?} -> {after:?}");
    }

    #[test]
    fn termination_masks_the_bootstrap_and_its_absence_keeps_it() {
        // With terminated = 0 the target includes gamma * min Q'; with 1 it is the reward alone.
        let cfg = Td3Config { hidden: [4, 3], gamma: 0.5, batch_size: 1, ..Td3Config::default() };
        let run = |terminated: f32| {
            let mut td3 = Td3::new(&cfg, 1, 1, 0).unwrap();
            for net in [&td3.critic, &td3.critic_target] {
                for p in &net.params {
                    set(p, &vec![0.0; p.elem_count()]);
                }
            }
            set(&td3.critic_target.params[5], &[4.0, 6.0]);
            let dev = Device::Cpu;
            let b = Batch {
                obs: Tensor::new(&[[0.0f32]], &dev).unwrap(),
                actions: Tensor::new(&[[0.0f32]], &dev).unwrap(),
                rewards: Tensor::new(&[[1.0f32]], &dev).unwrap(),
                next_obs: Tensor::new(&[[0.0f32]], &dev).unwrap(),
                terminated: Tensor::new(&[[terminated]], &dev).unwrap(),
            };
            // Online Q = 0, so qf1_loss = y^2.
            td3.update(&b).unwrap().qf1_loss.sqrt()
        };
        assert!((run(0.0) - 3.0).abs() < 1e-6, "1 + 0.5 * min(4, 6) = 3");
        assert!((run(1.0) - 1.0).abs() < 1e-6, "terminal: y = r = 1");
    }
}
