//! The study's networks and how they learn.
#![warn(missing_docs)]

pub mod bench;
pub mod nets;
