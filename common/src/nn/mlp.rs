//! `k` independent three-layer MLPs (in -> h1 -> h2 -> out, ReLU hidden layers, linear or tanh
//! head) evaluated as one batched network: weights `[k, in, out]`, biases `[k, 1, out]`, inputs
//! `[k, batch, in]`. TD3's twin critics are one `Mlp` with `k = 2`; the actor has `k = 1`.
//!
//! The backward pass is written out (no autograd tape): weights are stored `[in, out]` so their
//! gradients `x^T dz` come out of one matmul already contiguous, bias gradients are one
//! vectorised column sum, and the bias add with its ReLU (forward) and the ReLU/tanh derivatives
//! (backward) are single fused passes in place on fresh matmul outputs (so the forward pass is
//! not for Candle's autograd). `tests` checks it against Candle's autograd.

use candle_core::{DType, Device, Tensor};
use rand::RngExt;

use super::NnError;
use super::kernels::{Activation, BiasActivation, ColumnSum, RELU_BACKWARD, TANH_BACKWARD};

/// The output non-linearity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Head {
    Linear,
    Tanh,
}

/// Sizes of a batched MLP.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MlpShape {
    /// Independent networks evaluated together.
    pub k: usize,
    pub input: usize,
    pub hidden: [usize; 2],
    pub output: usize,
}

impl MlpShape {
    /// `(fan_in, fan_out)` of each of the three layers.
    pub fn layers(&self) -> [(usize, usize); 3] {
        [(self.input, self.hidden[0]), (self.hidden[0], self.hidden[1]), (self.hidden[1], self.output)]
    }

    /// Shapes of the six parameters, in [`PARAM_NAMES`] order.
    pub fn param_shapes(&self) -> [Vec<usize>; 6] {
        let [(a, b), (c, d), (e, f)] = self.layers();
        let k = self.k;
        [vec![k, a, b], vec![k, 1, b], vec![k, c, d], vec![k, 1, d], vec![k, e, f], vec![k, 1, f]]
    }

    /// Multiply-adds of one forward pass of all `k` networks on `batch` rows.
    pub fn forward_macs(&self, batch: usize) -> usize {
        self.k * batch * self.layers().iter().map(|(i, o)| i * o).sum::<usize>()
    }
}

/// Parameter names within a network, in storage order.
pub const PARAM_NAMES: [&str; 6] = ["fc1.weight", "fc1.bias", "fc2.weight", "fc2.bias", "fc3.weight", "fc3.bias"];

/// The parameters of a batched MLP.
#[derive(Clone, Debug)]
pub struct Mlp {
    pub shape: MlpShape,
    pub head: Head,
    /// `[w1, b1, w2, b2, w3, b3]`.
    pub params: Vec<Tensor>,
}

/// What the backward pass needs from the forward pass.
pub struct Activations {
    pub x: Tensor,
    pub h1: Tensor,
    pub h2: Tensor,
    /// The last layer's output before the head (equal to `y` for a linear head).
    pub z: Tensor,
    /// The output, `[k, batch, out]`.
    pub y: Tensor,
}

impl Mlp {
    /// PyTorch's default `nn.Linear` initialisation, `U(-1/sqrt(fan_in), 1/sqrt(fan_in))` for
    /// weights and biases, from a seeded RNG.
    pub fn init<R: rand::Rng + ?Sized>(shape: MlpShape, head: Head, rng: &mut R) -> Result<Self, NnError> {
        let mut params = Vec::with_capacity(6);
        for (l, shapes) in shape.param_shapes().chunks(2).enumerate() {
            let bound = 1.0 / (shape.layers()[l].0 as f32).sqrt();
            for s in shapes {
                let n: usize = s.iter().product();
                let v: Vec<f32> = (0..n).map(|_| rng.random_range(-bound..bound)).collect();
                params.push(Tensor::from_vec(v, s.as_slice(), &Device::Cpu)?);
            }
        }
        Ok(Self { shape, head, params })
    }

