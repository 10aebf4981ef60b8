//! Split-conformal radii and empirical coverage (study §V-B).
//!
//! Given `n` calibration scores (nonconformity: larger is worse; the study's force score is
//! the positive peak underprediction `max_j [p_j − p̂_j]₊` maximised over fingers, its
//! height score the absolute error, both as episode maxima) and a miscoverage allowance `δ`,
//! the radius is the `k`-th smallest score with the finite-sample corrected rank
//!
//! ```text
//! k = ⌈(n + 1)(1 − δ)⌉.
//! ```
//!
//! For an exchangeable new score `S`, `P(S ≤ radius) ≥ 1 − δ` (and `= k/(n+1)` without
//! ties). When `k > n` no calibration score is large enough and the radius is `+∞`: every
//! prediction is covered, trivially.
//!
//! Joint coverage of `m` quantities at nominal `1 − α` splits the allowance by the union
//! bound, `δ = α/m` per quantity; the study has force and height, `α = 0.1`, so `δ = 0.05`
//! and, with its 48 calibration episodes, `k = ⌈49 · 0.95⌉ = 47`. Coverage on shifted test
//! domains is only empirical ([`empirical_coverage`], [`empirical_joint_coverage`]).

/// The corrected rank `⌈(n+1)(1−δ)⌉` (1-based), or `None` when it exceeds `n` (also for
/// `n = 0`). The ceiling forgives `1e-9` of floating-point error, so that e.g.
/// `n = 19, δ = 0.05` gives exactly 19 although `20 · (1 − 0.05)` is not exactly 19 in
/// binary; the rank is at least 1.
///
/// # Panics
/// If `miscoverage` is not in `(0, 1)`.
pub fn conformal_rank(n: usize, miscoverage: f64) -> Option<usize> {
    assert!(
        miscoverage > 0.0 && miscoverage < 1.0,
        "conformal: miscoverage {miscoverage} not in (0, 1)"
    );
    let x = (n as f64 + 1.0) * (1.0 - miscoverage);
    let k = ((x - 1e-9).ceil() as usize).max(1);
    (k <= n).then_some(k)
}

/// The split-conformal radius: the [`conformal_rank`]-th smallest of the calibration
/// `scores`, `+∞` when that rank exceeds `n`, and `NaN` if any score is `NaN`.
///
/// # Panics
/// If `miscoverage` is not in `(0, 1)`.
pub fn conformal_radius(scores: &[f64], miscoverage: f64) -> f64 {
    let Some(k) = conformal_rank(scores.len(), miscoverage) else {
        return f64::INFINITY;
    };
    if scores.iter().any(|s| s.is_nan()) {
        return f64::NAN;
    }
    let mut sorted = scores.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted[k - 1]
}

/// Fraction of `scores` with `score ≤ radius` (ties are covered, `NaN` scores are not);
/// `NaN` for an empty slice.
pub fn empirical_coverage(scores: &[f64], radius: f64) -> f64 {
    if scores.is_empty() {
        return f64::NAN;
    }
    scores.iter().filter(|&&s| s <= radius).count() as f64 / scores.len() as f64
}

