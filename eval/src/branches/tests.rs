//! Hand-made cases for the branch metrics, selection rules and anchoring.
use super::candidates::{BRANCH_STEPS, CENTRE, N_CANDIDATES};
use super::execute::ExecutedBranch;
use super::metrics::{executed_utility, score_state, select, selection_score};
use super::predictor::{anchor_peaks, Forecast};

fn branch(k: usize, peak: [f64; 2], h5: f64) -> ExecutedBranch {
    ExecutedBranch {
        state: 0,
        candidate: k,
        peaks: [peak; BRANCH_STEPS],
        tactile: [[peak[0], 0.0, 0.0, peak[1], 0.0, 0.0]; BRANCH_STEPS],
        heights: [h5; BRANCH_STEPS],
        replay_max_abs_difference: 0.0,
        replay_compared: 1,
    }
}

fn forecast(peak: [f64; 2], h5: f64) -> Forecast {
    Forecast {
        peak: Some([peak; BRANCH_STEPS]),
        normals: Some([peak; BRANCH_STEPS]),
        height: Some([h5; BRANCH_STEPS]),
    }
}

fn nine(f: impl Fn(usize) -> Forecast) -> Vec<Forecast> {
    (0..N_CANDIDATES).map(f).collect()
}

#[test]
fn exact_ties_go_to_the_centre_then_ascending_index() {
    // All equal and feasible: the centre.
    let fs = nine(|_| forecast([3.0, 3.0], 0.05));
    let s = select(&fs);
    assert_eq!((s.chosen, s.feasible), (CENTRE, 9));
    // Two best candidates tie (both saturate at h5 ≥ 0.10): the lower index.
    let fs = nine(|k| forecast([3.0, 3.0], if k == 7 || k == 2 { 0.12 } else { 0.05 }));
    assert_eq!(select(&fs).chosen, 2);
    // With the centre among the tied best: the centre.
    let fs = nine(|k| forecast([3.0, 3.0], if k == 7 || k == CENTRE { 0.2 } else { 0.05 }));
    assert_eq!(select(&fs).chosen, CENTRE);
    // Saturation: 0.10 and 0.30 both score 1, an exact tie.
    let fs = nine(|k| forecast([3.0, 3.0], [0.0, 0.1, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0][k]));
    assert_eq!(select(&fs).chosen, 1);
    // Negative heights clip to 0 and tie with 0.
    let fs = nine(|k| forecast([3.0, 3.0], if k == CENTRE { -0.01 } else { 0.0 }));
    assert_eq!(select(&fs).chosen, CENTRE);
}

#[test]
fn infeasible_candidates_are_skipped_and_none_feasible_takes_min_worst() {
    // The highest forecast is at 8.01 N: infeasible. 8.0 exactly is feasible.
    let fs = nine(|k| match k {
        8 => forecast([8.01, 1.0], 0.2),
        6 => forecast([1.0, 8.0], 0.15),
        _ => forecast([3.0, 3.0], 0.01),
    });
    let s = select(&fs);
    assert_eq!((s.chosen, s.feasible), (6, 8));
    // None feasible: minimum forecast worst peak, regardless of height.
    let fs = nine(|k| forecast([9.0 + k as f64, 9.0], 0.5 - 0.01 * k as f64));
    let s = select(&fs);
    assert_eq!((s.chosen, s.feasible), (0, 0));
    // Ties on the minimum: centre first, then ascending.
    let fs = nine(|k| forecast([if k == 3 || k == 6 { 8.5 } else { 10.0 }, 0.0], 0.0));
    assert_eq!(select(&fs).chosen, 3);
    let fs = nine(|k| forecast([if k == 6 || k == CENTRE { 8.5 } else { 10.0 }, 0.0], 0.0));
    assert_eq!(select(&fs).chosen, CENTRE);
}

