//! The study's height-aligned reward, Eq. (5), as a differentiable graph on **predicted**
//! quantities:
//!
//! ```text
//! r̃ = clip(ĥ / 0.10, 0, 1) − ½ Σ_j ([max(0, p̂_j) − 8]₊ / 8)² − 0.005 · mean(u²)
//! ```
//!
//! `ĥ` `[N]`: predicted box height above its initial centre (m); `p̂` `[N, 2]`: predicted
//! per-finger peak normal force over the action's substeps (N); `u` `[N, 2]`: the actor's
//! controlled dims (a₂, a₆) in action units, so `mean(u²) = (a₂² + a₆²)/2`. The constants
//! are those of [`crate::reactive::reward`], which evaluates the same formula on recorded
//! quantities. Gradients: the clip passes them inside [0, 1] (as `torch.clamp`), each hinge
//! only above its threshold.

use vtlift_learning::Var;

pub use crate::reactive::reward::{ACTION_COST, FORCE_LIMIT_N, HEIGHT_SCALE_M};

/// The three terms of Eq. (5), each `[N]`, and their total.
#[derive(Clone, Copy, Debug)]
pub struct RewardTerms<'g> {
    /// `clip(ĥ / 0.10, 0, 1)`.
    pub height: Var<'g>,
    /// `½ Σ_j ([max(0, p̂_j) − 8]₊ / 8)²` (subtracted).
    pub force: Var<'g>,
    /// `0.005 · mean(u²)` (subtracted).
    pub action: Var<'g>,
    /// `height − force − action`.
    pub total: Var<'g>,
}

/// Eq. (5) per row: `height` `[N]` (m), `peak` `[N, 2]` (N), `u` `[N, 2]`.
///
/// # Panics
/// If the shapes disagree (a programming error, like any graph-building mismatch).
pub fn eq5_terms<'g>(height: Var<'g>, peak: Var<'g>, u: Var<'g>) -> RewardTerms<'g> {
    let n = height.dim(0);
    assert_eq!(height.shape(), [n], "predicted height [N]");
    assert_eq!(peak.shape(), [n, 2], "predicted peaks [N, 2]");
    assert_eq!(u.shape(), [n, 2], "controlled action [N, 2]");
    let limit = FORCE_LIMIT_N as f32;
    let h = height.div_scalar(HEIGHT_SCALE_M as f32).clamp(0.0, 1.0);
    let excess = peak.relu().sub_scalar(limit).relu().div_scalar(limit);
    let force = excess.square().sum_axis(-1, false).mul_scalar(0.5);
    let action = u
        .square()
        .mean_axis(-1, false)
        .mul_scalar(ACTION_COST as f32);
    RewardTerms {
        height: h,
        force,
        action,
        total: h - force - action,
    }
}

/// Eq. (5) per row, `[N]` (see [`eq5_terms`]).
pub fn eq5<'g>(height: Var<'g>, peak: Var<'g>, u: Var<'g>) -> Var<'g> {
    eq5_terms(height, peak, u).total
}
