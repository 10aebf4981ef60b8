//! The vtlift neural-network engine.
#![warn(missing_docs)]

pub mod error;
pub mod kernels;
pub mod tensor;
