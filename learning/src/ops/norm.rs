//! Normalisations over the last dimension: LayerNorm and (grouped) softmax.

use crate::graph::{BackwardCtx, Op, Var};
use crate::kernels::rows;
use crate::tensor::Tensor;

struct LayerNorm {
    mean: Vec<f32>,
    rstd: Vec<f32>,
}

impl Op for LayerNorm {
    fn backward(&self, ctx: BackwardCtx<'_>) -> Vec<Option<Tensor>> {
        let (x, w) = (ctx.inputs[0], ctx.inputs[1]);
        let d = w.numel();
        let mut gx = if ctx.needs[0] {
            vec![0.0f32; x.numel()]
        } else {
            Vec::new()
        };
        let mut gw = vec![0.0f32; d];
        let mut gb = vec![0.0f32; d];
        let mut tmp = vec![0.0f32; 3 * d];
        rows::layer_norm_bwd(
            x.data(),
            w.data(),
            ctx.grad.data(),
            &self.mean,
            &self.rstd,
            &mut gx,
            &mut gw,
            &mut gb,
            &mut tmp,
        );
        vec![
            ctx.needs[0].then(|| Tensor::from_parts(x.shape().to_vec(), gx)),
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
        rows::softmax_groups_bwd(y, g, self.group, &mut out);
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
        rows::layer_norm_fwd(
            x.data(),
            w.data(),
            b.data(),
            eps,
            &mut out,
            &mut mean,
            &mut rstd,
        );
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
        rows::softmax_groups_fwd(x.data(), group, &mut out);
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
