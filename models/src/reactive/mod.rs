//! Reactive baselines of the study (§IV-C): behaviour cloning (BC) and implicit Q-learning
//! (IQL, Kostrikov et al.) with their own encoders, on the networks of [`crate::nets`].
//!
//! # Pipeline
//!
//! 1. [`ReactiveData::load`] reads the collection recordings (`DIR/<episode_id>.mcap`) and
//!    keeps, per training/validation episode, the intervention-window transitions
//!    `obs_t → (a₂, a₆)_t → obs_{t+1}` for t = 44..=134 with the study's reward
//!    ([`reward::eq5_reward`], recorded next-state height and interval peaks). Tactile and
//!    proprioception statistics and the training-action range come from training episodes
//!    only.
//! 2. [`BcLearner`]: Gaussian action likelihood in the normalised action space; validation
//!    normalised-action MSE every [`ReactiveConfig::bc_val_every`] updates; the minimum is
//!    kept.
//! 3. [`IqlLearner`], initialised from the kept BC actor: expectile value, TD twin-Q,
//!    advantage-weighted actor likelihood, EMA target critic; the final update is kept.
//! 4. [`train_reactive`] runs 1–3 and writes two method directories (see
//!    [Directory layout](#directory-layout)); [`load_reactive_policy`] turns one back into a
//!    [`vtlift_sim::policy::Policy`].
//!
//! # Directory layout
//!
//! `train_reactive(…, out = MODELS, …)` for modality `vt` and seed `s` writes
//!
//! ```text
//! MODELS/bc-vt-s<s>/actor.safetensors           BC actor at its minimum validation MSE
//! MODELS/bc-vt-s<s>/reactive.json               sidecar (config, statistics, curves, …)
//! MODELS/iql-vt-s<s>/actor.safetensors          IQL actor after the final update
//! MODELS/iql-vt-s<s>/critic.safetensors         twin-Q
//! MODELS/iql-vt-s<s>/target_critic.safetensors  EMA target twin-Q
//! MODELS/iql-vt-s<s>/value.safetensors          value network
//! MODELS/iql-vt-s<s>/reactive.json              sidecar (BC and IQL curves)
//! ```
//!
//! (`v` for the vision-only variant). Method names `bc-v`, `bc-vt`, `iql-v`, `iql-vt` with an
//! optional seed suffix `-s<k>` select `MODELS/<group>-s<k>/`; without a suffix, seed 0.
//! The sidecar is written last: a directory without it is incomplete.
//!
//! # Terminal handling and reward
//!
//! The last intervention transition (t = 134, next observation 135, after which the common
//! script lowers the box) has `bootstrap = 0`: its TD target is the reward alone, as the
//! world-model RL uses a zero bootstrap at the intervention boundary. Every other transition
//! bootstraps with γ = 0.95. The action cost `0.005·mean(u²)` averages the squares of the two
//! controlled dims of the executed action in its own units, `(a₂² + a₆²)/2`.

mod config;
mod data;
mod learner;
mod models;
pub use models::{new_actor, new_critic, new_value};
mod policy;
pub(crate) mod resume;
pub mod reward;
mod train;

pub use config::{Modality, ReactiveConfig};
pub use data::{
    stack_frames, ObsBatch, ReactiveData, Stats, Transition, FIRST_FRAME, LAST_FRAME, WINDOW_END,
    WINDOW_START,
};
pub use learner::{
    awr_weights, td_targets, ActorModel, BcLearner, CriticModel, IqlBatch, IqlLearner, IqlStepOut,
    ValueModel,
};
pub use policy::{
    bounded_action, load_reactive, load_reactive_policy, method_dir, network_reply, parse_method,
    Algo, ReactivePolicy,
};
pub use train::{method_dir_name, train_reactive, Progress, RunSummary, SIDECAR};

use std::path::PathBuf;

/// Errors of reactive training and deployment.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReactiveError {
    /// A sidecar that could not be written or read.
    #[error(transparent)]
    SidecarFile(#[from] crate::sidecar::SidecarError),
    /// The worker pool could not be started.
    #[error("thread pool: {0}")]
    Pool(#[from] crate::PoolError),
    /// A file could not be written (atomically) or hashed.
    #[error(transparent)]
    File(#[from] vtlift_files::FileError),
    /// A network entry point rejected its input.
    #[error(transparent)]
    Net(#[from] crate::nets::NetError),
    /// An engine error (optimiser, checkpoint I/O, non-finite gradients).
    #[error(transparent)]
    Learning(#[from] vtlift_learning::Error),
    /// A recording could not be read.
    #[error(transparent)]
    Record(#[from] vtlift_sim::record::RecordError),
    /// A file or directory could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The recordings cannot be used (missing split, images, degenerate action range…).
    #[error("data: {0}")]
    Data(String),
    /// A configuration value is out of range.
    #[error("invalid configuration: {0}")]
    Config(String),
    /// A loss became NaN or infinite.
    #[error("non-finite {what} at update {step}")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// The update (1-based).
        step: usize,
    },
    /// A trained-model directory is malformed or does not match the requested method.
    #[error("{path}: {reason}")]
    Checkpoint {
        /// The file or directory.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// Result alias of this module.
pub type Result<T, E = ReactiveError> = std::result::Result<T, E>;

pub(crate) fn io_err(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> ReactiveError + '_ {
    move |source| ReactiveError::Io {
        path: path.to_path_buf(),
        source,
    }
}

#[cfg(test)]
mod tests;
