//! The vtlift neural-network engine.
#![warn(missing_docs)]

pub mod checkpoint;
pub mod error;
pub mod gradcheck;
pub mod graph;
pub mod kernels;
pub mod nn;
pub mod ops;
pub mod optim;
pub mod tensor;

pub use error::{Error, Result};
pub use faer::Par;
pub use graph::{Gradients, Graph, Var};
pub use nn::{Activation, ParamId, ParamStore};
pub use ops::conv::{ImageShift, PixelMap};
pub use ops::loss::gaussian_log_prob;
pub use optim::{clip_grad_norm, Adam, AdamConfig};
pub use tensor::{ImageBatch, Tensor};