#[test]
fn violated_branches_have_zero_utility_and_regret_uses_the_oracle() {
    assert_eq!(executed_utility(&branch(0, [8.2, 1.0], 0.2)), 0.0);
    assert_eq!(executed_utility(&branch(0, [8.0, 1.0], 0.2)), 1.0);
    assert!((executed_utility(&branch(0, [1.0, 1.0], 0.05)) - 0.5).abs() < 1e-15);
    assert_eq!(executed_utility(&branch(0, [1.0, 1.0], -0.05)), 0.0);
    // Executed: candidate 8 lifts highest but violates; candidate 5 is the best valid one.
    let exec: Vec<ExecutedBranch> = (0..9)
        .map(|k| match k {
            8 => branch(k, [9.0, 2.0], 0.2),
            5 => branch(k, [6.0, 2.0], 0.08),
            _ => branch(k, [4.0, 2.0], 0.02),
        })
        .collect();
    // A predictor that believes 8 is safe and best picks it: utility 0, regret 0.8.
    let fs = nine(|k| forecast([4.0, 2.0], if k == 8 { 0.2 } else { 0.02 }));
    let s = selection_score(&fs, &exec);
    assert_eq!(s.selection.chosen, 8);
    assert_eq!(s.chosen_utility, 0.0);
    assert!((s.oracle_utility - 0.8).abs() < 1e-12);
    assert!((s.regret - 0.8).abs() < 1e-12);
    // Persistence (all equal) picks the centre: regret 0.8 − 0.2.
    let s = selection_score(&nine(|_| forecast([4.0, 2.0], 0.0)), &exec);
    assert_eq!(s.selection.chosen, CENTRE);
    assert!((s.regret - 0.6).abs() < 1e-12);
    // Prebranch violation: no selection score.
    let sc = score_state(&nine(|_| forecast([4.0, 2.0], 0.0)), &exec, true);
    assert!(sc.selection.is_none());
    let sc = score_state(&nine(|_| forecast([4.0, 2.0], 0.0)), &exec, false);
    assert!(sc.selection.is_some());
    // A predictor without height or peaks falls to the centre.
    let blind = nine(|_| Forecast {
        peak: None,
        normals: None,
        height: None,
    });
    assert_eq!(select(&blind).chosen, CENTRE);
}

#[test]
fn action_effect_mae_on_a_synthetic_case() {
    // Executed peaks: finger 1 = k, finger 2 = 2k; forecasts 2k and 2k (+ offset c).
    // Effects: finger 1 |(2k − 8) − (k − 4)| = |k − 4|, finger 2 0 → mean over the 8
    // non-centre candidates × 5 steps × 2 fingers = 5 · 20 / 80 = 1.25 N, for any c.
    // Absolute: finger 1 |2k + c − k|, finger 2 |c|; for c = 0: 5 · 36 / 90 = 2.0 N.
    // Heights: executed 1 mm · k, forecast 3 mm · k: effect |2 (k − 4)| mm → 2 · 20 / 8 = 5 mm.
    let exec: Vec<ExecutedBranch> = (0..9)
        .map(|k| branch(k, [k as f64, 2.0 * k as f64], 1e-3 * k as f64))
        .collect();
    for c in [0.0, 0.7] {
        let fs = nine(|k| forecast([2.0 * k as f64 + c, 2.0 * k as f64 + c], 3e-3 * k as f64));
        let s = score_state(&fs, &exec, false);
        assert_eq!(s.effect_peak.n, 80);
        assert!(
            (s.effect_peak.mean().unwrap() - 1.25).abs() < 1e-12,
            "c = {c}"
        );
        assert_eq!(s.effect_height_mm.n, 40);
        assert!((s.effect_height_mm.mean().unwrap() - 5.0).abs() < 1e-9);
        assert_eq!(s.abs_peak.n, 90);
        if c == 0.0 {
            assert!((s.abs_peak.mean().unwrap() - 2.0).abs() < 1e-12);
            // Height absolute: |2 mm · k| → 2 · 36 / 9 = 8 mm.
            assert!((s.abs_height_mm.mean().unwrap() - 8.0).abs() < 1e-9);
        }
        // Per branch: centre has no effect entry counted; candidate 0 effect = (4 + 0)/2.
        assert!((s.branches[0].effect_peak.unwrap() - 2.0).abs() < 1e-12);
        assert_eq!(s.branches[CENTRE].effect_peak, None);
        // Ranks: monotone forecasts vs monotone execution → 1.
        assert!((s.rank.unwrap() - 1.0).abs() < 1e-12);
    }
    // A zero-effect (persistence) forecast: effect error = |executed effect|, rank undefined.
    let fs = nine(|_| forecast([3.0, 3.0], 0.0));
    let s = score_state(&fs, &exec, false);
    // Finger 1 |k − 4|, finger 2 |2k − 8| → (20 + 40) · 5 / 80 = 3.75.
    assert!((s.effect_peak.mean().unwrap() - 3.75).abs() < 1e-12);
    assert!(s.ranks_peaks && s.rank.is_none());
}

#[test]
fn anchoring_adds_the_current_offset_and_clips_at_zero() {
    let peak = [[1.0, 2.0]; BRANCH_STEPS];
    // Measured 3, 0.5; decoded 2.5, 2.0: offsets +0.5, −1.5.
    let a = anchor_peaks(&peak, [3.0, 0.5], [2.5, 2.0]);
    assert_eq!(a[0], [1.5, 0.5]);
    let a = anchor_peaks(&peak, [0.0, 0.0], [2.5, 2.5]);
    assert_eq!(a[4], [0.0, 0.0]);
}
