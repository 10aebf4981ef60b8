//! Losses: Huber (smooth L1), squared error, binary cross-entropy with logits, expectile,
//! and the Gaussian log-likelihood with a learned log-std.
//!
//! The element-wise forms (`*_elementwise`, PyTorch's `reduction="none"`) keep the input
//! shape; the `*_loss` forms take the mean, PyTorch's default reduction.

use crate::graph::{BackwardCtx, Op, Var};
use crate::tensor::Tensor;

#[derive(Clone, Copy, Debug)]
enum Kind {
    Huber(f32),
    Squared,
    BceLogits,
}

fn value(kind: Kind, p: f32, t: f32) -> f32 {
    match kind {
        Kind::Huber(beta) => {
            let d = (p - t).abs();
            if d < beta {
                0.5 * d * d / beta
            } else {
                d - 0.5 * beta
            }
        }
        Kind::Squared => (p - t) * (p - t),
        Kind::BceLogits => p.max(0.0) - p * t + (-p.abs()).exp().ln_1p(),
    }
}

/// (d/dp, d/dt).
fn grads(kind: Kind, p: f32, t: f32) -> (f32, f32) {
    match kind {
        Kind::Huber(beta) => {
            let d = p - t;
            let g = if d.abs() < beta {
                d / beta
            } else if d > 0.0 {
                1.0
            } else if d < 0.0 {
                -1.0
            } else {
                0.0
            };
            (g, -g)
        }
        Kind::Squared => (2.0 * (p - t), -2.0 * (p - t)),
        Kind::BceLogits => (1.0 / (1.0 + (-p).exp()) - t, -p),
    }
}

struct Pointwise(Kind);

/// `out[i] = g[i]·f(p[i], t[i])`, monomorphised per loss so the loop has no branch on the
/// kind.
fn grad_loop(g: &[f32], p: &[f32], t: &[f32], f: impl Fn(f32, f32) -> f32) -> Vec<f32> {
    g.iter()
        .zip(p.iter().zip(t))
        .map(|(&g, (&p, &t))| g * f(p, t))
        .collect()
}

impl Op for Pointwise {
    fn backward(&self, ctx: BackwardCtx<'_>) -> Vec<Option<Tensor>> {
        let (p, t, g) = (ctx.inputs[0], ctx.inputs[1], ctx.grad.data());
        let (pd, td) = (p.data(), t.data());
        let kind = self.0;
        let side = |which: usize| -> Vec<f32> {
            match kind {
                Kind::Squared if which == 0 => grad_loop(g, pd, td, |p, t| 2.0 * (p - t)),
                Kind::Squared => grad_loop(g, pd, td, |p, t| -2.0 * (p - t)),
                Kind::BceLogits if which == 0 => {
                    grad_loop(g, pd, td, |p, t| 1.0 / (1.0 + (-p).exp()) - t)
                }
                _ => grad_loop(g, pd, td, |p, t| {
                    let (a, b) = grads(kind, p, t);
                    if which == 0 {
                        a
                    } else {
                        b
                    }
                }),
            }
        };
        vec![
            ctx.needs[0].then(|| Tensor::from_parts(p.shape().to_vec(), side(0))),
            ctx.needs[1].then(|| Tensor::from_parts(p.shape().to_vec(), side(1))),
        ]
    }
}

struct Expectile(f32);

impl Op for Expectile {
    fn backward(&self, ctx: BackwardCtx<'_>) -> Vec<Option<Tensor>> {
        let (d, g) = (ctx.inputs[0], ctx.grad.data());
        let out = d
            .data()
            .iter()
            .zip(g)
            .map(|(&d, &g)| {
                let w = if d > 0.0 { self.0 } else { 1.0 - self.0 };
                2.0 * w * d * g
            })
            .collect();
        vec![Some(Tensor::from_parts(d.shape().to_vec(), out))]
    }
}

