//! Training and using the compact visuotactile world model (study §IV-A, Eq. 4).
//!
//! * [`WmConfig`]: the study's hyper-parameters ([`WmConfig::study`]: 25 epochs, batch 64,
//!   AdamW 3e-4 / weight decay 1e-4, gradient clip 20, EMA 0.01, K = 5, strides 3/5,
//!   ShiftAug) and a seconds-long [`WmConfig::smoke`] preset that runs every code path.
//! * [`loss`]: Eq. (4), `L = L_F + L_p + L_h + 0.25 (L_S + L_C) + 0.5 L_r + 0.5 L_I + 20 L_z`,
//!   over the initial decoded state and the 5 predicted future states ([`LossWeights`]).
//! * [`train_world_model`]: the training loop; checkpoint selection on the validation loss
//!   **without** the latent term; deterministic for a seed and thread count.
//! * [`save_world_model`] / [`load_world_model`]: `OUT/model.safetensors` (parameters and
//!   normalisation buffers) plus the `OUT/model.json` sidecar ([`WmSidecar`]: config,
//!   statistics, data hash, seed, validation curve, wall time).
//! * [`forecast`]: open-loop rollouts in physical units for evaluation and planning.
//!
//! The vision variant ([`Modality::V`]) is the same network with normalised touch set to
//! zero ([`crate::nets::WorldModel::vision_only`]).

mod checkpoint;
mod config;
pub mod loss;
mod rollout;
mod train;

pub use checkpoint::{
    load_world_model, save_world_model, DataInfo, LoadedWorldModel, WmSidecar, CHECKPOINT, FORMAT,
    FORMAT_VERSION, SIDECAR,
};
pub use config::{Modality, WmConfig};
pub use loss::{LossTerms, LossWeights, NormTargets};
pub use rollout::{forecast, Forecast};
pub use train::{train_world_model, EpochRecord, Progress, TrainOptions, Trained};

use std::path::PathBuf;

use crate::data::{DataError, NormStats};
use crate::nets::{NetError, WorldModel};
use vtlift_learning::ParamStore;

/// Errors of world-model training, checkpoints and forecasts.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WmError {
    /// A sidecar that could not be written or read.
    #[error(transparent)]
    SidecarFile(#[from] crate::sidecar::SidecarError),
    /// The worker pool could not be started.
    #[error("thread pool: {0}")]
    Pool(#[from] crate::PoolError),
    /// A file could not be written (atomically) or hashed.
    #[error(transparent)]
    File(#[from] vtlift_files::FileError),
    /// The dataset could not provide what training needs.
    #[error(transparent)]
    Data(#[from] DataError),
    /// A network entry point rejected its input.
    #[error(transparent)]
    Net(#[from] NetError),
    /// An engine error (optimiser, non-finite gradients, checkpoint I/O and format).
    #[error(transparent)]
    Learning(#[from] vtlift_learning::Error),
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// A sidecar that is not valid JSON of the expected layout.
    #[error("{}: not a world-model sidecar: {reason}", path.display())]
    Sidecar {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A configuration that cannot run (zero batch, no validation windows, …).
    #[error("world-model config: {0}")]
    Config(String),
}

/// Result alias of the world-model module.
pub type Result<T> = std::result::Result<T, WmError>;

/// Writes normalisation statistics into a world model's buffers.
pub fn apply_stats(wm: &WorldModel, ps: &mut ParamStore, s: &NormStats) -> Result<()> {
    wm.set_stats(ps, "tactile", &s.tactile_mean, &s.tactile_std)?;
    wm.set_stats(ps, "proprio", &s.proprio_mean, &s.proprio_std)?;
    wm.set_stats(ps, "height", &[s.height_mean], &[s.height_std])?;
    wm.set_stats(ps, "reward", &[s.reward_mean], &[s.reward_std])?;
    wm.set_stats(ps, "peak", &s.peak_mean, &s.peak_std)?;
    Ok(())
}

#[cfg(test)]
mod tests;
