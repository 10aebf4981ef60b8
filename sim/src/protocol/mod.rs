//! The study's episode protocol: phases, the scripted policy, its noise, outcomes, and the
//! sampler for new conditions.
//!
//! Conventions: t = action index 0..149; obs\[i\] = the observation after i actions (obs\[0\]
//! right after reset), so an episode has 150 actions and 151 observations.
pub mod noise;
pub mod outcome;
pub mod sampler;
pub mod script;

/// Actions per episode.
pub const HORIZON: usize = 150;
/// First action a method controls (the common approach is actions 0–43).
pub const TAKEOVER: usize = 44;
/// First action of the common scripted lowering (the intervention is actions 44–134).
pub const CONTROL_END: usize = 135;
/// First action at which methods are queried (t = 42, 43 warm their history; replies ignored).
pub const FIRST_QUERY: usize = 42;
/// Action dimensions a method sets during the intervention: vertical motion and gripper rate.
pub const CONTROL_DIMS: [usize; 2] = [2, 6];
/// Dimensions zeroed during the intervention, for every method.
pub const ZEROED_DIMS: [usize; 5] = [0, 1, 3, 4, 5];
/// Strict-lift threshold on the height above reset (m).
pub const LIFT_HEIGHT_M: f64 = 0.10;
/// Consecutive observations at or above the threshold required for a strict lift.
pub const LIFT_RUN: usize = 10;
/// Force budget of the joint-success outcome (N).
pub const FORCE_BUDGET_N: f64 = 8.0;
/// Target normal force of the force-feedback controllers (N).
pub const FFB_TARGET_N: f64 = 5.0;
/// Number of observations in a policy's history.
pub const HISTORY: usize = 3;

/// The study's phase index of action t: 0 approach (< 44), 1 grasp (< 62), 2 probe (< 78),
/// 3 lift (< 112), 4 hold (< 135), 5 lowering.
pub fn phase(t: usize) -> u8 {
    match t {
        0..=43 => 0,
        44..=61 => 1,
        62..=77 => 2,
        78..=111 => 3,
        112..=134 => 4,
        _ => 5,
    }
}

/// Whether a method controls action t (44 ≤ t < 135).
pub fn in_intervention(t: usize) -> bool {
    (TAKEOVER..CONTROL_END).contains(&t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_boundaries() {
        let cases = [
            (0, 0),
            (43, 0),
            (44, 1),
            (61, 1),
            (62, 2),
            (77, 2),
            (78, 3),
            (111, 3),
            (112, 4),
            (134, 4),
            (135, 5),
            (149, 5),
        ];
        for (t, p) in cases {
            assert_eq!(phase(t), p, "t = {t}");
        }
        assert!(
            !in_intervention(43)
                && in_intervention(44)
                && in_intervention(134)
                && !in_intervention(135)
        );
    }
}
