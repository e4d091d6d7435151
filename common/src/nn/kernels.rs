//! Fused element-wise CPU kernels as Candle custom ops: one pass over the raw buffers instead of
//! several allocating tensor ops. Each requires contiguous f32 operands.

use candle_core::{CpuStorage, CustomOp2, InplaceOp2, Layout, Result, Shape};

fn contiguous<'a>(s: &'a CpuStorage, l: &Layout, what: &str) -> Result<&'a [f32]> {
    let CpuStorage::F32(v) = s else { candle_core::bail!("{what}: expected f32") };
    match l.contiguous_offsets() {
        Some((a, b)) => Ok(&v[a..b]),
        None => candle_core::bail!("{what}: expected a contiguous tensor"),
    }
}

fn contiguous_mut<'a>(s: &'a mut CpuStorage, l: &Layout, what: &str) -> Result<&'a mut [f32]> {
    let CpuStorage::F32(v) = s else { candle_core::bail!("{what}: expected f32") };
    match l.contiguous_offsets() {
        Some((a, b)) => Ok(&mut v[a..b]),
        None => candle_core::bail!("{what}: expected a contiguous tensor"),
    }
}

/// `grad * f'(y)` for an activation whose derivative is a function of its output `y`: one pass,
/// one allocation.
pub struct ActivationBackward {
    name: &'static str,
    derivative: fn(f32) -> f32,
}

/// The backward pass of a ReLU, given its output: `grad * (y > 0)`.
pub const RELU_BACKWARD: ActivationBackward = ActivationBackward { name: "relu-backward", derivative: |y| if y > 0.0 { 1.0 } else { 0.0 } };

/// The backward pass of tanh, given its output: `grad * (1 - y^2)`.
pub const TANH_BACKWARD: ActivationBackward = ActivationBackward { name: "tanh-backward", derivative: |y| 1.0 - y * y };

impl CustomOp2 for ActivationBackward {
    fn name(&self) -> &'static str {
        self.name
    }

    fn cpu_fwd(&self, s1: &CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<(CpuStorage, Shape)> {
        let y = contiguous(s1, l1, self.name)?;
        let grad = contiguous(s2, l2, self.name)?;
        if y.len() != grad.len() {
            candle_core::bail!("{}: {} outputs, {} gradients", self.name, y.len(), grad.len());
        }
        let d = self.derivative;
        let out: Vec<f32> = y.iter().zip(grad).map(|(y, g)| g * d(*y)).collect();
        Ok((CpuStorage::F32(out), l1.shape().clone()))
    }
}

/// One Adam step on a parameter (in place), its moments held by the caller.
pub struct AdamStep<'a> {
    pub m: std::cell::RefCell<&'a mut [f32]>,
    pub v: std::cell::RefCell<&'a mut [f32]>,
    /// Learning rate times the bias corrections' ratio, `lr * sqrt(1 - b2^t) / (1 - b1^t)`.
    pub step_size: f32,
    pub beta1: f32,
    pub beta2: f32,
    /// `eps * sqrt(1 - b2^t)`, so that the update equals PyTorch's `m_hat / (sqrt(v_hat) + eps)`.
    pub eps_hat: f32,
}

impl InplaceOp2 for AdamStep<'_> {
    fn name(&self) -> &'static str {
        "adam-step"
    }

    fn cpu_fwd(&self, s1: &mut CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<()> {
        let p = contiguous_mut(s1, l1, "adam parameter")?;
        let g = contiguous(s2, l2, "adam gradient")?;
        let mut m = self.m.borrow_mut();
        let mut v = self.v.borrow_mut();
        if p.len() != g.len() || m.len() != p.len() || v.len() != p.len() {
            candle_core::bail!("adam: parameter {}, gradient {}, moments {}/{}", p.len(), g.len(), m.len(), v.len());
        }
        let (b1, b2) = (self.beta1, self.beta2);
        for i in 0..p.len() {
            let gi = g[i];
            let mi = b1 * m[i] + (1.0 - b1) * gi;
            let vi = b2 * v[i] + (1.0 - b2) * gi * gi;
            m[i] = mi;
            v[i] = vi;
            p[i] -= self.step_size * mi / (vi.sqrt() + self.eps_hat);
        }
        Ok(())
    }
}

/// Polyak averaging in place: `target = tau * online + (1 - tau) * target`.
pub struct Polyak {
    pub tau: f32,
}

impl InplaceOp2 for Polyak {
    fn name(&self) -> &'static str {
        "polyak"
    }

    fn cpu_fwd(&self, s1: &mut CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<()> {
        let t = contiguous_mut(s1, l1, "polyak target")?;
        let o = contiguous(s2, l2, "polyak online")?;
        if t.len() != o.len() {
            candle_core::bail!("polyak: target {} vs online {}", t.len(), o.len());
        }
        for (t, o) in t.iter_mut().zip(o) {
            *t += self.tau * (o - *t);
        }
        Ok(())
    }
}
