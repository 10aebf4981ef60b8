//! Errors of the branch diagnostic.
use std::path::PathBuf;

/// A prefix replay that does not reproduce its reference.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayMismatch {
    /// Episode id of the condition (e.g. `diagnostic_003`).
    pub episode_id: String,
    /// Its seed.
    pub seed: u64,
    /// Prefix length (actions replayed) of the branch being prepared.
    pub prefix: usize,
    /// Observation index at which the replay first differed (0 = right after reset).
    pub step: usize,
    /// The differing quantity, e.g. `qvel[3]`, `tactile[0]` or `rgb`.
    pub quantity: String,
    /// Reference value (for `rgb`: the first differing byte).
    pub reference: f64,
    /// Replayed value.
    pub replay: f64,
    /// Extra detail (for `rgb`: how many bytes differ and where the first is).
    pub detail: String,
    /// The tolerance the numeric comparison used.
    pub tolerance: f64,
}

impl std::fmt::Display for ReplayMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "prefix replay does not match its reference: condition {} (seed {}), prefix {}, \
             observation {}: {} reference {:e} vs replay {:e} (|diff| {:e}, tolerance {:e})",
            self.episode_id,
            self.seed,
            self.prefix,
            self.step,
            self.quantity,
            self.reference,
            self.replay,
            (self.reference - self.replay).abs(),
            self.tolerance
        )?;
        if !self.detail.is_empty() {
            write!(f, "; {}", self.detail)?;
        }
        Ok(())
    }
}

/// Errors of branch execution, prediction and reporting.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BranchError {
    /// A replayed prefix differs from its reference.
    #[error("{0}")]
    Replay(Box<ReplayMismatch>),
    /// The simulator failed (construction, reset, divergence).
    #[error("condition {episode_id}: simulator: {source}")]
    Sim {
        /// Condition.
        episode_id: String,
        /// Cause.
        #[source]
        source: vtlift_sim::SimError,
    },
    /// A predictor failed or returned forecasts of the wrong shape.
    #[error("predictor `{predictor}`: {at}: {source}")]
    Predictor {
        /// Predictor name.
        predictor: String,
        /// Where: the condition and prefix.
        at: String,
        /// What went wrong.
        #[source]
        source: super::predictor::PredictError,
    },
    /// A configuration that cannot run.
    #[error("branch configuration: {0}")]
    Config(String),
    /// Writing an output failed.
    #[error("{}: {message}", path.display())]
    Io {
        /// File.
        path: PathBuf,
        /// Problem.
        message: String,
    },
}

impl From<ReplayMismatch> for BranchError {
    fn from(m: ReplayMismatch) -> Self {
        BranchError::Replay(Box::new(m))
    }
}

/// Result alias of the branch diagnostic.
pub type Result<T> = std::result::Result<T, BranchError>;
