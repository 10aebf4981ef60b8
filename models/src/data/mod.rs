//! The dataset of the study's learners, from MCAP collection recordings.
//!
//! Shared by the world model, the imagined actors and the reactive learners: load once,
//! then ask for the windows or transitions a learner needs and assemble batches of them.
//!
//! # Pipeline
//!
//! ```text
//! DIR/*.mcap ──load──► Dataset { episodes: Vec<Episode> } ──NormStats::from_training──► stats
//!                          │
//!                          ├── windows(..)      ──► Vec<Window>     ──WindowBatch::build──►  Tensors
//!                          └── transitions(..)  ──► Vec<TransitionRef> ──TransitionBatch::build──► Tensors
//! ```
//!
//! * [`Dataset::load_dir`] reads every `*.mcap` of a directory in parallel (rayon), in file
//!   name order; a file that cannot be read is an error naming it ([`DataError::Read`]).
//!   Recordings must be rendered (carry RGB). [`LoadOptions`] filters by file-name prefix
//!   (cheap, before reading) and by split (after reading).
//! * [`Episode`]: one recording as compact per-episode arrays: RGB u8 `[151, 3, 64, 64]`
//!   (CHW, row 0 on top), the 16×16 RGB target f32 `[151, 3, 16, 16]`, tactile `[151, 6]`
//!   (N), proprio `[151, 9]`, height `[151]` (m, relative to reset), support `[151]` and
//!   contact `[151, 2]` (0/1), substep peaks `[151, 2]` (N), native reward `[151]` and the
//!   150 executed actions `[150, 7]`, all f32. Its split is `condition.split`
//!   ([`Split`]).
//! * [`NormStats`]: per-dimension mean/std of tactile (6), proprio (9), height, reward and
//!   peak (2) over the **training** episodes only (population std, clamped ≥ 1e-3),
//!   serialisable to JSON and stored with every checkpoint.
//! * [`windows`]: world-model windows: an observation history of 3 frames at action index
//!   t (frames t−2, t−1, t, front-padded by repeating the first frame, as the protocol's
//!   history does) and the K future steps with their executed 7-dim actions
//!   `actions[t..t+K]`; t = first, first + stride, … while t + K ≤ 150. The study's
//!   strides are [`TRAIN_STRIDE`] = 3 (training) and [`VAL_STRIDE`] = 5 (validation and
//!   forecasts), K = [`HORIZON`] = 5.
//! * [`WindowBatch`]: time-major Tensors of a list of windows: observation histories at
//!   t, …, t+K and the study's targets at every one of those K + 1 states (endpoint forces =
//!   tactile 6, substep peaks 2, relative height, support, contact 2, native reward, 16×16
//!   RGB = area-pooled newest frame / 255), all in physical units (normalise with
//!   [`NormStats`]).
//! * [`transitions`] / [`TransitionBatch`]: the intervention-window transitions of BC and
//!   IQL: observation history at t, the controlled action dims (a₂, a₆) of `actions[t]`
//!   for t = 44..=134, the next observation history at t + 1 and the recorded next-state
//!   height and interval peaks (`obs[t+1].height`, `obs[t+1].substep_normal_peak`).
//! * [`shuffled`]: deterministic per-epoch shuffles from `vtlift-rng`.
//!
//! # Alignment
//!
//! Observation `i` is the state after `i` actions. State `k` of a window at `t` is
//! observation `t + k`; the action from state `k` to `k + 1` is `actions[t + k]`; the peak
//! target of state `k` is the per-finger maximum normal force over the substeps of action
//! `t + k − 1` (zero at observation 0), and its reward target the native reward of that
//! action (no reward exists at observation 0: [`WindowBatch::reward_mask`] is 0 there).
//!
//! ```no_run
//! use vtlift_models::data::{windows, Dataset, LoadOptions, NormStats, Split, WindowBatch, WindowSpec};
//! let ds = Dataset::load_dir("data/collect".as_ref(), &LoadOptions::default())?;
//! let stats = NormStats::from_training(&ds)?;
//! let train = ds.indices(Split::Train);
//! let w = windows(&ds, &train, &WindowSpec::train());
//! let batch = WindowBatch::build(&ds, &w[..64], 5, true)?;
//! assert_eq!(batch.tactile.shape(), &[6, 64, 3, 6]);
//! # Ok::<(), vtlift_models::data::DataError>(())
//! ```

mod batch;
mod episode;
mod load;
mod stats;
mod transition;
mod window;

pub use batch::WindowBatch;
pub use episode::{history_indices, Episode, Split, RGB16, RGB16_BYTES};
pub use load::{list_recordings, Dataset, LoadOptions};
pub use stats::NormStats;
pub use transition::{transitions, TransitionBatch, TransitionRef, TransitionSpec};
pub use window::{shuffled, windows, Window, WindowSpec};

use std::path::PathBuf;

/// World-model forecast horizon K (steps).
pub const HORIZON: usize = 5;
/// Training window stride (actions).
pub const TRAIN_STRIDE: usize = 3;
/// Validation and forecast window stride (actions).
pub const VAL_STRIDE: usize = 5;
/// Smallest normalisation std (every std is clamped to at least this).
pub const MIN_STD: f32 = 1e-3;

/// Errors of the dataset.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DataError {
    /// The worker pool could not be started.
    #[error("thread pool: {0}")]
    Pool(#[from] crate::PoolError),
    /// A recording could not be read or decoded.
    #[error("{}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The reader's diagnosis.
        #[source]
        source: vtlift_sim::record::RecordError,
    },
    /// A recording was read but cannot be used (no images, wrong length, non-finite data).
    #[error("{origin}: {reason}")]
    Invalid {
        /// The file or episode.
        origin: String,
        /// What is wrong.
        reason: String,
    },
    /// Listing a directory failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The directory or file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// Nothing to work on (no recordings, no training episodes, no windows).
    #[error("empty: {0}")]
    Empty(String),
    /// An index out of range or an inconsistent request.
    #[error("{0}")]
    Request(String),
    /// An engine error while assembling tensors.
    #[error(transparent)]
    Learning(#[from] vtlift_learning::Error),
}

/// Result alias of the dataset.
pub type Result<T> = std::result::Result<T, DataError>;

#[cfg(test)]
pub(crate) mod tests;
