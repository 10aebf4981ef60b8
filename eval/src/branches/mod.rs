//! The executed alternative-action diagnostic (study §V-C, Figure 2; protocol §16).
//!
//! For each branch condition (the study's 12 ID environments) and prefix length
//! t ∈ {44, 78, 112}: reset afresh, replay the first t actions of the common prefix (the
//! FFB collection policy under the protocol's rules, [`replay`]), verifying every observation
//! and simulator state against a reference run (RGB byte-identical, numbers within 1e-7),
//! then execute one of the nine constant five-step candidates around the feedback action
//! ([`candidates`]). Every branch is an independent replay; no snapshot is ever restored.
//! 12 × 3 × 9 = 324 branches ([`execute`]).
//!
//! Predictors ([`predictor::BranchPredictor`]) forecast all nine sequences of a state from
//! its last three pre-branch policy frames; [`metrics`] scores absolute and action-effect
//! errors, terminal-peak rank correlation and local constrained selection; [`summary`]
//! gives 95 % environment-bootstrap intervals; [`output`] writes `branches.csv`,
//! `summary.json`, `figure2.svg` and `comparison.md`.
//!
//! The world models enter through [`predictor::WorldModelForecaster`] (one trained model:
//! modality, seed, open-loop rollout), wrapped raw and anchored by
//! [`predictor::WorldModelPredictor`].
pub mod candidates;
pub mod error;
pub mod evaluate;
pub mod execute;
pub mod metrics;
pub mod models;
pub mod output;
pub mod predictor;
pub mod replay;
pub mod summary;

pub use candidates::{candidate_grid, Candidate, BRANCH_STEPS, CENTRE, N_CANDIDATES};
pub use error::{BranchError, ReplayMismatch, Result};
pub use evaluate::{evaluate, PredictorScores};
pub use execute::{execute_all, BranchData, BranchState, ExecConfig, ExecutedBranch};
pub use models::world_model_predictors;
pub use predictor::{
    persistence_predictors, ActionSequence, BranchContext, BranchPredictor, Forecast, Persistence,
    PredictError, WmModality, WmRollout, WorldModelForecaster, WorldModelPredictor,
};
pub use summary::{summarise_run, Summary};

use std::path::Path;
use std::sync::Arc;
use vtlift_sim::condition::Condition;

/// Executes every branch, evaluates `predictors`, writes the outputs into `out` and returns
/// the summary. Threads: `cfg.threads` (0: all cores) for execution and prediction.
pub fn run_branches(
    conditions: &[Condition],
    cfg: &ExecConfig,
    predictors: &[Arc<dyn BranchPredictor>],
    out: &Path,
) -> Result<Summary> {
    let data = execute_all(conditions, cfg)?;
    let pool = vtlift_models::pool(cfg.threads).map_err(|e| BranchError::Config(e.to_string()))?;
    let scores = pool.install(|| evaluate(&data, predictors))?;
    let summary = summarise_run(&data, &scores, cfg.tolerance);
    output::write_outputs(out, &data, &scores, &summary)?;
    Ok(summary)
}

#[cfg(test)]
mod tests;
