//! Layer normalisation.

use crate::graph::Var;
use crate::nn::{join, ParamId, ParamStore};
use crate::tensor::Tensor;

/// LayerNorm over the last dimension with affine weight (init 1) and bias (init 0),
/// eps = 1e-5 (PyTorch's `nn.LayerNorm`).
#[derive(Clone, Debug)]
pub struct LayerNorm {
    /// `<name>.weight`, `[dim]`.
    pub weight: ParamId,
    /// `<name>.bias`, `[dim]`.
    pub bias: ParamId,
    /// Normalised width.
    pub dim: usize,
    /// Variance epsilon.
    pub eps: f32,
}

impl LayerNorm {
    /// A LayerNorm of width `dim`.
    pub fn new(ps: &mut ParamStore, name: &str, dim: usize) -> Self {
        let weight = ps.add(&join(name, "weight"), Tensor::ones(&[dim]));
        let bias = ps.add(&join(name, "bias"), Tensor::zeros(&[dim]));
        Self {
            weight,
            bias,
            dim,
            eps: 1e-5,
        }
    }

    /// Normalises `x [.., dim]`.
    pub fn forward<'g>(&self, ps: &ParamStore, x: Var<'g>) -> Var<'g> {
        let g = x.graph();
        x.layer_norm(g.param(ps, self.weight), g.param(ps, self.bias), self.eps)
    }
}
