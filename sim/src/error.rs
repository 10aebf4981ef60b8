//! The simulator's error type.
use std::path::PathBuf;

/// Everything that can go wrong building or running a simulation, each naming the problem.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The URDF text is not valid URDF/XML.
    #[error("malformed URDF {origin}: {message}")]
    UrdfSyntax {
        /// File path or `"<string>"`.
        origin: String,
        /// Parser message.
        message: String,
    },
    /// The URDF parsed but describes something we cannot simulate.
    #[error("invalid URDF {origin}: {message}")]
    UrdfInvalid {
        /// File path or `"<string>"`.
        origin: String,
        /// What is wrong, naming the link or joint.
        message: String,
    },
    /// A link the simulator needs is missing from the robot.
    #[error("the robot has no link named `{0}`")]
    MissingLink(String),
    /// A joint the simulator needs is missing from the robot.
    #[error("the robot has no movable joint named `{0}`")]
    MissingJoint(String),
    /// A physical parameter is out of its valid range.
    #[error("invalid parameter {name} = {value}: {why}")]
    InvalidParameter {
        /// Parameter name.
        name: String,
        /// The offending value.
        value: f64,
        /// The rule it breaks.
        why: String,
    },
    /// A command (torque, target, action) is NaN or infinite.
    #[error("non-finite {what} at index {index}: {value}")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Component index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The simulation produced non-finite or runaway state.
    #[error("simulation blew up at t = {time_s:.4} s: {detail}")]
    Diverged {
        /// Simulated time of detection (s).
        time_s: f64,
        /// What was out of range.
        detail: String,
    },
    /// A data file (conditions CSV, recording) is malformed.
    #[error("{origin}: {message}")]
    Data {
        /// File path and line or record.
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// The requested backend is not available in this build.
    #[error("backend `{0}` is not available: {1}")]
    BackendUnavailable(String, String),
    /// An error reported by a physics engine.
    #[error("{engine}: {message}")]
    Engine {
        /// Engine name.
        engine: &'static str,
        /// Its message.
        message: String,
    },
}

/// Result with [`SimError`].
pub type Result<T, E = SimError> = std::result::Result<T, E>;

/// Checks that every component of a command vector is finite.
pub fn check_finite(what: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(SimError::NonFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}
