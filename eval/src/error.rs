//! The crate's error at its boundary: what the condition sets, the method registry, the
//! selector, the collection, the pages and frames return. The larger stages keep errors of
//! their own ([`RunError`](crate::runner::RunError), [`PipelineError`](crate::pipeline::PipelineError),
//! [`ForecastError`](crate::forecast::ForecastError), [`BranchError`](crate::branches::BranchError),
//! [`StressError`](crate::stress::StressError)); this one wraps the ones it meets.
use std::path::PathBuf;

/// An error of `vtlift-eval`, naming the problem.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A condition-set spec that names no set (or a malformed one).
    #[error("condition set `{spec}`: {reason}")]
    Conditions {
        /// The spec as given.
        spec: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A calibration grid file that cannot be expanded into rapier settings.
    #[error("calibration grid {origin}: {reason}")]
    Grid {
        /// The file (or `<string>`).
        origin: String,
        /// What is wrong.
        reason: String,
    },
    /// A method name, a method list or a method's models.
    #[error(transparent)]
    Method(#[from] crate::methods::MethodError),
    /// A world model that does not load.
    #[error(transparent)]
    WorldModel(#[from] vtlift_models::world_model::WmError),
    /// An image that could not be encoded (wrong size, or the PNG encoder refused it).
    #[error("image: {0}")]
    Image(String),
    /// A page's input that cannot be drawn (an episode without its trajectory, an odd
    /// number of paired runs, a folder that is not a run).
    #[error("{0}")]
    Page(String),
    /// A file that could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A file that could not be written (atomically) or hashed.
    #[error(transparent)]
    File(#[from] vtlift_files::FileError),
    /// An episode that could not be run or recorded.
    #[error("episode {episode}: {reason}")]
    Episode {
        /// The episode id.
        episode: String,
        /// What went wrong.
        reason: String,
    },
    /// A recording that could not be written or read back.
    #[error(transparent)]
    Record(#[from] vtlift_sim::record::RecordError),
    /// The worker pool could not be started.
    #[error("thread pool: {0}")]
    Pool(#[from] vtlift_models::PoolError),
    /// Building or running a simulation.
    #[error(transparent)]
    Sim(#[from] vtlift_sim::SimError),
    /// The protocol runner (records, shards, episode files).
    #[error(transparent)]
    Run(#[from] crate::runner::RunError),
}

impl Error {
    /// A [`Error::Read`] of `path`.
    pub fn read(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| Error::Read { path, source }
    }
}
