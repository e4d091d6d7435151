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

/// `grad * (activation > 0)`: the backward pass of a ReLU, given its output.
pub struct ReluBackward;

impl CustomOp2 for ReluBackward {
    fn name(&self) -> &'static str {
        "relu-backward"
    }

    fn cpu_fwd(&self, s1: &CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<(CpuStorage, Shape)> {
        let act = contiguous(s1, l1, "relu-backward activation")?;
        let grad = contiguous(s2, l2, "relu-backward gradient")?;
        if act.len() != grad.len() {
            candle_core::bail!("relu-backward: {} activations, {} gradients", act.len(), grad.len());
        }
        let out: Vec<f32> = act.iter().zip(grad).map(|(a, g)| if *a > 0.0 { *g } else { 0.0 }).collect();
        Ok((CpuStorage::F32(out), l1.shape().clone()))
    }
}

/// `grad * (1 - y^2)`: the backward pass of tanh, given its output `y`.
pub struct TanhBackward;

impl CustomOp2 for TanhBackward {
    fn name(&self) -> &'static str {
        "tanh-backward"
    }

    fn cpu_fwd(&self, s1: &CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<(CpuStorage, Shape)> {
        let y = contiguous(s1, l1, "tanh-backward output")?;
        let grad = contiguous(s2, l2, "tanh-backward gradient")?;
        if y.len() != grad.len() {
            candle_core::bail!("tanh-backward: {} outputs, {} gradients", y.len(), grad.len());
        }
        let out: Vec<f32> = y.iter().zip(grad).map(|(y, g)| g * (1.0 - y * y)).collect();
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
