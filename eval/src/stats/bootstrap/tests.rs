use super::*;
use crate::stats::percentile;

/// The study's stratum layout: 4 domains × 30 environments, in protocol row order.
fn study_strata() -> Vec<usize> {
    (0..4).flat_map(|d| std::iter::repeat_n(d, 30)).collect()
}

#[test]
fn two_environments_give_the_binomial_distribution() {
    // Values 0 and 1: a resample mean is 0, 1/2 or 1 with probabilities 1/4, 1/2, 1/4.
    let b = 40_000;
    let plan = BootstrapPlan::new(&[0, 0], b, 7);
    let dist = plan.resampled_means(&[0.0, 1.0]);
    let count = |v: f64| dist.iter().filter(|&&m| m == v).count() as f64;
    let (c0, c_half, c1) = (count(0.0), count(0.5), count(1.0));
    assert_eq!(c0 + c_half + c1, b as f64, "only 0, 1/2, 1 can occur");
    for (c, p) in [(c0, 0.25), (c_half, 0.5), (c1, 0.25)] {
        let sd = (b as f64 * p * (1.0 - p)).sqrt();
        assert!(
            (c - b as f64 * p).abs() < 5.0 * sd,
            "count {c} vs expected {}",
            b as f64 * p
        );
    }
    // 2.5 % and 97.5 % fall inside the point masses at 0 and 1.
    let e = plan.mean_ci(&[0.0, 1.0], 0.95);
    assert_eq!((e.point, e.lo, e.hi), (0.5, 0.0, 1.0));
    // The central 40 % (30th to 70th percentile) lies inside the mass at 1/2.
    let e = plan.mean_ci(&[0.0, 1.0], 0.4);
    assert_eq!((e.lo, e.hi), (0.5, 0.5));
}

#[test]
fn constant_difference_has_zero_width() {
    let plan = BootstrapPlan::study(&study_strata());
    let b: Vec<f64> = (0..120).map(|e| [0.0, 0.5, 1.0][e % 3]).collect();
    let a: Vec<f64> = b.iter().map(|x| x + 0.25).collect();
    let e = plan.diff_ci(&a, &b, 0.95);
    assert_eq!((e.point, e.lo, e.hi), (0.25, 0.25, 0.25));
    let z = plan.diff_ci(&a, &a, 0.95);
    assert_eq!((z.point, z.lo, z.hi), (0.0, 0.0, 0.0));
}

#[test]
fn draws_stay_within_their_stratum() {
    // Interleaved, unequal strata with non-contiguous ids.
    let strata: Vec<usize> = (0..23).map(|e| [5, 2, 9][e % 3]).collect();
    let plan = BootstrapPlan::new(&strata, 300, 1);
    let mut ids = strata.clone();
    ids.sort_unstable();
    for r in 0..plan.n_resamples() {
        let row = plan.resample(r);
        assert_eq!(row.len(), strata.len());
        // Slot i belongs to the i-th stratum in ascending id; its draw must be from there.
        for (slot, &e) in row.iter().enumerate() {
            assert_eq!(
                strata[e], ids[slot],
                "resample {r} slot {slot} drew env {e}"
            );
        }
    }
}

#[test]
fn every_environment_is_drawn_at_its_rate() {
    // Each environment appears once per resample on average (E = B · n_k · 1/n_k).
    let strata = study_strata();
    let plan = BootstrapPlan::study(&strata);
    let mut hits = [0usize; 120];
    for r in 0..plan.n_resamples() {
        for &e in plan.resample(r) {
            hits[e] += 1;
        }
    }
    // Binomial(2000 · 30, 1/30) per environment: sd ≈ 44.0; allow 5 sd.
    for (e, &h) in hits.iter().enumerate() {
        assert!((h as f64 - 2000.0).abs() < 220.0, "env {e} drawn {h} times");
    }
}

