//! Statistics for the study's tables and figures.
//!
//! Everything here is deterministic: the same inputs and seed give bit-identical outputs on
//! every machine (no threads, no time, sums in a fixed order).
//!
//! * [`BootstrapPlan`]: the paired environment bootstrap of study §V-A (2,000 resamples,
//!   seed 20,401,010, the same draws for every method, stratified by domain for pooled
//!   numbers), giving percentile intervals for means ([`BootstrapPlan::mean_ci`]), paired
//!   contrasts ([`BootstrapPlan::diff_ci`]) and ratios of sums ([`BootstrapPlan::ratio_ci`]).
//! * [`spearman`]: rank correlation with average ranks for ties; `None` when undefined;
//!   [`mean_defined`] reports the mean of the defined ones with their fraction.
//! * [`conformal_rank`], [`conformal_radius`], [`empirical_coverage`],
//!   [`empirical_joint_coverage`]: split-conformal radii with the corrected rank
//!   ⌈(n+1)(1−δ)⌉ (study §V-B).
//! * [`mean`], [`mae`], [`percentile`], [`paired_diff`], [`mean_over_policies`]: helpers.
//!
//! # The unit of resampling
//!
//! The bootstrap resamples *environments*, the study's independent units. Whatever is
//! repeated within an environment (the three training-seed policies of a learned method;
//! the prefixes, branches, horizons and model seeds of the branch diagnostic) is averaged
//! by the caller into one value per environment **before** the bootstrap, and is therefore
//! kept together in every resample. [`mean_over_policies`] does the seed averaging. The
//! intervals thus condition on the fitted policies; training-seed variation is reported
//! separately.
//!
//! ```
//! use vtlift_eval::stats::{mean_over_policies, BootstrapPlan};
//! // 4 environments in one domain; a learned method with 3 seed policies and a baseline.
//! let seeds = [vec![1.0, 0.0, 1.0, 1.0], vec![1.0, 0.0, 0.0, 1.0], vec![1.0, 1.0, 0.0, 1.0]];
//! let learned = mean_over_policies(&seeds);
//! let baseline = [0.0, 0.0, 1.0, 1.0];
//! let plan = BootstrapPlan::study(&[0, 0, 0, 0]);
//! let contrast = plan.diff_ci(&learned, &baseline, 0.95);
//! assert!((contrast.point - 1.0 / 6.0).abs() < 1e-12);
//! assert!(contrast.lo <= contrast.point && contrast.point <= contrast.hi);
//! ```

pub mod bootstrap;
pub mod conformal;
pub mod describe;
pub mod rank;

pub use bootstrap::{BootstrapPlan, Estimate, STUDY_BOOTSTRAP_SEED, STUDY_RESAMPLES};
pub use conformal::{
    conformal_radius, conformal_rank, empirical_coverage, empirical_joint_coverage,
};
pub use describe::{mae, mean, mean_over_policies, paired_diff, percentile};
pub use rank::{average_ranks, mean_defined, pearson, spearman, DefinedMean};
