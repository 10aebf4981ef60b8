//! The study's height-aligned reward, Eq. (5), on recorded quantities.
//!
//! ```text
//! r = clip(h / 0.10, 0, 1) − ½ Σ_j ([max(0, p_j) − 8]₊ / 8)² − 0.005 · mean(u²)
//! ```
//!
//! `h`: box-centre height above its initial centre after the action (m); `p_j`: the peak
//! normal force of finger j over the physics substeps of the action (N); `u`: the two
//! controlled action dims (a₂ vertical, a₆ gripper rate) in the executed action's units, so
//! `mean(u²) = (a₂² + a₆²)/2`. IQL evaluates it with the recorded next-state height and
//! interval peaks (`obs[t+1].height`, `obs[t+1].substep_normal_peak`).

/// Height at which the height term saturates (m).
pub const HEIGHT_SCALE_M: f64 = 0.10;
/// Normal force above which the force penalty acts, and its scale (N).
pub const FORCE_LIMIT_N: f64 = 8.0;
/// Weight of the mean squared action.
pub const ACTION_COST: f64 = 0.005;

/// Eq. (5) for one transition: `height_m` (m), per-finger interval peaks `peaks_n` (N) and
/// the controlled action `[a₂, a₆]`.
pub fn eq5_reward(height_m: f64, peaks_n: [f64; 2], u: [f64; 2]) -> f64 {
    let height = (height_m / HEIGHT_SCALE_M).clamp(0.0, 1.0);
    let force: f64 = peaks_n
        .iter()
        .map(|&p| {
            let excess = (p.max(0.0) - FORCE_LIMIT_N).max(0.0) / FORCE_LIMIT_N;
            excess * excess
        })
        .sum();
    let mean_sq = (u[0] * u[0] + u[1] * u[1]) / 2.0;
    height - 0.5 * force - ACTION_COST * mean_sq
}
