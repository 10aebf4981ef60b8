//! vtlift experiments.
#![warn(missing_docs)]
pub mod report;
pub mod stats;
pub mod methods;
pub mod runner;
pub mod table1;
pub mod conditions;
pub mod collect;
pub mod frames;
