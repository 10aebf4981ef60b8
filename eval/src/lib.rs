//! vtlift experiments.
#![warn(missing_docs)]
