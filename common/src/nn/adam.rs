//! Adam (Kingma & Ba 2015) as PyTorch defines it, without weight decay (the paper's optimiser;
//! candle-nn's `AdamW` would add a decay of 0.01 by default). The moments live in plain vectors
//! so that checkpoints can save them; each step is one fused pass per parameter.

use candle_core::Tensor;

use super::NnError;
use super::kernels::AdamStep;

/// Adam's state for a list of parameters.
#[derive(Clone, Debug)]
pub struct Adam {
    pub lr: f64,
    pub beta1: f64,
    pub beta2: f64,
    pub eps: f64,
    /// Steps taken.
    pub t: u64,
    /// First and second moments, one pair per parameter, in parameter order.
    pub m: Vec<Vec<f32>>,
    pub v: Vec<Vec<f32>>,
}

impl Adam {
    /// Fresh state for parameters of the given element counts (PyTorch defaults but `lr`).
    pub fn new(lr: f64, sizes: &[usize]) -> Self {
        Self {
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            t: 0,
            m: sizes.iter().map(|n| vec![0.0; *n]).collect(),
            v: sizes.iter().map(|n| vec![0.0; *n]).collect(),
        }
    }

    /// One step: `params[i] -= lr * m_hat / (sqrt(v_hat) + eps)` with `grads[i]`.
    pub fn step(&mut self, params: &[Tensor], grads: &[Tensor]) -> Result<(), NnError> {
        if params.len() != self.m.len() || grads.len() != self.m.len() {
            return Err(NnError::Parameter {
                name: "adam".into(),
                message: format!("{} parameters and {} gradients for {} moment slots", params.len(), grads.len(), self.m.len()),
            });
        }
        self.t += 1;
        let bc1 = 1.0 - self.beta1.powi(self.t as i32);
        let bc2_sqrt = (1.0 - self.beta2.powi(self.t as i32)).sqrt();
        for (i, (p, g)) in params.iter().zip(grads).enumerate() {
            let op = AdamStep {
                m: std::cell::RefCell::new(&mut self.m[i]),
                v: std::cell::RefCell::new(&mut self.v[i]),
                step_size: (self.lr * bc2_sqrt / bc1) as f32,
                beta1: self.beta1 as f32,
                beta2: self.beta2 as f32,
                eps_hat: (self.eps * bc2_sqrt) as f32,
            };
            p.inplace_op2(&g.contiguous()?, &op)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;

    /// Expected values from PyTorch 2.15 (torch.optim.Adam, default betas and eps):
    /// ```python
    /// p = torch.tensor([1.0, -2.0, 3.0], requires_grad=True)
    /// opt = torch.optim.Adam([p], lr=0.1)
    /// for g in ([0.5, -1.0, 2.0], [0.1, 0.3, -0.2], [-1.0, 0.0, 1.0]):
    ///     p.grad = torch.tensor(g); opt.step()
    /// print(p.detach().numpy().tolist())  # [0.8484413, -1.8241423, 2.7712495]
    /// ```
    #[test]
    fn matches_pytorch_adam() {
        let p = Tensor::new(&[1.0f32, -2.0, 3.0], &Device::Cpu).unwrap();
        let mut adam = Adam::new(0.1, &[3]);
        for g in [[0.5f32, -1.0, 2.0], [0.1, 0.3, -0.2], [-1.0, 0.0, 1.0]] {
            adam.step(std::slice::from_ref(&p), &[Tensor::new(&g, &Device::Cpu).unwrap()]).unwrap();
        }
        let got = p.to_vec1::<f32>().unwrap();
        for (a, b) in got.iter().zip([0.848_441_3f32, -1.824_142_3, 2.771_249_5]) {
            assert!((a - b).abs() < 1e-5, "{got:?}");
        }
    }
}
