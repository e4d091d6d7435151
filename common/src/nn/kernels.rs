//! Fused element-wise CPU kernels as Candle custom ops: one pass over the raw buffers instead of
//! several allocating tensor ops. Each requires contiguous f32 operands. The loops are compiled
//! for several instruction sets (AVX-512, AVX2 + FMA, NEON, the baseline) and the best one the
//! CPU has is picked at run time (the `multiversion` crate): the workspace itself is built for
//! the baseline x86-64, whose 4-wide SSE loops left Adam at about 10% of an update.

use candle_core::{CpuStorage, CustomOp1, CustomOp2, InplaceOp2, Layout, Result, Shape};
use multiversion::multiversion;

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

/// `[k, rows, cols]` of a rank-3 layout.
fn dims3(l: &Layout, what: &str) -> Result<(usize, usize, usize)> {
    match l.dims() {
        [k, r, c] => Ok((*k, *r, *c)),
        d => candle_core::bail!("{what}: expected [k, rows, cols], got {d:?}"),
    }
}

/// The non-linearities the fused kernels know.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Activation {
    Identity,
    Relu,
    Tanh,
}

/// `z = act(z + bias)` in place, for `z: [k, rows, out]` (a fresh matmul output) and
/// `bias: [k, 1, out]`: the bias add and the activation in the pass that writes the layer's
/// output. `Tanh` is not offered in place, since its caller needs the pre-activation too.
pub struct BiasActivation(pub Activation);

#[multiversion(targets = "simd")]
fn bias_relu(z: &mut [f32], bias: &[f32]) {
    for row in z.chunks_exact_mut(bias.len()) {
        for (x, b) in row.iter_mut().zip(bias) {
            let s = *x + b;
            *x = if s > 0.0 { s } else { 0.0 };
        }
    }
}

#[multiversion(targets = "simd")]
fn bias_add(z: &mut [f32], bias: &[f32]) {
    for row in z.chunks_exact_mut(bias.len()) {
        for (x, b) in row.iter_mut().zip(bias) {
            *x += b;
        }
    }
}

impl InplaceOp2 for BiasActivation {
    fn name(&self) -> &'static str {
        "bias-activation"
    }

    fn cpu_fwd(&self, s1: &mut CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<()> {
        let (k, _, out) = dims3(l1, "bias-activation input")?;
        if l2.dims() != [k, 1, out] {
            candle_core::bail!("bias-activation: input {:?}, bias {:?}", l1.dims(), l2.dims());
        }
        let z = contiguous_mut(s1, l1, "bias-activation input")?;
        let bias = contiguous(s2, l2, "bias-activation bias")?;
        let per_net = z.len() / k.max(1);
        for (z, b) in z.chunks_exact_mut(per_net).zip(bias.chunks_exact(out)) {
            match self.0 {
                Activation::Relu => bias_relu(z, b),
                Activation::Identity => bias_add(z, b),
                Activation::Tanh => {
                    candle_core::bail!("bias-activation: tanh is not fused in place")
                }
            }
        }
        Ok(())
    }
}

/// The backward pass of an activation, given its output `y`: `grad * f'(y)`. As a
/// [`CustomOp2`] on `(y, grad)` it allocates the result; as an [`InplaceOp2`] on `grad` (a
/// fresh matmul output) with `y` it overwrites `grad`.
pub struct ActivationBackward(pub Activation);

/// The backward pass of a ReLU, given its output: `grad * (y > 0)`.
pub const RELU_BACKWARD: ActivationBackward = ActivationBackward(Activation::Relu);

/// The backward pass of tanh, given its output: `grad * (1 - y^2)`.
pub const TANH_BACKWARD: ActivationBackward = ActivationBackward(Activation::Tanh);

#[multiversion(targets = "simd")]
fn relu_backward(grad: &mut [f32], y: &[f32]) {
    for (g, y) in grad.iter_mut().zip(y) {
        *g = if *y > 0.0 { *g } else { 0.0 };
    }
}

#[multiversion(targets = "simd")]
fn tanh_backward(grad: &mut [f32], y: &[f32]) {
    for (g, y) in grad.iter_mut().zip(y) {
        *g *= 1.0 - y * y;
    }
}

impl ActivationBackward {
    fn apply(&self, grad: &mut [f32], y: &[f32]) -> Result<()> {
        if y.len() != grad.len() {
            candle_core::bail!("{}: {} outputs, {} gradients", self.name(), y.len(), grad.len());
        }
        match self.0 {
            Activation::Relu => relu_backward(grad, y),
            Activation::Tanh => tanh_backward(grad, y),
            Activation::Identity => {}
        }
        Ok(())
    }

    fn name(&self) -> &'static str {
        match self.0 {
            Activation::Relu => "relu-backward",
            Activation::Tanh => "tanh-backward",
            Activation::Identity => "identity-backward",
        }
    }
}

impl CustomOp2 for ActivationBackward {
    fn name(&self) -> &'static str {
        ActivationBackward::name(self)
    }

    fn cpu_fwd(&self, s1: &CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<(CpuStorage, Shape)> {
        let y = contiguous(s1, l1, ActivationBackward::name(self))?;
        let mut out = contiguous(s2, l2, ActivationBackward::name(self))?.to_vec();
        self.apply(&mut out, y)?;
        Ok((CpuStorage::F32(out), l1.shape().clone()))
    }
}

