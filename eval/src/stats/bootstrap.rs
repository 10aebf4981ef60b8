//! The paired, stratified environment bootstrap (study §V-A).
//!
//! # Procedure
//!
//! Environments `e = 0..N` carry a stratum id `s(e)` (the domain: ID, geometry OOD, physics
//! OOD, combined OOD). Let `S_k` be the environments of stratum `k`, in environment order,
//! with `n_k = |S_k|`. A [`BootstrapPlan`] draws, **once**, for every resample
//! `r = 0..B` and every stratum `k`, `n_k` environments uniformly with replacement from
//! `S_k`. Every statistic computed from the plan reuses these draws, so all methods and all
//! contrasts see the same resampled environments (the pairing), and a resample never moves
//! an environment across strata.
//!
//! For per-environment values `x_e` the resampled statistic is the mean over all `N`
//! resampled environments,
//!
//! ```text
//! m_r = (1/N) Σ_k Σ_{i<n_k} x_{d(r,k,i)} = Σ_k (n_k/N) · m_{r,k},
//! ```
//!
//! i.e. the pooled mean weights each stratum by its size (equal weights for the study's
//! 4 × 30 design; with unequal sizes, a stratum's weight is its share of environments,
//! exactly as in the plain pooled mean). The point estimate is the plain mean
//! `(1/N) Σ_e x_e`, and the level-`c` interval is the percentile interval
//! `[P_{100(1−c)/2}(m), P_{100(1+c)/2}(m)]` of the `B` resampled means, with [`percentile`]
//! (NumPy's default linear interpolation); the tail percentages are rounded to 1e-9, so
//! `c = 0.95` uses exactly 2.5 and 97.5. A single-domain number uses a plan whose
//! environments all share one stratum.
//!
//! Per-environment values are whatever the caller averaged within an environment first:
//! the three seed policies of a learned method ([`super::mean_over_policies`]), or all
//! prefixes, branches, horizons and model seeds of the branch diagnostic.
//!
//! # Random stream
//!
//! The draws of resample `r` in stratum `k` come from
//! `Rng::from_words(seed, &[DRAW_STREAM, r, k])` (`k` the stratum *id*), as
//! `S_k[rng.index(n_k)]`, `n_k` times. They therefore depend only on
//! `(seed, r, k, S_k)`: an ID-only plan and the pooled plan with the same ID environments
//! and stratum id draw the same ID environments. The stream is vtlift's, not NumPy's
//! `default_rng(20401010)`, so intervals reproduce the study's procedure, not its exact
//! resamples.
//!
//! [`percentile`]: super::percentile

use faer::Mat;
use serde::{Deserialize, Serialize};
use vtlift_rng::Rng;

use super::describe::{mean, paired_diff, percentile_sorted};

/// The study's number of bootstrap resamples (§V-A).
pub const STUDY_RESAMPLES: usize = 2000;
/// The study's bootstrap seed (§V-A, protocol §15).
pub const STUDY_BOOTSTRAP_SEED: u64 = 20_401_010;

/// Purpose word of the draw streams ("bootstra" in ASCII).
const DRAW_STREAM: u64 = 0x626f_6f74_7374_7261;

/// A point estimate with an interval, in the units of the values it was computed from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// The statistic on the observed environments.
    pub point: f64,
    /// Lower interval bound.
    pub lo: f64,
    /// Upper interval bound.
    pub hi: f64,
}

impl Estimate {
    /// All three numbers multiplied by `k` (e.g. `100.0` for percentages); bounds swap when
    /// `k < 0`, so `lo ≤ hi` is kept. Percentile intervals commute with such scaling.
    pub fn scaled(self, k: f64) -> Self {
        let (lo, hi) = if k < 0.0 {
            (self.hi * k, self.lo * k)
        } else {
            (self.lo * k, self.hi * k)
        };
        Estimate {
            point: self.point * k,
            lo,
            hi,
        }
    }

    /// Whether `lo ≤ x ≤ hi`.
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// `hi − lo`.
    pub fn width(&self) -> f64 {
        self.hi - self.lo
    }
}

/// Fixed stratified bootstrap draws over environments, shared by every statistic.
#[derive(Clone, Debug, PartialEq)]
pub struct BootstrapPlan {
    seed: u64,
    n_resamples: usize,
    strata: Vec<usize>,
    /// Row `r` (length `N`) holds resample `r`'s environment indices, stratum by stratum in
    /// ascending stratum id, `n_k` entries each.
    draws: Vec<usize>,
    /// `counts[(r, e)]`: how often resample `r` drew environment `e` (B × N). A resampled
    /// mean is `(counts · x)_r / N`, so every statistic of a plan is one GEMM.
    counts: Mat<f64>,
}

