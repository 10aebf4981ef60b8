//! Rank correlation (study §V-C: "Spearman correlation with its defined fraction").

/// Average ranks, 1-based: the `i`-th smallest value gets rank `i + 1`, and a run of `t`
/// tied values occupying positions `p, …, p + t − 1` all get the mean `(p + (p + t − 1))/2 + 1`
/// (SciPy's `rankdata(method="average")`). Ties are exact `f64` equality; `NaN` values are
/// ordered last by [`f64::total_cmp`] and should be filtered out first.
pub fn average_ranks(xs: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..xs.len()).collect();
    order.sort_by(|&i, &j| xs[i].total_cmp(&xs[j]));
    let mut ranks = vec![0.0; xs.len()];
    let mut start = 0;
    while start < order.len() {
        let mut end = start + 1;
        while end < order.len() && xs[order[end]] == xs[order[start]] {
            end += 1;
        }
        // Positions start..end (0-based) share rank mean(start+1 ..= end).
        let rank = (start + 1 + end) as f64 / 2.0;
        for &i in &order[start..end] {
            ranks[i] = rank;
        }
        start = end;
    }
    ranks
}

/// Pearson correlation `Σ(x−x̄)(y−ȳ) / √(Σ(x−x̄)² Σ(y−ȳ)²)`, clamped to `[−1, 1]`.
///
/// `None` (undefined) when there are fewer than two pairs, when either side has zero
/// variance (is constant), or when any value is not finite.
///
/// # Panics
/// If the slices have different lengths.
pub fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    assert_eq!(
        x.len(),
        y.len(),
        "pearson: {} vs {} values",
        x.len(),
        y.len()
    );
    let n = x.len();
    if n < 2 || x.iter().chain(y).any(|v| !v.is_finite()) {
        return None;
    }
    let mx = x.iter().sum::<f64>() / n as f64;
    let my = y.iter().sum::<f64>() / n as f64;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        let (dx, dy) = (a - mx, b - my);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    if sxx == 0.0 || syy == 0.0 {
        return None;
    }
    Some((sxy / (sxx * syy).sqrt()).clamp(-1.0, 1.0))
}

/// Spearman rank correlation: the [`pearson`] correlation of the [`average_ranks`] of `x`
/// and `y` (ties get average ranks; equal to SciPy's `spearmanr`).
///
/// `None` when it is undefined: fewer than two pairs, a constant side (all ranks tie, e.g.
/// a persistence predictor that assigns every candidate the same forecast), or a value that
/// is not finite. Callers report the *defined fraction* of such correlations next to their
/// mean.
///
/// # Panics
/// If the slices have different lengths.
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    assert_eq!(
        x.len(),
        y.len(),
        "spearman: {} vs {} values",
        x.len(),
        y.len()
    );
    if x.iter().chain(y).any(|v| !v.is_finite()) {
        return None;
    }
    pearson(&average_ranks(x), &average_ranks(y))
}

/// The mean of the defined entries of a list of possibly undefined statistics (e.g. one
/// [`spearman`] correlation per prefix state), with how many were defined.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefinedMean {
    /// Mean over the `Some` entries; `NaN` when none is defined.
    pub mean: f64,
    /// Number of `Some` entries.
    pub defined: usize,
    /// Number of entries.
    pub total: usize,
}

impl DefinedMean {
    /// `defined / total` (the study's "defined fraction"); `NaN` for an empty list.
    pub fn fraction(&self) -> f64 {
        if self.total == 0 {
            f64::NAN
        } else {
            self.defined as f64 / self.total as f64
        }
    }
}

/// Summarise possibly undefined statistics: mean over the defined ones and their count.
pub fn mean_defined(values: &[Option<f64>]) -> DefinedMean {
    let defined: Vec<f64> = values.iter().flatten().copied().collect();
    DefinedMean {
        mean: super::mean(&defined),
        defined: defined.len(),
        total: values.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn ranks_average_ties() {
        assert_eq!(
            average_ranks(&[10.0, 20.0, 20.0, 5.0]),
            vec![2.0, 3.5, 3.5, 1.0]
        );
        assert_eq!(average_ranks(&[1.0, 1.0, 1.0]), vec![2.0, 2.0, 2.0]);
        assert_eq!(average_ranks(&[]), Vec::<f64>::new());
        // -0.0 == 0.0 counts as a tie.
        assert_eq!(average_ranks(&[0.0, -0.0, -1.0]), vec![2.5, 2.5, 1.0]);
    }

    #[test]
    fn spearman_hand_computed_with_ties() {
        // x ranks (1, 2.5, 2.5, 4), y ranks (1, 3, 2, 4): ρ = 4.5 / √(4.5 · 5).
        let r = spearman(&[1.0, 2.0, 2.0, 3.0], &[1.0, 3.0, 2.0, 4.0]).unwrap();
        assert!(close(r, 4.5 / 22.5f64.sqrt()), "{r}"); // 0.9486832980505138
                                                        // y ranks (1, 2, 3.5, 5, 3.5): ρ = 8 / √(10 · 9.5).
        let r = spearman(&[10.0, 20.0, 30.0, 40.0, 50.0], &[5.0, 6.0, 7.0, 8.0, 7.0]).unwrap();
        assert!(close(r, 8.0 / 95.0f64.sqrt()), "{r}"); // 0.8207826816681233
    }

    #[test]
    fn spearman_extremes_and_invariance() {
        assert!(close(
            spearman(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]).unwrap(),
            -1.0
        ));
        let x = [0.3, -1.0, 2.5, 4.0, 0.0];
        let y: Vec<f64> = x.iter().map(|v: &f64| v.exp() * 3.0).collect();
        assert!(close(spearman(&x, &y).unwrap(), 1.0));
    }

    #[test]
    fn undefined_cases_are_none() {
        assert_eq!(spearman(&[1.0, 2.0, 3.0], &[0.5, 0.5, 0.5]), None);
        assert_eq!(
            spearman(&[4.0; 9], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]),
            None
        );
        assert_eq!(spearman(&[1.0], &[2.0]), None);
        assert_eq!(spearman(&[], &[]), None);
        assert_eq!(spearman(&[1.0, f64::NAN], &[1.0, 2.0]), None);
        assert_eq!(pearson(&[1.0, 1.0], &[1.0, 2.0]), None);
    }

    #[test]
    fn pearson_hand_computed() {
        // dx = (−1, 0, 1), dy = (−2, 1, 1): ρ = 3 / √(2 · 6).
        let r = pearson(&[1.0, 2.0, 3.0], &[0.0, 3.0, 3.0]).unwrap();
        assert!(close(r, 3.0 / 12.0f64.sqrt()));
    }

    #[test]
    fn defined_fraction() {
        let d = mean_defined(&[Some(0.5), None, Some(1.0)]);
        assert_eq!((d.mean, d.defined, d.total), (0.75, 2, 3));
        assert!(close(d.fraction(), 2.0 / 3.0));
        let none = mean_defined(&[None, None]);
        assert!(none.mean.is_nan() && none.fraction() == 0.0);
        assert!(mean_defined(&[]).fraction().is_nan());
    }

    #[test]
    #[should_panic(expected = "spearman")]
    fn length_mismatch_panics() {
        spearman(&[1.0, 2.0], &[1.0]);
    }
}