fn pointwise<'g>(kind: Kind, p: Var<'g>, t: Var<'g>) -> Var<'g> {
    let (pv, tv) = (p.value(), t.value());
    assert_eq!(
        pv.shape(),
        tv.shape(),
        "{kind:?} loss: prediction {:?} vs target {:?}",
        pv.shape(),
        tv.shape()
    );
    let data = match kind {
        Kind::Squared => pv
            .data()
            .iter()
            .zip(tv.data())
            .map(|(&a, &b)| (a - b) * (a - b))
            .collect(),
        _ => pv
            .data()
            .iter()
            .zip(tv.data())
            .map(|(&a, &b)| value(kind, a, b))
            .collect(),
    };
    p.g.push_op(
        Tensor::from_parts(pv.shape().to_vec(), data),
        &[p, t],
        || Pointwise(kind),
    )
}

impl<'g> Var<'g> {
    /// Element-wise Huber / smooth-L1 loss with threshold `beta` (PyTorch's `smooth_l1_loss`):
    /// `0.5 d²/β` for `|d| < β`, else `|d| − β/2`, with `d = self − target`.
    pub fn huber_elementwise(self, target: Var<'g>, beta: f32) -> Var<'g> {
        pointwise(Kind::Huber(beta), self, target)
    }
    /// Mean smooth-L1 loss with β = 1 (PyTorch's default `F.smooth_l1_loss`).
    pub fn huber_loss(self, target: Var<'g>) -> Var<'g> {
        self.huber_elementwise(target, 1.0).mean()
    }
    /// Element-wise squared error `(self − target)²`.
    pub fn squared_error(self, target: Var<'g>) -> Var<'g> {
        pointwise(Kind::Squared, self, target)
    }
    /// Mean squared error (`F.mse_loss`).
    pub fn mse_loss(self, target: Var<'g>) -> Var<'g> {
        self.squared_error(target).mean()
    }
    /// Element-wise binary cross-entropy of logits `self` against targets in [0, 1],
    /// computed stably as `max(x, 0) − x·t + ln(1 + e^−|x|)`.
    pub fn bce_with_logits_elementwise(self, target: Var<'g>) -> Var<'g> {
        pointwise(Kind::BceLogits, self, target)
    }
    /// Mean binary cross-entropy with logits (`F.binary_cross_entropy_with_logits`).
    pub fn bce_with_logits_loss(self, target: Var<'g>) -> Var<'g> {
        self.bce_with_logits_elementwise(target).mean()
    }
    /// Element-wise expectile loss of residuals `self`: `w · self²` with `w = tau` where
    /// `self > 0` and `1 − tau` elsewhere (IQL's value loss on `target − v`).
    pub fn expectile_elementwise(self, tau: f32) -> Var<'g> {
        let d = self.value();
        let data = d
            .data()
            .iter()
            .map(|&r| if r > 0.0 { tau } else { 1.0 - tau } * r * r)
            .collect();
        self.g.push_op(
            Tensor::from_parts(d.shape().to_vec(), data),
            &[self],
            || Expectile(tau),
        )
    }
    /// Mean expectile loss.
    pub fn expectile_loss(self, tau: f32) -> Var<'g> {
        self.expectile_elementwise(tau).mean()
    }
}

/// Log-density of `x` under a diagonal Gaussian with `mean` and learned `log_std`
/// (broadcast, e.g. `[A]` against `[N, A]`), element-wise:
/// `−((x − mean)/σ)²/2 − log σ − ln(2π)/2`, σ = e^log_std. Sum over the last axis for the
/// log-likelihood of a vector.
pub fn gaussian_log_prob<'g>(x: Var<'g>, mean: Var<'g>, log_std: Var<'g>) -> Var<'g> {
    let z = (x - mean) / log_std.exp();
    z.square().mul_scalar(-0.5) - log_std - 0.5 * (2.0 * std::f32::consts::PI).ln()
}
