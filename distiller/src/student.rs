//! The student and its training step: the mean squared error between its actions and the
//! teachers', through the shared MLP's backward pass, with Adam (no weight decay).

use candle_core::{Device, Tensor};
use geonav_common::nn::NnError;
use geonav_common::nn::adam::Adam;
use geonav_common::nn::policy::{PolicyNet, PolicyShape};

/// The student network and its optimiser.
pub struct Student {
    pub net: PolicyNet,
    pub opt: Adam,
}

impl Student {
    pub fn new<R: rand::Rng + ?Sized>(shape: PolicyShape, lr: f64, rng: &mut R) -> Result<Self, NnError> {
        let net = PolicyNet::init(shape, rng)?;
        let opt = Adam::new(lr, &net.mlp.param_sizes());
        Ok(Self { net, opt })
    }

    /// One gradient step on `(obs, teacher actions)` rows; returns the batch's MSE.
    pub fn step(&mut self, obs: &[f32], target: &[f32]) -> Result<f32, NnError> {
        let s = self.net.shape;
        let batch = target.len() / s.act_dim;
        let x = Tensor::from_slice(obs, (1, batch, s.obs_dim), &Device::Cpu)?;
        let t = Tensor::from_slice(target, (1, batch, s.act_dim), &Device::Cpu)?;
        let a = self.net.mlp.forward(&x)?;
        let diff = (&a.y - &t)?;
        let loss = diff.sqr()?.mean_all()?.to_scalar::<f32>()?;
        let (grads, _) = self.net.mlp.backward(&a, &(diff * (2.0 / (batch * s.act_dim) as f64))?, true, false)?;
        self.opt.step(&self.net.mlp.params, &grads)?;
        Ok(loss)
    }

    /// The MSE on rows, without training.
    pub fn loss(&self, obs: &[f32], target: &[f32]) -> Result<f32, NnError> {
        let s = self.net.shape;
        let batch = target.len() / s.act_dim;
        let x = Tensor::from_slice(obs, (batch, s.obs_dim), &Device::Cpu)?;
        let t = Tensor::from_slice(target, (batch, s.act_dim), &Device::Cpu)?;
        Ok((self.net.act_batch(&x)? - t)?.sqr()?.mean_all()?.to_scalar::<f32>()?)
    }
}