/// Fraction of units covered in **every** quantity: unit `i` counts when
/// `scores[q][i] ≤ radii[q]` for all quantities `q`. `NaN` when there are no units.
///
/// # Panics
/// If `scores` and `radii` differ in length, there are no quantities, or the quantities
/// have different numbers of units.
pub fn empirical_joint_coverage<S: AsRef<[f64]>>(scores: &[S], radii: &[f64]) -> f64 {
    assert_eq!(
        scores.len(),
        radii.len(),
        "joint coverage: {} score lists, {} radii",
        scores.len(),
        radii.len()
    );
    assert!(!scores.is_empty(), "joint coverage: no quantities");
    let n = scores[0].as_ref().len();
    for (q, s) in scores.iter().enumerate() {
        assert_eq!(
            s.as_ref().len(),
            n,
            "joint coverage: quantity {q} has {} units, quantity 0 has {n}",
            s.as_ref().len()
        );
    }
    if n == 0 {
        return f64::NAN;
    }
    let covered = (0..n)
        .filter(|&i| scores.iter().zip(radii).all(|(s, &r)| s.as_ref()[i] <= r))
        .count();
    covered as f64 / n as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use vtlift_rng::Rng;

    #[test]
    fn study_rank_on_48_scores() {
        assert_eq!(conformal_rank(48, 0.05), Some(47)); // ⌈49 · 0.95⌉ = ⌈46.55⌉
                                                        // Shuffled 1..=48: the 47th smallest is 47.
        let mut scores: Vec<f64> = (1..=48).map(f64::from).collect();
        Rng::for_purpose(1, "test/shuffle").shuffle(&mut scores);
        assert_eq!(conformal_radius(&scores, 0.05), 47.0);
    }

    #[test]
    fn integer_products_are_not_rounded_up() {
        assert_eq!(conformal_rank(19, 0.05), Some(19)); // 20 · 0.95 = 19
        assert_eq!(conformal_rank(9, 0.1), Some(9)); // 10 · 0.9 = 9
        assert_eq!(conformal_rank(99, 0.1), Some(90)); // 100 · 0.9 = 90
        assert_eq!(conformal_rank(3, 0.9), Some(1)); // ⌈0.4⌉ = 1
    }

    #[test]
    fn too_few_scores_give_infinity() {
        assert_eq!(conformal_rank(18, 0.05), None); // ⌈18.05⌉ = 19 > 18
        assert_eq!(conformal_radius(&[0.1; 18], 0.05), f64::INFINITY);
        assert_eq!(conformal_radius(&[], 0.05), f64::INFINITY);
        assert_eq!(empirical_coverage(&[1e300, 0.0], f64::INFINITY), 1.0);
    }

    #[test]
    fn coverage_counts_ties_and_not_nan() {
        assert_eq!(empirical_coverage(&[0.1, 0.2, 0.3, 0.4], 0.3), 0.75);
        assert_eq!(empirical_coverage(&[f64::NAN, 0.0], 1.0), 0.5);
        assert!(empirical_coverage(&[], 1.0).is_nan());
        assert!(conformal_radius(&[f64::NAN; 48], 0.05).is_nan());
    }

    #[test]
    fn joint_coverage_requires_every_quantity() {
        let force = [0.1, 0.5, 0.2, 0.9];
        let height = [0.01, 0.01, 0.05, 0.01];
        // Unit 1 fails force, unit 2 fails height, unit 3 fails force.
        let c = empirical_joint_coverage(&[&force[..], &height[..]], &[0.4, 0.02]);
        assert_eq!(c, 0.25);
        assert_eq!(empirical_joint_coverage(&[force], &[0.5]), 0.75);
    }

    #[test]
    fn exchangeable_coverage_is_k_over_n_plus_one() {
        // With continuous i.i.d. scores, P(new ≤ radius) = k/(n+1) = 47/49 exactly.
        let mut rng = Rng::for_purpose(2, "test/conformal");
        let trials = 20_000;
        let mut hits = 0usize;
        for _ in 0..trials {
            let cal: Vec<f64> = (0..48).map(|_| rng.next_f64()).collect();
            let r = conformal_radius(&cal, 0.05);
            hits += (rng.next_f64() <= r) as usize;
        }
        let p = 47.0 / 49.0;
        let sd = (p * (1.0 - p) / trials as f64).sqrt();
        let got = hits as f64 / trials as f64;
        assert!((got - p).abs() < 5.0 * sd, "coverage {got} vs {p}");
    }

    #[test]
    #[should_panic(expected = "miscoverage")]
    fn miscoverage_must_be_a_fraction() {
        conformal_rank(48, 5.0);
    }
}