#[test]
fn same_seed_same_intervals_other_seed_other_draws() {
    let strata = study_strata();
    let values: Vec<f64> = (0..120).map(|e| ((e * 7919) % 13) as f64 / 13.0).collect();
    let p1 = BootstrapPlan::study(&strata);
    let p2 = BootstrapPlan::study(&strata);
    assert_eq!(p1, p2);
    let (e1, e2) = (p1.mean_ci(&values, 0.95), p2.mean_ci(&values, 0.95));
    assert_eq!(e1.lo.to_bits(), e2.lo.to_bits());
    assert_eq!(e1.hi.to_bits(), e2.hi.to_bits());
    let p3 = BootstrapPlan::new(&strata, STUDY_RESAMPLES, STUDY_BOOTSTRAP_SEED + 1);
    assert_ne!(p1.resample(0), p3.resample(0));
    assert_eq!(p3.seed(), STUDY_BOOTSTRAP_SEED + 1);
}

#[test]
fn contrasts_are_paired_on_the_same_draws() {
    let strata = study_strata();
    let plan = BootstrapPlan::study(&strata);
    let a: Vec<f64> = (0..120).map(|e| (e % 4 == 0) as u8 as f64).collect();
    let b: Vec<f64> = (0..120).map(|e| (e % 5 == 0) as u8 as f64).collect();
    let (ma, mb) = (plan.resampled_means(&a), plan.resampled_means(&b));
    let md = plan.resampled_means(&paired_diff(&a, &b));
    for r in 0..plan.n_resamples() {
        assert!((ma[r] - mb[r] - md[r]).abs() < 1e-12);
    }
}

#[test]
fn single_domain_plan_shares_the_pooled_plans_draws() {
    // The ID stratum (id 0) is drawn identically whether or not other domains are present.
    let pooled = BootstrapPlan::study(&study_strata());
    let id_only = BootstrapPlan::study(&[0; 30]);
    for r in [0, 1, 999, 1999] {
        assert_eq!(&pooled.resample(r)[..30], id_only.resample(r));
    }
}

#[test]
fn unequal_strata_are_weighted_by_size() {
    // Strata of sizes 1 and 3, constant within stratum: every resample has the same
    // composition, so the pooled mean is always (1·0 + 3·1)/4.
    let plan = BootstrapPlan::new(&[0, 1, 1, 1], 500, 3);
    let e = plan.mean_ci(&[0.0, 1.0, 1.0, 1.0], 0.95);
    assert_eq!((e.point, e.lo, e.hi), (0.75, 0.75, 0.75));
}

#[test]
fn interval_uses_the_exact_tail_percentiles() {
    let plan = BootstrapPlan::new(&[0; 17], 2000, 11);
    let values: Vec<f64> = (0..17).map(|e| (e as f64).sqrt()).collect();
    let dist = plan.resampled_means(&values);
    let e = plan.mean_ci(&values, 0.95);
    assert_eq!(e.lo.to_bits(), percentile(&dist, 2.5).to_bits());
    assert_eq!(e.hi.to_bits(), percentile(&dist, 97.5).to_bits());
    let e90 = plan.mean_ci(&values, 0.9);
    assert_eq!(e90.lo.to_bits(), percentile(&dist, 5.0).to_bits());
    assert!(e.lo <= e90.lo && e90.hi <= e.hi);
}

#[test]
fn normal_data_interval_matches_the_normal_approximation() {
    // For n = 400 standard normals the 95 % percentile interval is ≈ x̄ ± 1.96·s/√n.
    let mut rng = Rng::for_purpose(5, "test/normal");
    let xs: Vec<f64> = (0..400).map(|_| rng.normal(2.0, 3.0)).collect();
    let m = mean(&xs);
    let s = (xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / 399.0).sqrt();
    let half = 1.96 * s / 20.0;
    let e = BootstrapPlan::study(&[0; 400]).mean_ci(&xs, 0.95);
    assert!(e.contains(m));
    for got in [m - e.lo, e.hi - m] {
        assert!(
            (got / half - 1.0).abs() < 0.15,
            "half width {got} vs {half}"
        );
    }
}

