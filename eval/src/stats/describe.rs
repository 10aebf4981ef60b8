//! Descriptive helpers: means, absolute errors, percentiles, paired differences.
//!
//! Sums run left to right in `f64`, so results are bit-reproducible (they may differ from
//! NumPy's pairwise summation in the last bits).

/// Arithmetic mean `Σ xᵢ / n`; `NaN` for an empty slice (and whenever an input is `NaN`).
pub fn mean(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// Mean absolute error `Σ |predictedᵢ − actualᵢ| / n`; `NaN` when empty.
///
/// # Panics
/// If the slices have different lengths.
pub fn mae(predicted: &[f64], actual: &[f64]) -> f64 {
    assert_eq!(
        predicted.len(),
        actual.len(),
        "mae: {} predictions for {} actual values",
        predicted.len(),
        actual.len()
    );
    if predicted.is_empty() {
        return f64::NAN;
    }
    let total: f64 = predicted
        .iter()
        .zip(actual)
        .map(|(p, a)| (p - a).abs())
        .sum();
    total / predicted.len() as f64
}

/// Paired differences `aᵢ − bᵢ` (e.g. method minus comparator per environment).
///
/// # Panics
/// If the slices have different lengths.
pub fn paired_diff(a: &[f64], b: &[f64]) -> Vec<f64> {
    assert_eq!(
        a.len(),
        b.len(),
        "paired_diff: {} vs {} paired values",
        a.len(),
        b.len()
    );
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

/// Element-wise mean over policies: `out[e] = Σₚ per_policy[p][e] / P`.
///
/// This is how a seed-replicated method (three training seeds) becomes one value per
/// environment before the environment bootstrap: each seed policy's outcome in environment
/// `e` is averaged first, then environments are averaged or resampled. A single-policy
/// method passes one row and gets it back unchanged.
///
/// # Panics
/// If `per_policy` is empty or its rows differ in length.
pub fn mean_over_policies<R: AsRef<[f64]>>(per_policy: &[R]) -> Vec<f64> {
    assert!(!per_policy.is_empty(), "mean_over_policies: no policies");
    let n = per_policy[0].as_ref().len();
    let mut out = vec![0.0; n];
    for (p, row) in per_policy.iter().enumerate() {
        let row = row.as_ref();
        assert_eq!(
            row.len(),
            n,
            "mean_over_policies: policy {p} has {} environments, policy 0 has {n}",
            row.len()
        );
        for (o, x) in out.iter_mut().zip(row) {
            *o += x;
        }
    }
    let k = per_policy.len() as f64;
    for o in &mut out {
        *o /= k;
    }
    out
}

/// The `q`-th percentile (`q` in `[0, 100]`) with linear interpolation, NumPy's default
/// (`np.percentile(xs, q)`, method `"linear"`).
///
/// With the values sorted ascending, `x₍₀₎ ≤ … ≤ x₍ₙ₋₁₎`, the virtual index is
/// `h = (n − 1)·q/100`, `j = ⌊h⌋`, `γ = h − j`, and the result is
/// `x₍ⱼ₎ + γ·(x₍ⱼ₊₁₎ − x₍ⱼ₎)` (computed from the upper end, `x₍ⱼ₊₁₎ − (1 − γ)·(…)`, when
/// `γ ≥ 0.5`, as NumPy does; `x₍ⱼ₊₁₎` is clamped to `x₍ₙ₋₁₎`). `q = 0` is the minimum and
/// `q = 100` the maximum. Returns `NaN` for an empty slice or when any value is `NaN`.
///
/// # Panics
/// If `q` is not in `[0, 100]`.
pub fn percentile(xs: &[f64], q: f64) -> f64 {
    if xs.is_empty() || xs.iter().any(|x| x.is_nan()) {
        return f64::NAN;
    }
    let mut sorted = xs.to_vec();
    sorted.sort_by(f64::total_cmp);
    percentile_sorted(&sorted, q)
}

/// [`percentile`] on values already sorted ascending and free of `NaN`.
pub(crate) fn percentile_sorted(sorted: &[f64], q: f64) -> f64 {
    assert!(
        (0.0..=100.0).contains(&q),
        "percentile: q = {q} not in [0, 100]"
    );
    let n = sorted.len();
    if n == 0 {
        return f64::NAN;
    }
    let h = (n - 1) as f64 * (q / 100.0);
    let j = h.floor();
    let gamma = h - j;
    let j = j as usize;
    let a = sorted[j];
    let b = sorted[(j + 1).min(n - 1)];
    let d = b - a;
    if gamma >= 0.5 {
        b - d * (1.0 - gamma)
    } else {
        a + d * gamma
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_mae() {
        assert_eq!(mean(&[1.0, 2.0, 6.0]), 3.0);
        assert!(mean(&[]).is_nan());
        assert_eq!(mae(&[1.0, -1.0, 3.0], &[0.0, 1.0, 3.0]), 1.0);
        assert!(mae(&[], &[]).is_nan());
    }

    #[test]
    #[should_panic(expected = "mae")]
    fn mae_length_mismatch_panics() {
        mae(&[1.0], &[1.0, 2.0]);
    }

    #[test]
    fn paired_differences() {
        assert_eq!(paired_diff(&[3.0, 1.0], &[1.0, 1.5]), vec![2.0, -0.5]);
    }

    #[test]
    fn policy_means_are_elementwise() {
        let rows = [
            vec![1.0, 0.0, 1.0],
            vec![0.0, 0.0, 1.0],
            vec![1.0, 0.0, 0.0],
        ];
        let m = mean_over_policies(&rows);
        assert_eq!(m.len(), 3);
        assert!((m[0] - 2.0 / 3.0).abs() < 1e-15);
        assert_eq!(m[1], 0.0);
        assert!((m[2] - 2.0 / 3.0).abs() < 1e-15);
        assert_eq!(mean_over_policies(&[[0.25, 0.5]]), vec![0.25, 0.5]);
    }

    #[test]
    fn percentile_matches_numpy_linear() {
        // np.percentile([1, 2, 3, 4], [0, 25, 50, 75, 100, 2.5, 97.5])
        //   -> [1., 1.75, 2.5, 3.25, 4., 1.075, 3.925]
        let xs = [4.0, 1.0, 3.0, 2.0];
        let cases = [
            (0.0, 1.0),
            (25.0, 1.75),
            (50.0, 2.5),
            (75.0, 3.25),
            (100.0, 4.0),
            (2.5, 1.075),
            (97.5, 3.925),
        ];
        for (q, want) in cases {
            let got = percentile(&xs, q);
            assert!((got - want).abs() < 1e-12, "q={q}: {got} vs {want}");
        }
        // np.percentile([0, 10], 33) -> 3.3 ; single value -> itself.
        assert!((percentile(&[10.0, 0.0], 33.0) - 3.3).abs() < 1e-12);
        assert_eq!(percentile(&[7.0], 2.5), 7.0);
        assert!(percentile(&[], 50.0).is_nan());
        assert!(percentile(&[1.0, f64::NAN], 50.0).is_nan());
    }

    #[test]
    fn percentile_is_exact_on_constant_data() {
        // The upper-end form keeps interpolation between equal values exact.
        let xs = [0.1; 9];
        for q in [0.0, 2.5, 50.0, 97.5, 100.0] {
            assert_eq!(percentile(&xs, q), 0.1);
        }
    }

    #[test]
    #[should_panic(expected = "not in [0, 100]")]
    fn percentile_rejects_fractions_above_100() {
        percentile(&[1.0, 2.0], 150.0);
    }
}
