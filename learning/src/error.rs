//! The crate's error type.

use std::path::PathBuf;

/// Errors of the learning engine. Graph-building mistakes (shape mismatches between
/// operands) panic like indexing does; everything that depends on outside data (files,
/// user-supplied tensors, optimiser state) returns one of these.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be written (atomically) or hashed.
    #[error(transparent)]
    File(#[from] vtlift_files::FileError),
    /// A tensor's data length does not match its shape.
    #[error("tensor data has {got} elements but shape {shape:?} needs {expected}")]
    DataLength {
        /// The requested shape.
        shape: Vec<usize>,
        /// Elements the shape needs.
        expected: usize,
        /// Elements supplied.
        got: usize,
    },
    /// A shape did not match what an operation expects.
    #[error("{op}: expected shape {expected}, got {got:?}")]
    Shape {
        /// The operation or function that checked the shape.
        op: &'static str,
        /// What it expected, in words.
        expected: String,
        /// The shape it was given.
        got: Vec<usize>,
    },
    /// Two parameters with the same name were registered in one store.
    #[error("parameter or buffer name `{0}` is already registered")]
    DuplicateName(String),
    /// A name that the store does not hold.
    #[error("no parameter or buffer named `{0}`")]
    UnknownName(String),
    /// Two parameter sets that should have the same layout do not.
    #[error("parameter sets differ: {0}")]
    LayoutMismatch(String),
    /// A gradient or loss that is NaN or infinite where a finite value is required.
    #[error("non-finite value in {0}")]
    NonFinite(String),
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a readable safetensors file (truncated, foreign or corrupt).
    #[error("{path}: not a valid safetensors checkpoint: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A checkpoint lacks a tensor the model needs.
    #[error("{path}: checkpoint has no tensor `{name}`")]
    MissingTensor {
        /// The file.
        path: PathBuf,
        /// The missing parameter or buffer name.
        name: String,
    },
    /// A checkpoint holds a tensor the model does not know.
    #[error("{path}: checkpoint has unexpected tensor `{name}`")]
    UnexpectedTensor {
        /// The file.
        path: PathBuf,
        /// The unknown tensor name.
        name: String,
    },
    /// A checkpoint tensor has a dtype other than f32.
    #[error("{path}: tensor `{name}` has dtype {dtype}, expected F32")]
    Dtype {
        /// The file.
        path: PathBuf,
        /// The tensor name.
        name: String,
        /// The dtype found, as safetensors spells it.
        dtype: String,
    },
    /// A checkpoint tensor has the wrong shape.
    #[error("{path}: tensor `{name}` has shape {found:?}, expected {expected:?}")]
    TensorShape {
        /// The file.
        path: PathBuf,
        /// The tensor name.
        name: String,
        /// Shape the model needs.
        expected: Vec<usize>,
        /// Shape in the file.
        found: Vec<usize>,
    },
}

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