#[test]
fn ratio_of_sums() {
    let plan = BootstrapPlan::new(&[0; 12], 1000, 2);
    let num: Vec<f64> = (0..12).map(|e| e as f64 * 0.1).collect();
    // Constant denominators: the ratio is the mean of num / 2.
    let e = plan.ratio_ci(&num, &[2.0; 12], 0.95);
    let halves: Vec<f64> = num.iter().map(|x| x / 2.0).collect();
    let m = plan.mean_ci(&halves, 0.95);
    for (x, y) in [(e.point, m.point), (e.lo, m.lo), (e.hi, m.hi)] {
        assert!((x - y).abs() < 1e-12);
    }
    // Units counted per environment: environments with no defined unit add nothing.
    let e = plan.ratio_ci(
        &[1.5, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        &[2.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        0.95,
    );
    assert!((e.point - 2.0 / 3.0).abs() < 1e-15);
    assert!(e.lo >= 0.5 && e.hi <= 0.75 + 1e-15);
    let none = plan.ratio_ci(&[0.0; 12], &[0.0; 12], 0.95);
    assert!(none.point.is_nan() && none.lo.is_nan());
}

#[test]
fn nan_values_give_nan_estimates() {
    let plan = BootstrapPlan::new(&[0; 3], 50, 0);
    let e = plan.mean_ci(&[1.0, f64::NAN, 0.0], 0.95);
    assert!(e.point.is_nan() && e.lo.is_nan() && e.hi.is_nan());
}

#[test]
#[should_panic(expected = "3 values for 4 environments")]
fn wrong_length_panics() {
    BootstrapPlan::new(&[0; 4], 10, 0).mean_ci(&[0.0; 3], 0.95);
}

#[test]
fn estimate_scaling_keeps_order() {
    let e = Estimate {
        point: 0.2,
        lo: 0.067,
        hi: 0.334,
    };
    let p = e.scaled(100.0);
    assert!((p.point - 20.0).abs() < 1e-12 && p.lo < p.hi);
    let n = e.scaled(-1.0);
    assert_eq!((n.lo, n.point, n.hi), (-0.334, -0.2, -0.067));
    assert!((e.width() - 0.267).abs() < 1e-15);
}

/// Issue 23: the GEMM of the count matrix equals the loop over draws exactly on the study's
/// plan for 0/1 outcomes and their paired differences (exact integer sums), and to the last
/// bits for real values.
#[test]
fn gemm_bootstrap_equals_the_loop_on_the_studys_plan() {
    let plan = BootstrapPlan::study(&study_strata());
    let mut rng = vtlift_rng::Rng::for_purpose(7, "gemm");
    let cols: Vec<Vec<f64>> = (0..34)
        .map(|_| (0..120).map(|_| rng.below(2) as f64).collect())
        .collect();
    let refs: Vec<&[f64]> = cols.iter().map(|c| c.as_slice()).collect();
    let all = plan.resampled_means_of(&refs);
    for (j, c) in cols.iter().enumerate() {
        assert_eq!(all[j], plan.resampled_means_loop(c), "column {j}");
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&plan.resampled_means(c)),
            bits(&plan.resampled_means_loop(c))
        );
    }
    let d = paired_diff(&cols[0], &cols[1]);
    assert_eq!(plan.resampled_means(&d), plan.resampled_means_loop(&d));
    let real: Vec<f64> = (0..120).map(|_| rng.normal(0.3, 1.7)).collect();
    for (g, l) in plan
        .resampled_means(&real)
        .iter()
        .zip(plan.resampled_means_loop(&real))
    {
        assert!((g - l).abs() <= 1e-14 * l.abs().max(1.0), "{g} vs {l}");
    }
    let cis = plan.mean_cis(&refs[..3], 0.95);
    for (k, ci) in cis.iter().enumerate() {
        assert_eq!(*ci, plan.mean_ci(refs[k], 0.95));
    }
}
