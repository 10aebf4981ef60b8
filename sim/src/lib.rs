//! The vtlift simulator.
#![warn(missing_docs)]