impl BootstrapPlan {
    /// Draw the plan: `strata[e]` is environment `e`'s stratum id (any `usize`; only
    /// equality matters, and strata are visited in ascending id).
    ///
    /// # Panics
    /// If `strata` is empty or `n_resamples == 0`.
    pub fn new(strata: &[usize], n_resamples: usize, seed: u64) -> Self {
        assert!(!strata.is_empty(), "BootstrapPlan: no environments");
        assert!(n_resamples > 0, "BootstrapPlan: zero resamples");
        let mut ids: Vec<usize> = strata.to_vec();
        ids.sort_unstable();
        ids.dedup();
        let members: Vec<(usize, Vec<usize>)> = ids
            .iter()
            .map(|&k| (k, (0..strata.len()).filter(|&e| strata[e] == k).collect()))
            .collect();
        let mut draws = Vec::with_capacity(n_resamples * strata.len());
        for r in 0..n_resamples {
            for (k, envs) in &members {
                let mut rng = Rng::from_words(seed, &[DRAW_STREAM, r as u64, *k as u64]);
                for _ in 0..envs.len() {
                    draws.push(envs[rng.index(envs.len())]);
                }
            }
        }
        let n = strata.len();
        let mut counts = Mat::<f64>::zeros(n_resamples, n);
        for (r, row) in draws.chunks_exact(n).enumerate() {
            for &e in row {
                counts[(r, e)] += 1.0;
            }
        }
        BootstrapPlan {
            seed,
            n_resamples,
            strata: strata.to_vec(),
            draws,
            counts,
        }
    }

    /// The study's plan: [`STUDY_RESAMPLES`] resamples with [`STUDY_BOOTSTRAP_SEED`].
    pub fn study(strata: &[usize]) -> Self {
        Self::new(strata, STUDY_RESAMPLES, STUDY_BOOTSTRAP_SEED)
    }

    /// Number of environments `N`.
    pub fn n_envs(&self) -> usize {
        self.strata.len()
    }

    /// Number of resamples `B`.
    pub fn n_resamples(&self) -> usize {
        self.n_resamples
    }

    /// The seed the plan was drawn with.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Stratum id per environment, as given to [`BootstrapPlan::new`].
    pub fn strata(&self) -> &[usize] {
        &self.strata
    }

    /// The environment indices of resample `r` (length `N`, stratum by stratum in
    /// ascending stratum id).
    ///
    /// # Panics
    /// If `r >= n_resamples()`.
    pub fn resample(&self, r: usize) -> &[usize] {
        assert!(r < self.n_resamples, "resample {r} of {}", self.n_resamples);
        let n = self.n_envs();
        &self.draws[r * n..(r + 1) * n]
    }

    /// The bootstrap distribution of the mean: `m_r` for every resample, in resample order.
    ///
    /// # Panics
    /// If `values.len() != n_envs()`.
    pub fn resampled_means(&self, values: &[f64]) -> Vec<f64> {
        self.resampled_means_of(&[values]).remove(0)
    }

    /// The bootstrap distributions of several value columns at once (each `n_envs()` long):
    /// `out[j][r]` is resample `r`'s mean of column `j`, all from one GEMM of the count matrix
    /// against the (environments × columns) value matrix. For values that are small integers
    /// (0/1 outcomes and their paired differences) every sum is exact, so the numbers equal
    /// [`BootstrapPlan::resampled_means_loop`]'s bit for bit; for other values the last bit
    /// may differ (another summation order). A non-finite value makes every resampled mean of
    /// its column non-finite (`0 · NaN` is NaN).
    ///
    /// # Panics
    /// If a column's length is not `n_envs()`.
    pub fn resampled_means_of(&self, columns: &[&[f64]]) -> Vec<Vec<f64>> {
        let n = self.n_envs() as f64;
        let sums = self.resampled_sums(columns);
        (0..columns.len())
            .map(|j| (0..self.n_resamples).map(|r| sums[(r, j)] / n).collect())
            .collect()
    }

    /// Per resample and column, the sum over the drawn environments (B × columns): the
    /// count matrix times the (environments × columns) value matrix.
    fn resampled_sums(&self, columns: &[&[f64]]) -> Mat<f64> {
        for c in columns {
            self.check_len("values", c);
        }
        let v = Mat::<f64>::from_fn(self.n_envs(), columns.len(), |e, j| columns[j][e]);
        let mut sums = Mat::<f64>::zeros(self.n_resamples, columns.len());
        faer::linalg::matmul::matmul(
            sums.as_mut(),
            faer::Accum::Replace,
            self.counts.as_ref(),
            v.as_ref(),
            1.0,
            faer::Par::Seq,
        );
        sums
    }

