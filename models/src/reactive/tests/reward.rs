//! Eq. (5) against hand-computed values; the parameter counts of `vtlift params`.

use crate::reactive::reward::eq5_reward;

#[track_caller]
fn close(got: f64, want: f64) {
    assert!((got - want).abs() < 1e-12, "got {got}, want {want}");
}

#[test]
fn height_term_clips_at_zero_and_ten_centimetres() {
    close(eq5_reward(0.05, [0.0, 0.0], [0.0, 0.0]), 0.5);
    close(eq5_reward(0.25, [0.0, 0.0], [0.0, 0.0]), 1.0);
    close(eq5_reward(-0.01, [0.0, 0.0], [0.0, 0.0]), 0.0);
}

#[test]
fn force_hinge_starts_at_eight_newtons_per_finger() {
    // At the hinge: no penalty; below zero counts as zero.
    close(eq5_reward(0.10, [8.0, -3.0], [0.0, 0.0]), 1.0);
    // (12 − 8)/8 = 0.5 → ½·0.25; second finger 0.
    close(eq5_reward(0.10, [12.0, 4.0], [0.0, 0.0]), 1.0 - 0.125);
    // (16 − 8)/8 = 1, (24 − 8)/8 = 2 → ½·(1 + 4) = 2.5.
    close(eq5_reward(0.10, [16.0, 24.0], [0.0, 0.0]), 1.0 - 2.5);
}

#[test]
fn action_cost_is_the_mean_over_the_two_controlled_dims() {
    // (1² + 0.5²)/2 = 0.625 → 0.005·0.625.
    close(eq5_reward(0.0, [0.0, 0.0], [1.0, -0.5]), -0.003125);
    // Everything together: 0.6 − ½·0.25 − 0.005·(0.36 + 0.04)/2.
    close(
        eq5_reward(0.06, [12.0, 7.9], [0.6, 0.2]),
        0.6 - 0.125 - 0.001,
    );
}

#[test]
fn param_counts_list_the_reactive_networks() {
    let counts: std::collections::BTreeMap<_, _> = crate::param_counts().into_iter().collect();
    assert_eq!(counts["reactive_actor"], 184_692);
    assert_eq!(counts["reactive_twin_q"], 350_578);
    assert_eq!(counts["reactive_value"], 250_481);
    assert_eq!(counts["iql_trainable"], 785_751);
    assert_eq!(counts["target_critic"], 350_578);
}
