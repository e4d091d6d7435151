//! Neural-network pieces every learning role shares, on Candle (CPU, f32): the batched MLP with
//! an explicit backward pass, the policy network and its parameter names, Adam, and the fused
//! element-wise kernels they use.
//!
//! - [`mlp`]: `k` independent 3-layer MLPs evaluated as one batched network (k = 2 for TD3's
//!   twin critics), forward and backward.
//! - [`policy`]: the actor network (obs -> tanh action) that the learner trains, the actor
//!   processes run and the distiller distils; its parameter names.
//! - [`network_file`]: networks in safetensors files: checked reading, atomic writing, policy
//!   files and the policy out of a checkpoint.
//! - [`torch_layout`]: policies in PyTorch's layout (`[out, in]` weights) with their
//!   observation and motion settings, for `geonav export` and the Python package.
//! - [`adam`]: Adam (no weight decay) applied in place over the raw buffers.
//! - [`kernels`]: fused CPU kernels as Candle custom ops (ReLU backward, Adam step, Polyak
//!   averaging).

pub mod adam;
pub mod kernels;
pub mod mlp;
pub mod network_file;
pub mod policy;
pub mod torch_layout;

/// Errors from the networks.
#[derive(Debug, thiserror::Error)]
pub enum NnError {
    #[error(transparent)]
    Candle(#[from] candle_core::Error),
    #[error("parameter {name}: {message}")]
    Parameter { name: String, message: String },
}
