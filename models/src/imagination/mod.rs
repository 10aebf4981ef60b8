//! Policies in imagination (study §IV-B): predictive behaviour cloning (**WM-BC**) and
//! imagined policy improvement (**WM-RL**) on a frozen world model.
//!
//! # Pipeline
//!
//! 1. [`encode_starts`]: the frozen world model (eval mode, no ShiftAug) encodes the
//!    observation histories of the training episodes at the *encoded starts*
//!    t = 44, 46, …, 130 (at most `boundary − horizon`), giving latents `[S, 128]` with the
//!    recorded controlled actions (a₂, a₆) of `actions[t]` and a bootstrap flag
//!    (`t + H < 135`). The encoder is frozen and deterministic, so encoding once equals
//!    encoding every batch.
//! 2. [`train_bc`]: the 33,282-parameter [`WmActor`](crate::nets::WmActor) (tanh mapped
//!    into the training-action range of the starts) fitted by MSE to the recorded actions;
//!    1,000 Adam updates at batch 256, lr 2e-4. The result is WM-BC.
//! 3. [`train_rl`]: from WM-BC's exact weights (a frozen copy is the BC prior), five-step
//!    imagined rollouts `z_{k+1} = d(z_k, expand(π(z_k)))` scored by Eq. (5)
//!    ([`reward::eq5`]) on the **predicted** height and substep peaks; loss
//!    `−mean(G₀) + 2 · mean_k mean((π(z_k) − π_BC(z_k))²)` with
//!    `G_k = r_k + γ G_{k+1}`, `G_H = V̄(z_H) · bootstrap` (EMA target value, rate 0.01,
//!    gradient through z_H, zero at the intervention boundary), γ = 0.95. The value network
//!    regresses the detached returns `G_k` on the detached imagined latents z_0 … z_{H−1}.
//!    1,500 updates at batch 256, actor/value Adam lr 2e-4/3e-4, gradient-norm clip 10 on
//!    each (as in the authors' release).
//!
//! Training functions see latents and a [`LatentDynamics`] model only: they take no
//! simulator backend, so the type system shows that the simulator is never queried.
//! [`FrozenWorldModel`] is the study's model behind that trait; tests use hand-written toy
//! dynamics.
//!
//! # Directory layout
//!
//! ```text
//! MODELS/wm-vt-s0/model.safetensors       world model (vtlift train wm --out MODELS/wm-vt-s0)
//! MODELS/wm-vt-s0/model.json
//! MODELS/wm-bc-vt-s0/actor.safetensors    WM-BC actor (weights + action_low/high buffers)
//! MODELS/wm-bc-vt-s0/actor.json           sidecar (written last), names its world model
//! MODELS/wm-rl-vt-s0/actor.safetensors    WM-RL actor after the final update
//! MODELS/wm-rl-vt-s0/value.safetensors    value network
//! MODELS/wm-rl-vt-s0/target_value.safetensors   EMA target value
//! MODELS/wm-rl-vt-s0/actor.json           sidecar: world model, BC directory and fingerprints
//! ```
//!
//! (`v` for vision only; `s<k>` the seed of the actor run.) Each sidecar records its world
//! model as a directory name next to the actor directory (`"dir_name": "wm-vt-s0"`, used
//! when present, so a models directory can be moved as a whole), its absolute path, and an
//! FNV-1a fingerprint of its checkpoint, which loading checks. Method names `wm-bc-v`,
//! `wm-bc-vt`, `wm-rl-v`, `wm-rl-vt` with an optional `-s<k>` (seed 0 without one) select
//! `MODELS/<method>-s<k>/` ([`load_wm_policy`]).

mod checkpoint;
mod config;
mod dynamics;
mod learner;
mod pipeline;
mod policy;
pub mod reward;
mod starts;

pub use checkpoint::{
    fingerprint_file, fingerprint_params, load_actor_dir, method_dir_name, read_actor_sidecar,
    save_actor_dir, ActorSidecar, LoadedActor, Stage, WorldModelRef, ACTOR_FILE, FORMAT, SIDECAR,
    TARGET_FILE, VALUE_FILE,
};
pub use config::ImaginationConfig;
pub use dynamics::{expand_action, FrozenWorldModel, LatentDynamics, Predicted};
pub use learner::{
    evaluate_imagined, train_bc, train_rl, BcOutcome, ImaginedEval, Progress, RlOutcome,
};
pub use pipeline::{run_stage, RunOptions, RunSummary};
pub use policy::{load_wm_policy, parse_wm_method, WmPolicy};
pub use starts::{encode_starts, start_indices, Starts};

use std::path::PathBuf;

/// Errors of imagined training, actor checkpoints and the policy adapter.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImaginationError {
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
    /// An engine error (optimiser, non-finite gradients, checkpoint format).
    #[error(transparent)]
    Learning(#[from] vtlift_learning::Error),
    /// The dataset could not provide what training needs.
    #[error(transparent)]
    Data(#[from] crate::data::DataError),
    /// The world model could not be loaded.
    #[error(transparent)]
    WorldModel(#[from] crate::world_model::WmError),
    /// A file or directory could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// A configuration value is out of range.
    #[error("invalid configuration: {0}")]
    Config(String),
    /// A loss or action became NaN or infinite.
    #[error("non-finite {what} at update {step}")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// The update (1-based; 0 outside training).
        step: usize,
    },
    /// An actor directory is malformed or does not match what was requested.
    #[error("{}: {reason}", path.display())]
    Checkpoint {
        /// The file or directory.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// Result alias of this module.
pub type Result<T, E = ImaginationError> = std::result::Result<T, E>;

pub(crate) fn io_err(
    path: &std::path::Path,
) -> impl FnOnce(std::io::Error) -> ImaginationError + '_ {
    move |source| ImaginationError::Io {
        path: path.to_path_buf(),
        source,
    }
}

#[cfg(test)]
mod tests;