    /// A network from given parameters, checked against `shape`.
    pub fn from_params(shape: MlpShape, head: Head, params: Vec<Tensor>) -> Result<Self, NnError> {
        if params.len() != 6 {
            return Err(NnError::Parameter { name: "mlp".into(), message: format!("{} tensors, expected 6", params.len()) });
        }
        for (i, (p, want)) in params.iter().zip(shape.param_shapes()).enumerate() {
            if p.dims() != want.as_slice() || p.dtype() != DType::F32 {
                return Err(NnError::Parameter {
                    name: PARAM_NAMES[i].into(),
                    message: format!("{:?} {:?}, expected {want:?} f32", p.dtype(), p.dims()),
                });
            }
        }
        Ok(Self { shape, head, params })
    }

    /// An independent copy (new storage).
    pub fn deep_copy(&self) -> Result<Self, NnError> {
        let params = self.params.iter().map(|p| p.copy()).collect::<Result<Vec<_>, _>>()?;
        Ok(Self { shape: self.shape, head: self.head, params })
    }

    /// Network `i` alone (a view sharing storage, `k = 1`).
    pub fn select(&self, i: usize) -> Result<Self, NnError> {
        let params = self.params.iter().map(|p| p.narrow(0, i, 1)).collect::<Result<Vec<_>, _>>()?;
        Ok(Self { shape: MlpShape { k: 1, ..self.shape }, head: self.head, params })
    }

    /// Forward pass on `x: [k, batch, in]`. Each layer is one matmul and one fused pass that
    /// adds the bias and applies the activation in place on the matmul's fresh output.
    pub fn forward(&self, x: &Tensor) -> Result<Activations, NnError> {
        let p = &self.params;
        let layer = |input: &Tensor, w: &Tensor, b: &Tensor, act: Activation| -> Result<Tensor, NnError> {
            let z = input.matmul(w)?;
            z.inplace_op2(b, &BiasActivation(act))?;
            Ok(z)
        };
        let h1 = layer(x, &p[0], &p[1], Activation::Relu)?;
        let h2 = layer(&h1, &p[2], &p[3], Activation::Relu)?;
        let z = layer(&h2, &p[4], &p[5], Activation::Identity)?;
        let y = match self.head {
            Head::Linear => z.clone(),
            Head::Tanh => z.tanh()?,
        };
        Ok(Activations { x: x.clone(), h1, h2, z, y })
    }

    /// Backward pass from `dy = dL/dy`. Returns the parameter gradients (in `params` order) when
    /// `param_grads`, and `dL/dx` when `input_grad`.
    pub fn backward(
        &self,
        a: &Activations,
        dy: &Tensor,
        param_grads: bool,
        input_grad: bool,
    ) -> Result<(Vec<Tensor>, Option<Tensor>), NnError> {
        self.backward_with(a, dy, None, param_grads, input_grad)
    }

    /// As [`Mlp::backward`], plus `dz_extra = dL/dz` of a loss term on the pre-head output
    /// (e.g. a penalty that keeps a tanh head out of saturation).
    pub fn backward_with(
        &self,
        a: &Activations,
        dy: &Tensor,
        dz_extra: Option<&Tensor>,
        param_grads: bool,
        input_grad: bool,
    ) -> Result<(Vec<Tensor>, Option<Tensor>), NnError> {
        let p = &self.params;
        let mut dz3 = match self.head {
            Head::Linear => dy.contiguous()?,
            Head::Tanh => a.y.apply_op2_no_bwd(&dy.contiguous()?, &TANH_BACKWARD)?,
        };
        if let Some(extra) = dz_extra {
            dz3 = (dz3 + extra)?;
        }
        let mut grads = Vec::with_capacity(if param_grads { 6 } else { 0 });
        let layer = |input: &Tensor, dz: &Tensor, grads: &mut Vec<Tensor>| -> Result<(), NnError> {
            if param_grads {
                grads.push(input.transpose(1, 2)?.matmul(dz)?);
                grads.push(dz.apply_op1_no_bwd(&ColumnSum)?);
            }
            Ok(())
        };
        layer(&a.h2, &dz3, &mut grads)?;
        // ReLU backward in place on the fresh matmul output.
        let dz2 = dz3.matmul(&p[4].transpose(1, 2)?)?;
        dz2.inplace_op2(&a.h2, &RELU_BACKWARD)?;
        layer(&a.h1, &dz2, &mut grads)?;
        let dz1 = dz2.matmul(&p[2].transpose(1, 2)?)?;
        dz1.inplace_op2(&a.h1, &RELU_BACKWARD)?;
        layer(&a.x, &dz1, &mut grads)?;
        // Collected last layer first; return in parameter order.
        if param_grads {
            grads = vec![grads[4].clone(), grads[5].clone(), grads[2].clone(), grads[3].clone(), grads[0].clone(), grads[1].clone()];
        }
        let dx = if input_grad { Some(dz1.matmul(&p[0].transpose(1, 2)?)?) } else { None };
        Ok((grads, dx))
    }

