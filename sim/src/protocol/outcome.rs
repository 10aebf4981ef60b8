//! Per-episode outcomes (protocol §12), computed from the 151 observations.
//!
//! h_i = obs\[i\].height and P_i = obs\[i\].substep_normal_peak (the peak over the substeps of
//! action i − 1):
//! - `strict_longest`: longest run of consecutive i ∈ \[1, 135\] with h_i ≥ 0.10 m;
//!   `strict_lift` = `strict_longest` ≥ 10 (the first and last sample are 0.45 s apart);
//! - `peak_n` = max over all i and both fingers of P_i (approach and lowering included);
//!   `force_violation` = `peak_n` > budget; `joint_success` = strict lift and `peak_n` ≤ budget;
//! - phase peaks over obs 1–44 (setup, actions 0–43), 45–135 (intervention, actions 44–134),
//!   136–150 (lowering, actions 135–149);
//! - `native_success`: a run of ≥ 10 robosuite successes over obs 1–135; `native_return`: the
//!   sum of the 150 shaped rewards.
use super::{CONTROL_END, LIFT_HEIGHT_M, LIFT_RUN, TAKEOVER};
use crate::env::Observation;
use serde::{Deserialize, Serialize};

/// The outcome fields of one episode, named as the study's records.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Strict lift: 10 consecutive observations at ≥ 0.10 m before lowering.
    pub strict_lift: bool,
    /// Strict lift and a whole-episode peak within the force budget.
    pub joint_success: bool,
    /// Whole-episode peak above the force budget.
    pub force_violation: bool,
    /// Whole-episode maximum per-finger substep normal force (N).
    pub peak_n: f64,
    /// Peak during the approach, actions 0–43 (N).
    pub setup_peak_n: f64,
    /// Peak during the intervention, actions 44–134 (N).
    pub intervention_peak_n: f64,
    /// Peak during the lowering, actions 135–149 (N).
    pub lower_peak_n: f64,
    /// Longest run of observations 1–135 at ≥ 0.10 m.
    pub strict_longest: usize,
    /// Maximum height over all observations (m).
    pub max_height_m: f64,
    /// Both fingers touch the box at obs\[44\].
    pub bilateral_contact_at_takeover: bool,
    /// robosuite-style success: a run of ≥ 10 native successes over obs 1–135.
    pub native_success: bool,
    /// Sum of the 150 shaped native rewards.
    pub native_return: f64,
}

fn longest_run(flags: impl Iterator<Item = bool>) -> usize {
    let (mut best, mut cur) = (0, 0);
    for f in flags {
        cur = if f { cur + 1 } else { 0 };
        best = best.max(cur);
    }
    best
}

fn peak(obs: &[Observation], range: std::ops::RangeInclusive<usize>) -> f64 {
    obs.iter()
        .filter(|o| range.contains(&o.i))
        .flat_map(|o| o.substep_normal_peak)
        .fold(0.0, f64::max)
}

impl Outcome {
    /// Outcomes of a complete episode (`obs` holds obs\[0\]..=obs\[150\]) with force budget
    /// `budget_n` (the study's 8 N).
    pub fn of(obs: &[Observation], budget_n: f64) -> Outcome {
        let window = || obs.iter().filter(|o| (1..=CONTROL_END).contains(&o.i));
        let strict_longest = longest_run(window().map(|o| o.height >= LIFT_HEIGHT_M));
        let peak_n = peak(obs, 0..=usize::MAX);
        let strict_lift = strict_longest >= LIFT_RUN;
        Outcome {
            strict_lift,
            joint_success: strict_lift && peak_n <= budget_n,
            force_violation: peak_n > budget_n,
            peak_n,
            setup_peak_n: peak(obs, 1..=TAKEOVER),
            intervention_peak_n: peak(obs, TAKEOVER + 1..=CONTROL_END),
            lower_peak_n: peak(obs, CONTROL_END + 1..=150),
            strict_longest,
            max_height_m: obs
                .iter()
                .map(|o| o.height)
                .fold(f64::NEG_INFINITY, f64::max),
            bilateral_contact_at_takeover: obs
                .iter()
                .find(|o| o.i == TAKEOVER)
                .map(|o| o.contact[0] && o.contact[1])
                .unwrap_or(false),
            native_success: longest_run(window().map(|o| o.success)) >= LIFT_RUN,
            native_return: obs.iter().filter(|o| o.i >= 1).map(|o| o.reward).sum(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(heights: impl Fn(usize) -> f64, peaks: impl Fn(usize) -> f64) -> Vec<Observation> {
        (0..=150)
            .map(|i| Observation {
                i,
                rgb: None,
                tactile: [0.0; 6],
                proprio: [0.0; 9],
                height: heights(i),
                support: false,
                support_force: 0.0,
                contact: [i == 44; 2],
                vertical_contact_force: [0.0; 2],
                cube_pose: [0.0; 7],
                cube_velocity: [0.0; 6],
                slip: false,
                success: heights(i) > 0.04,
                grasp: false,
                phase: crate::protocol::phase(i),
                substep_normal_peak: if i == 0 {
                    [0.0; 2]
                } else {
                    [peaks(i), 0.5 * peaks(i)]
                },
                time: i as f64 * 0.05,
                reward: 0.1,
            })
            .collect()
    }

    #[test]
    fn ten_observations_lift_nine_do_not() {
        let ten = Outcome::of(
            &trace(
                |i| if (100..110).contains(&i) { 0.12 } else { 0.0 },
                |_| 1.0,
            ),
            8.0,
        );
        assert_eq!(ten.strict_longest, 10);
        assert!(ten.strict_lift && ten.joint_success && !ten.force_violation);
        let nine = Outcome::of(
            &trace(
                |i| if (100..109).contains(&i) { 0.12 } else { 0.0 },
                |_| 1.0,
            ),
            8.0,
        );
        assert_eq!(nine.strict_longest, 9);
        assert!(!nine.strict_lift && !nine.joint_success);
        // Exactly 0.10 m counts; heights after obs 135 do not.
        let edge = Outcome::of(
            &trace(
                |i| if (126..=135).contains(&i) { 0.10 } else { 0.0 },
                |_| 1.0,
            ),
            8.0,
        );
        assert!(edge.strict_lift);
        let late = Outcome::of(
            &trace(
                |i| if (127..=140).contains(&i) { 0.2 } else { 0.0 },
                |_| 1.0,
            ),
            8.0,
        );
        assert_eq!(late.strict_longest, 9);
    }

    #[test]
    fn a_lowering_peak_counts_and_8n_is_within_budget() {
        let lifted = |i: usize| if (60..=135).contains(&i) { 0.15 } else { 0.0 };
        let low = Outcome::of(&trace(lifted, |i| if i == 140 { 8.5 } else { 2.0 }), 8.0);
        assert!(low.strict_lift && low.force_violation && !low.joint_success);
        assert_eq!(low.lower_peak_n, 8.5);
        assert_eq!(low.intervention_peak_n, 2.0);
        let at = Outcome::of(&trace(lifted, |i| if i == 140 { 8.0 } else { 2.0 }), 8.0);
        assert!(at.joint_success && !at.force_violation);
        let setup = Outcome::of(&trace(lifted, |i| if i == 44 { 9.0 } else { 2.0 }), 8.0);
        assert_eq!(setup.setup_peak_n, 9.0);
        assert_eq!(setup.intervention_peak_n, 2.0);
        assert!(setup.force_violation);
        assert!(setup.bilateral_contact_at_takeover);
        assert!((setup.native_return - 15.0).abs() < 1e-9);
    }
}
