//! Global gradient-norm clipping with `torch.nn.utils.clip_grad_norm_` semantics.

use crate::error::{Error, Result};
use crate::nn::ParamStore;

/// The 2-norm of all accumulated gradients of `ps` taken together (sums in f64).
pub fn grad_norm(ps: &ParamStore) -> f32 {
    let total: f64 = ps
        .ids()
        .filter_map(|id| ps.grad(id))
        .map(|g| {
            let n = g
                .data()
                .iter()
                .map(|&v| (v as f64) * (v as f64))
                .sum::<f64>()
                .sqrt() as f32;
            (n as f64) * (n as f64)
        })
        .sum();
    total.sqrt() as f32
}

/// Scales all gradients by `min(1, max_norm / (norm + 1e-6))` and returns the norm before
/// clipping, like `clip_grad_norm_(params, max_norm)`. With `error_if_nonfinite` a NaN or
/// infinite norm is an error and the gradients are left untouched.
pub fn clip_grad_norm(ps: &mut ParamStore, max_norm: f32, error_if_nonfinite: bool) -> Result<f32> {
    let _t = crate::profile::timer(crate::profile::Phase::Optimizer, 0);
    let norm = grad_norm(ps);
    if error_if_nonfinite && !norm.is_finite() {
        return Err(Error::NonFinite("gradient norm".into()));
    }
    let coef = (max_norm / (norm + 1e-6)).min(1.0);
    if coef == 1.0 {
        return Ok(norm);
    }
    let ids: Vec<_> = ps.ids().collect();
    for id in ids {
        if let Some(g) = ps.grad_mut(id) {
            for v in g.data_mut() {
                *v *= coef;
            }
        }
    }
    Ok(norm)
}
