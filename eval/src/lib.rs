//! vtlift experiments.
#![warn(missing_docs)]
pub mod report;
pub mod stats;
