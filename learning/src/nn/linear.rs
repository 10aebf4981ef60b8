//! The affine layer.

use vtlift_rng::Rng;

use crate::graph::Var;
use crate::nn::init::{bias_uniform, kaiming_uniform};
use crate::nn::{join, ParamId, ParamStore};

/// `y = x·Wᵀ + b`; weight `[out, in]`, bias `[out]` (PyTorch's `nn.Linear`).
#[derive(Clone, Debug)]
pub struct Linear {
    /// `<name>.weight`, `[out, in]`.
    pub weight: ParamId,
    /// `<name>.bias`, `[out]`.
    pub bias: Option<ParamId>,
    /// Input width.
    pub in_features: usize,
    /// Output width.
    pub out_features: usize,
}

impl Linear {
    /// A layer with bias, PyTorch default initialisation (weight drawn first, then bias).
    pub fn new(
        ps: &mut ParamStore,
        name: &str,
        in_features: usize,
        out_features: usize,
        rng: &mut Rng,
    ) -> Self {
        let weight = ps.add(
            &join(name, "weight"),
            kaiming_uniform(&[out_features, in_features], in_features, rng),
        );
        let bias = Some(ps.add(
            &join(name, "bias"),
            bias_uniform(out_features, in_features, rng),
        ));
        Self {
            weight,
            bias,
            in_features,
            out_features,
        }
    }

    /// A layer without bias.
    pub fn no_bias(
        ps: &mut ParamStore,
        name: &str,
        in_features: usize,
        out_features: usize,
        rng: &mut Rng,
    ) -> Self {
        let weight = ps.add(
            &join(name, "weight"),
            kaiming_uniform(&[out_features, in_features], in_features, rng),
        );
        Self {
            weight,
            bias: None,
            in_features,
            out_features,
        }
    }

    /// `x [.., in]` → `[.., out]`.
    pub fn forward<'g>(&self, ps: &ParamStore, x: Var<'g>) -> Var<'g> {
        let g = x.graph();
        x.linear(g.param(ps, self.weight), self.bias.map(|b| g.param(ps, b)))
    }

    /// Number of parameters.
    pub fn num_params(&self) -> usize {
        self.in_features * self.out_features
            + if self.bias.is_some() {
                self.out_features
            } else {
                0
            }
    }
}