impl InplaceOp2 for ActivationBackward {
    fn name(&self) -> &'static str {
        ActivationBackward::name(self)
    }

    fn cpu_fwd(&self, s1: &mut CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<()> {
        let grad = contiguous_mut(s1, l1, ActivationBackward::name(self))?;
        let y = contiguous(s2, l2, ActivationBackward::name(self))?;
        self.apply(grad, y)
    }
}

/// The sum over rows of `x: [k, rows, cols]`, as `[k, 1, cols]`: a bias gradient.
pub struct ColumnSum;

#[multiversion(targets = "simd")]
fn column_sum(x: &[f32], out: &mut [f32]) {
    for row in x.chunks_exact(out.len()) {
        for (o, v) in out.iter_mut().zip(row) {
            *o += v;
        }
    }
}

impl CustomOp1 for ColumnSum {
    fn name(&self) -> &'static str {
        "column-sum"
    }

    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> Result<(CpuStorage, Shape)> {
        let (k, rows, cols) = dims3(l, "column-sum")?;
        let x = contiguous(s, l, "column-sum")?;
        let mut out = vec![0.0f32; k * cols];
        if rows > 0 {
            for (x, o) in x.chunks_exact(rows * cols).zip(out.chunks_exact_mut(cols)) {
                column_sum(x, o);
            }
        }
        Ok((CpuStorage::F32(out), Shape::from((k, 1, cols))))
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

/// Adam's coefficients for one step (see [`AdamStep`]).
#[derive(Clone, Copy)]
struct AdamCoefficients {
    step_size: f32,
    b1: f32,
    b2: f32,
    eps_hat: f32,
}

#[multiversion(targets = "simd")]
fn adam(p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], c: AdamCoefficients) {
    let AdamCoefficients { step_size, b1, b2, eps_hat } = c;
    for (((p, g), m), v) in p.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
        let mi = b1 * *m + (1.0 - b1) * g;
        let vi = b2 * *v + (1.0 - b2) * g * g;
        *m = mi;
        *v = vi;
        *p -= step_size * mi / (vi.sqrt() + eps_hat);
    }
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
        let c = AdamCoefficients { step_size: self.step_size, b1: self.beta1, b2: self.beta2, eps_hat: self.eps_hat };
        adam(p, g, &mut m, &mut v, c);
        Ok(())
    }
}

/// Polyak averaging in place: `target = tau * online + (1 - tau) * target`.
pub struct Polyak {
    pub tau: f32,
}

#[multiversion(targets = "simd")]
fn polyak(target: &mut [f32], online: &[f32], tau: f32) {
    for (t, o) in target.iter_mut().zip(online) {
        *t += tau * (o - *t);
    }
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
        polyak(t, o, self.tau);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use candle_core::{Device, Tensor};

    use super::*;

    fn t(v: &[f32], dims: &[usize]) -> Tensor {
        Tensor::from_slice(v, dims, &Device::Cpu).unwrap()
    }

    fn values(t: &Tensor) -> Vec<f32> {
        t.flatten_all().unwrap().to_vec1().unwrap()
    }

    #[test]
    fn bias_activation_matches_separate_ops() {
        let z = t(&[-1.0, 0.5, 2.0, -3.0, 0.25, 1.0], &[2, 1, 3]);
        let b = t(&[0.5, -1.0, 0.0, 4.0, 0.0, -2.0], &[2, 1, 3]);
        let want = z.broadcast_add(&b).unwrap().relu().unwrap();
        let got = z.copy().unwrap();
        got.inplace_op2(&b, &BiasActivation(Activation::Relu)).unwrap();
        assert_eq!(values(&got), values(&want));
        let got = z.copy().unwrap();
        got.inplace_op2(&b, &BiasActivation(Activation::Identity)).unwrap();
        assert_eq!(values(&got), values(&z.broadcast_add(&b).unwrap()));
        assert!(got.inplace_op2(&b.narrow(2, 0, 2).unwrap().contiguous().unwrap(), &BiasActivation(Activation::Relu)).is_err());
    }

    #[test]
    fn column_sum_matches_sum_keepdim() {
        let x = Tensor::randn(0f32, 1.0, (2, 5, 3), &Device::Cpu).unwrap();
        let got = values(&x.apply_op1_no_bwd(&ColumnSum).unwrap());
        let want = values(&x.sum_keepdim(1).unwrap());
        for (a, b) in got.iter().zip(&want) {
            assert!((a - b).abs() < 1e-5, "{got:?} vs {want:?}");
        }
    }

    #[test]
    fn activation_backward_in_place_equals_allocating() {
        let y = t(&[-0.5, 0.0, 0.3, 0.9], &[1, 2, 2]);
        let g = t(&[1.0, 2.0, 3.0, 4.0], &[1, 2, 2]);
        assert_eq!(values(&y.apply_op2_no_bwd(&g, &RELU_BACKWARD).unwrap()), vec![0.0, 0.0, 3.0, 4.0]);
        let tanh = values(&y.apply_op2_no_bwd(&g, &TANH_BACKWARD).unwrap());
        let want = [1.0 * 0.75, 2.0, 3.0 * 0.91, 4.0 * (1.0 - 0.81)];
        for (a, b) in tanh.iter().zip(want) {
            assert!((a - b).abs() < 1e-6, "{tanh:?}");
        }
        let g2 = g.copy().unwrap();
        g2.inplace_op2(&y, &RELU_BACKWARD).unwrap();
        assert_eq!(values(&g2), vec![0.0, 0.0, 3.0, 4.0]);
    }
}
