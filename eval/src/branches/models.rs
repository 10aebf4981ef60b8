//! World-model predictors from a directory of checkpoints (`--models DIR`).
//!
//! Hook: the trained models are not wired in yet. An implementation of
//! [`super::WorldModelForecaster`] per checkpoint (modality, seed, open-loop rollout of the
//! nine five-step candidates from the three pre-branch frames) goes here; each one becomes a
//! raw and an anchored predictor through [`super::WorldModelPredictor::both`].
use super::error::{BranchError, Result};
use super::predictor::BranchPredictor;
use std::path::Path;
use std::sync::Arc;

/// The raw and anchored predictors of every world model under `dir`.
pub fn world_model_predictors(dir: &Path) -> Result<Vec<Arc<dyn BranchPredictor>>> {
    Err(BranchError::Config(format!(
        "--models {}: world-model predictors are not wired into the branch diagnostic yet \
         (implement WorldModelForecaster in eval/src/branches/models.rs); run without --models \
         for the persistence predictors",
        dir.display()
    )))
}
