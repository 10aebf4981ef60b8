//! Normalisations over the last dimension: LayerNorm and (grouped) softmax.

use crate::graph::{BackwardCtx, Op, Var};
use crate::kernels::math;
use crate::tensor::Tensor;

/// Sum with 16 independent partial sums (vectorises; fixed order, so deterministic).
#[inline]
pub(crate) fn sum16(x: &[f32]) -> f32 {
    let mut acc = [0.0f32; 16];
    let mut chunks = x.chunks_exact(16);
    for c in &mut chunks {
        for i in 0..16 {
            acc[i] += c[i];
        }
    }
    let mut s = 0.0;
    for v in chunks.remainder() {
        s += v;
    }
    let mut t = [0.0f32; 8];
    for i in 0..8 {
        t[i] = acc[i] + acc[i + 8];
    }
    (t[0] + t[4]) + (t[1] + t[5]) + ((t[2] + t[6]) + (t[3] + t[7])) + s
}

/// Row statistics (mean, 1/√(var + eps)) of a row.
#[inline]
fn moments(row: &[f32], eps: f32) -> (f32, f32) {
    let n = row.len() as f32;
    let mean = sum16(row) / n;
    let mut sq = [0.0f32; 16];
    let mut chunks = row.chunks_exact(16);
    for c in &mut chunks {
        for i in 0..16 {
            let d = c[i] - mean;
            sq[i] += d * d;
        }
    }
    let mut var = sum16(&sq);
    for v in chunks.remainder() {
        let d = v - mean;
        var += d * d;
    }
    (mean, 1.0 / (var / n + eps).sqrt())
}

struct LayerNorm {
    mean: Vec<f32>,
    rstd: Vec<f32>,
}

impl Op for LayerNorm {
    fn backward(&self, ctx: BackwardCtx<'_>) -> Vec<Option<Tensor>> {
        let (x, w) = (ctx.inputs[0], ctx.inputs[1]);
        let d = w.numel();
        let g = ctx.grad.data();
        let mut gx = ctx.needs[0].then(|| vec![0.0f32; x.numel()]);
        let mut gw = vec![0.0f32; d];
        let mut gb = vec![0.0f32; d];
        let mut xh = vec![0.0f32; d];
        let mut gxh = vec![0.0f32; d];
        let mut prod = vec![0.0f32; d];
        for (r, (xr, gr)) in x.data().chunks_exact(d).zip(g.chunks_exact(d)).enumerate() {
            let (mean, rstd) = (self.mean[r], self.rstd[r]);
            for j in 0..d {
                xh[j] = (xr[j] - mean) * rstd;
                gxh[j] = gr[j] * w.data()[j];
                gw[j] += gr[j] * xh[j];
                gb[j] += gr[j];
                prod[j] = gxh[j] * xh[j];
            }
            if let Some(gx) = gx.as_mut() {
                let c1 = sum16(&gxh) / d as f32;
                let c2 = sum16(&prod) / d as f32;
                let out = &mut gx[r * d..(r + 1) * d];
                for j in 0..d {
                    out[j] = rstd * (gxh[j] - c1 - xh[j] * c2);
                }
            }
        }
        vec![
            gx.map(|v| Tensor::from_parts(x.shape().to_vec(), v)),
            ctx.needs[1].then(|| Tensor::from_parts(vec![d], gw)),
            ctx.needs[2].then(|| Tensor::from_parts(vec![d], gb)),
        ]
    }
}

struct Softmax {
    group: usize,
}

impl Op for Softmax {
    fn backward(&self, ctx: BackwardCtx<'_>) -> Vec<Option<Tensor>> {
        let (y, g) = (ctx.output.data(), ctx.grad.data());
        let mut out = vec![0.0f32; y.len()];
        for ((o, yr), gr) in out
            .chunks_exact_mut(self.group)
            .zip(y.chunks_exact(self.group))
            .zip(g.chunks_exact(self.group))
        {
            let dot: f32 = yr.iter().zip(gr).map(|(a, b)| a * b).sum();
            for j in 0..self.group {
                o[j] = yr[j] * (gr[j] - dot);
            }
        }
        vec![Some(Tensor::from_parts(ctx.output.shape().to_vec(), out))]
    }
}

impl<'g> Var<'g> {
    /// LayerNorm over the last dimension with affine `weight`, `bias` (both `[D]`):
    /// `(x − mean) / √(var + eps) · weight + bias`, biased variance as in PyTorch.
    ///
    /// # Panics
    /// If the last dimension differs from the parameters' length.
    pub fn layer_norm(self, weight: Var<'g>, bias: Var<'g>, eps: f32) -> Var<'g> {
        let (x, w, b) = (self.value(), weight.value(), bias.value());
        let d = w.numel();
        assert!(
            x.rank() >= 1 && x.shape()[x.rank() - 1] == d && b.numel() == d,
            "layer_norm: x {:?}, weight {:?}",
            x.shape(),
            w.shape()
        );
        let rows = x.numel() / d.max(1);
        let mut out = vec![0.0f32; x.numel()];
        let mut mean = vec![0.0f32; rows];
        let mut rstd = vec![0.0f32; rows];
        for (r, (xr, o)) in x
            .data()
            .chunks_exact(d)
            .zip(out.chunks_exact_mut(d))
            .enumerate()
        {
            let (m, s) = moments(xr, eps);
            mean[r] = m;
            rstd[r] = s;
            for j in 0..d {
                o[j] = (xr[j] - m) * s * w.data()[j] + b.data()[j];
            }
        }
        let y = Tensor::from_parts(x.shape().to_vec(), out);
        self.g
            .push_op(y, &[self, weight, bias], || LayerNorm { mean, rstd })
    }

    /// Softmax within consecutive groups of `group` elements of the last dimension
    /// (TD-MPC2's SimNorm with `group = 8`); `group` must divide the last dimension.
    pub fn softmax_groups(self, group: usize) -> Var<'g> {
        let x = self.value();
        let last = x.shape().last().copied().unwrap_or(1);
        assert!(
            group > 0 && last % group == 0,
            "softmax_groups: group {group} does not divide {last}"
        );
        let mut out = vec![0.0f32; x.numel()];
        for (o, xr) in out
            .chunks_exact_mut(group)
            .zip(x.data().chunks_exact(group))
        {
            let m = xr.iter().fold(f32::NEG_INFINITY, |a, &b| a.max(b));
            let mut s = 0.0;
            for j in 0..group {
                o[j] = math::exp(xr[j] - m);
                s += o[j];
            }
            for v in o.iter_mut() {
                *v /= s;
            }
        }
        self.g
            .push_op(Tensor::from_parts(x.shape().to_vec(), out), &[self], || {
                Softmax { group }
            })
    }

    /// Softmax over the last dimension.
    pub fn softmax(self) -> Var<'g> {
        let last = self.dim(-1);
        self.softmax_groups(last)
    }
}
