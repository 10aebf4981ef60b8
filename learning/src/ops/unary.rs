//! Element-wise unary operations: activations, exp/log, powers, clamping, scalar arithmetic.

use crate::graph::{BackwardCtx, Op, Var};
use crate::kernels::math;
use crate::ops::{par_binary, par_ternary, par_unary};
use crate::tensor::Tensor;

#[derive(Clone, Copy, Debug)]
enum Kind {
    Neg,
    Exp,
    Log,
    Relu,
    Elu,
    Mish,
    Tanh,
    Sigmoid,
    Square,
    Abs,
    Sqrt,
    Clamp(f32, f32),
    AddScalar(f32),
    MulScalar(f32),
    DivScalar(f32),
}

fn map(x: &Tensor, f: impl Fn(f32) -> f32) -> Vec<f32> {
    x.data().iter().map(|&v| f(v)).collect()
}

fn forward(kind: Kind, x: &Tensor, par: faer::Par) -> Tensor {
    let data = match kind {
        Kind::Neg => map(x, |v| -v),
        Kind::Exp => kernel(x, par, math::exp_fwd),
        Kind::Log => map(x, f32::ln),
        Kind::Relu => kernel(x, par, math::relu_fwd),
        Kind::Elu => kernel(x, par, math::elu_fwd),
        Kind::Mish => kernel(x, par, math::mish_fwd),
        Kind::Tanh => map(x, f32::tanh),
        Kind::Sigmoid => kernel(x, par, math::sigmoid_fwd),
        Kind::Square => map(x, |v| v * v),
        Kind::Abs => map(x, f32::abs),
        Kind::Sqrt => map(x, f32::sqrt),
        // NaN stays NaN, like torch.clamp.
        Kind::Clamp(lo, hi) => map(x, |v| {
            if v < lo {
                lo
            } else if v > hi {
                hi
            } else {
                v
            }
        }),
        Kind::AddScalar(c) => map(x, |v| v + c),
        Kind::MulScalar(c) => map(x, |v| v * c),
        Kind::DivScalar(c) => map(x, |v| v / c),
    };
    Tensor::from_parts(x.shape().to_vec(), data)
}

fn kernel(x: &Tensor, par: faer::Par, k: fn(&[f32], &mut [f32])) -> Vec<f32> {
    let mut out = vec![0.0; x.numel()];
    par_unary(par, x.data(), &mut out, k);
    out
}

struct Unary(Kind);

fn zip_grad(g: &Tensor, t: &Tensor, f: impl Fn(f32, f32) -> f32) -> Vec<f32> {
    g.data()
        .iter()
        .zip(t.data())
        .map(|(&g, &v)| f(g, v))
        .collect()
}

impl Op for Unary {
    fn backward(&self, ctx: BackwardCtx<'_>) -> Vec<Option<Tensor>> {
        let (x, y, g) = (ctx.inputs[0], ctx.output, &ctx.grad);
        let data = match self.0 {
            Kind::Neg => g.data().iter().map(|v| -v).collect(),
            Kind::Exp => zip_grad(g, y, |g, y| g * y),
            Kind::Log => zip_grad(g, x, |g, x| g / x),
            Kind::Relu => {
                let mut out = vec![0.0; g.numel()];
                par_binary(ctx.par, y.data(), g.data(), &mut out, math::relu_bwd);
                out
            }
            Kind::Elu => {
                let mut out = vec![0.0; g.numel()];
                par_ternary(
                    ctx.par,
                    x.data(),
                    y.data(),
                    g.data(),
                    &mut out,
                    math::elu_bwd,
                );
                out
            }
            Kind::Mish => {
                let mut out = vec![0.0; g.numel()];
                par_binary(ctx.par, x.data(), g.data(), &mut out, math::mish_bwd);
                out
            }
            Kind::Tanh => zip_grad(g, y, |g, y| g * (1.0 - y * y)),
            Kind::Sigmoid => zip_grad(g, y, |g, y| g * y * (1.0 - y)),
            Kind::Square => zip_grad(g, x, |g, x| 2.0 * g * x),
            Kind::Abs => zip_grad(g, x, |g, x| {
                if x > 0.0 {
                    g
                } else if x < 0.0 {
                    -g
                } else {
                    0.0
                }
            }),
            Kind::Sqrt => zip_grad(g, y, |g, y| g / (2.0 * y)),
            Kind::Clamp(lo, hi) => zip_grad(g, x, |g, x| if x >= lo && x <= hi { g } else { 0.0 }),
            Kind::AddScalar(_) => return vec![Some(g.clone())],
            Kind::MulScalar(c) => g.data().iter().map(|v| v * c).collect(),
            Kind::DivScalar(c) => g.data().iter().map(|v| v / c).collect(),
        };
        vec![Some(Tensor::from_parts(x.shape().to_vec(), data))]
    }
}

fn unary(kind: Kind, x: Var<'_>) -> Var<'_> {
    let y = forward(kind, &x.value(), x.g.par());
    x.g.push_op(y, &[x], || Unary(kind))
}

impl<'g> Var<'g> {
    /// `e^x`.
    pub fn exp(self) -> Var<'g> {
        unary(Kind::Exp, self)
    }
    /// Natural logarithm.
    pub fn log(self) -> Var<'g> {
        unary(Kind::Log, self)
    }
    /// `max(x, 0)`.
    pub fn relu(self) -> Var<'g> {
        unary(Kind::Relu, self)
    }
    /// ELU with α = 1: `x` for `x > 0`, else `e^x − 1`.
    pub fn elu(self) -> Var<'g> {
        unary(Kind::Elu, self)
    }
    /// Mish: `x · tanh(ln(1 + e^x))`.
    pub fn mish(self) -> Var<'g> {
        unary(Kind::Mish, self)
    }
    /// Hyperbolic tangent.
    pub fn tanh(self) -> Var<'g> {
        unary(Kind::Tanh, self)
    }
    /// Logistic sigmoid.
    pub fn sigmoid(self) -> Var<'g> {
        unary(Kind::Sigmoid, self)
    }
    /// `x²`.
    pub fn square(self) -> Var<'g> {
        unary(Kind::Square, self)
    }
    /// `|x|` (gradient 0 at 0).
    pub fn abs(self) -> Var<'g> {
        unary(Kind::Abs, self)
    }
    /// `√x`.
    pub fn sqrt(self) -> Var<'g> {
        unary(Kind::Sqrt, self)
    }
    /// Clamps into `[lo, hi]`; the gradient passes where `lo ≤ x ≤ hi` (as in PyTorch).
    pub fn clamp(self, lo: f32, hi: f32) -> Var<'g> {
        unary(Kind::Clamp(lo, hi), self)
    }
    /// `x + c`.
    pub fn add_scalar(self, c: f32) -> Var<'g> {
        unary(Kind::AddScalar(c), self)
    }
    /// `x − c`.
    pub fn sub_scalar(self, c: f32) -> Var<'g> {
        unary(Kind::AddScalar(-c), self)
    }
    /// `x · c`.
    pub fn mul_scalar(self, c: f32) -> Var<'g> {
        unary(Kind::MulScalar(c), self)
    }
    /// `x / c` (a true division, as PyTorch's `div`).
    pub fn div_scalar(self, c: f32) -> Var<'g> {
        unary(Kind::DivScalar(c), self)
    }
}

impl<'g> std::ops::Neg for Var<'g> {
    type Output = Var<'g>;
    /// `−x`.
    fn neg(self) -> Var<'g> {
        unary(Kind::Neg, self)
    }
}