    /// Element counts of the parameters.
    pub fn param_sizes(&self) -> Vec<usize> {
        self.params.iter().map(|p| p.elem_count()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Var;
    use rand::SeedableRng;

    /// The explicit backward pass against Candle's autograd on the same computation.
    #[test]
    fn backward_matches_autograd() {
        for head in [Head::Linear, Head::Tanh] {
            let shape = MlpShape { k: 2, input: 5, hidden: [7, 6], output: 3 };
            let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
            let mlp = Mlp::init(shape, head, &mut rng).unwrap();
            let x = Tensor::randn(0f32, 1.0, (2, 4, 5), &Device::Cpu).unwrap();
            let target = Tensor::randn(0f32, 1.0, (2, 4, 3), &Device::Cpu).unwrap();
            // Loss = sum((y - target)^2) / 2, so dL/dy = y - target.
            let acts = mlp.forward(&x).unwrap();
            let dy = (&acts.y - &target).unwrap();
            let (grads, dx) = mlp.backward(&acts, &dy, true, true).unwrap();

            let vars: Vec<Var> = mlp.params.iter().map(|p| Var::from_tensor(p).unwrap()).collect();
            let xv = Var::from_tensor(&x).unwrap();
            let relu = |t: Tensor| t.relu().unwrap();
            let h1 = relu(xv.matmul(&vars[0]).unwrap().broadcast_add(&vars[1]).unwrap());
            let h2 = relu(h1.matmul(&vars[2]).unwrap().broadcast_add(&vars[3]).unwrap());
            let mut y = h2.matmul(&vars[4]).unwrap().broadcast_add(&vars[5]).unwrap();
            if head == Head::Tanh {
                y = y.tanh().unwrap();
            }
            let loss = ((y - &target).unwrap().sqr().unwrap().sum_all().unwrap() * 0.5).unwrap();
            let store = loss.backward().unwrap();
            let close = |a: &Tensor, b: &Tensor, what: &str| {
                let d = (a - b).unwrap().abs().unwrap().max_all().unwrap().to_scalar::<f32>().unwrap();
                assert!(d < 1e-5, "{head:?} {what}: max difference {d}");
            };
            for (i, v) in vars.iter().enumerate() {
                close(&grads[i], store.get(v).unwrap(), PARAM_NAMES[i]);
            }
            close(dx.as_ref().unwrap(), store.get(&xv).unwrap(), "input");

            // With a penalty 0.3 * sum(z^2) on the pre-head output: dL/dz gains 0.6 z.
            let z = h2.matmul(&vars[4]).unwrap().broadcast_add(&vars[5]).unwrap();
            let yz = if head == Head::Tanh { z.tanh().unwrap() } else { z.clone() };
            let loss = (((yz - &target).unwrap().sqr().unwrap().sum_all().unwrap() * 0.5).unwrap()
                + (z.sqr().unwrap().sum_all().unwrap() * 0.3).unwrap())
            .unwrap();
            let store = loss.backward().unwrap();
            let extra = (&acts.z * 0.6).unwrap();
            let (grads, _) = mlp.backward_with(&acts, &dy, Some(&extra), true, false).unwrap();
            for (i, v) in vars.iter().enumerate() {
                close(&grads[i], store.get(v).unwrap(), PARAM_NAMES[i]);
            }
        }
    }
}
