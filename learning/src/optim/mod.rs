//! Optimisers, gradient clipping and EMA copies.

pub mod adam;
pub mod clip;

pub use adam::{Adam, AdamConfig};
pub use clip::{clip_grad_norm, grad_norm};

use crate::error::Result;
use crate::nn::ParamStore;

/// EMA / Polyak update of a target copy: `target ← target + rate·(source − target)`
/// (PyTorch's `torch._foreach_lerp_(target, source, rate)`).
pub fn ema_update(target: &mut ParamStore, source: &ParamStore, rate: f32) -> Result<()> {
    let _t = crate::profile::timer(crate::profile::Phase::Optimizer, 0);
    target.lerp_from(source, rate)
}
