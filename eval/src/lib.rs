//! vtlift experiments.
#![warn(missing_docs)]
pub mod branches;
pub mod calibrate;
pub mod collect;
pub mod conditions;
pub mod diff;
pub mod explorer;
pub mod forecast;
pub mod frames;
pub mod methods;
pub mod progress;
pub mod report;
pub mod runner;
pub mod selector;
pub mod stats;
pub mod stress;
pub mod table1;