    /// The reference for [`BootstrapPlan::resampled_means`]: the loop over each resample's
    /// draws (kept for the tests and the statistics benchmark).
    pub fn resampled_means_loop(&self, values: &[f64]) -> Vec<f64> {
        self.check_len("values", values);
        let n = self.n_envs() as f64;
        self.draws
            .chunks_exact(self.n_envs())
            .map(|row| row.iter().map(|&e| values[e]).sum::<f64>() / n)
            .collect()
    }

    /// [`BootstrapPlan::mean_ci`] of several columns from one GEMM.
    pub fn mean_cis(&self, columns: &[&[f64]], level: f64) -> Vec<Estimate> {
        self.resampled_means_of(columns)
            .into_iter()
            .zip(columns)
            .map(|(dist, c)| interval(mean(c), dist, level))
            .collect()
    }

    /// Mean over environments with its percentile interval at `level` (e.g. `0.95`).
    /// Any `NaN` value makes all three numbers `NaN`; values should be finite.
    ///
    /// # Panics
    /// If `values.len() != n_envs()` or `level` is not in `(0, 1)`.
    pub fn mean_ci(&self, values: &[f64], level: f64) -> Estimate {
        let point = mean(values);
        let dist = self.resampled_means(values);
        interval(point, dist, level)
    }

    /// Paired contrast `mean(a − b)` with its interval: per resample, the mean of `a_e − b_e`
    /// over the same drawn environments.
    ///
    /// # Panics
    /// If either slice's length is not `n_envs()`, or `level` is not in `(0, 1)`.
    pub fn diff_ci(&self, a: &[f64], b: &[f64], level: f64) -> Estimate {
        self.check_len("a", a);
        self.check_len("b", b);
        self.mean_ci(&paired_diff(a, b), level)
    }

    /// Ratio of sums `Σ num_e / Σ den_e` with its interval, for statistics pooled over units
    /// whose number varies by environment (e.g. a mean over the *defined* rank correlations:
    /// `num_e` = sum of defined correlations in `e`, `den_e` = their count). Per resample the
    /// ratio uses the drawn environments' sums. Resamples with `Σ den = 0` are undefined and
    /// left out of the interval; if all are, or `Σ den_e = 0` on the observed data, the
    /// corresponding numbers are `NaN`.
    ///
    /// # Panics
    /// If either slice's length is not `n_envs()`, or `level` is not in `(0, 1)`.
    pub fn ratio_ci(&self, num: &[f64], den: &[f64], level: f64) -> Estimate {
        self.check_len("num", num);
        self.check_len("den", den);
        let ratio = |s: f64, c: f64| if c == 0.0 { f64::NAN } else { s / c };
        let point = ratio(num.iter().sum(), den.iter().sum());
        let sums = self.resampled_sums(&[num, den]);
        let dist: Vec<f64> = (0..self.n_resamples)
            .map(|r| ratio(sums[(r, 0)], sums[(r, 1)]))
            .filter(|m| !m.is_nan())
            .collect();
        if point.is_nan() {
            return Estimate {
                point,
                lo: f64::NAN,
                hi: f64::NAN,
            };
        }
        interval(point, dist, level)
    }

    fn check_len(&self, what: &str, xs: &[f64]) {
        assert_eq!(
            xs.len(),
            self.n_envs(),
            "bootstrap: {what} has {} values for {} environments",
            xs.len(),
            self.n_envs()
        );
    }
}

/// Percentile interval of a bootstrap distribution (see the module docs).
fn interval(point: f64, mut dist: Vec<f64>, level: f64) -> Estimate {
    assert!(
        level > 0.0 && level < 1.0,
        "bootstrap: level {level} not in (0, 1)"
    );
    if point.is_nan() || dist.is_empty() || dist.iter().any(|m| m.is_nan()) {
        return Estimate {
            point,
            lo: f64::NAN,
            hi: f64::NAN,
        };
    }
    dist.sort_by(f64::total_cmp);
    let q_lo = (50.0 * (1.0 - level) * 1e9).round() / 1e9;
    Estimate {
        point,
        lo: percentile_sorted(&dist, q_lo),
        hi: percentile_sorted(&dist, 100.0 - q_lo),
    }
}

#[cfg(test)]
mod tests;
