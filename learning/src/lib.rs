//! The vtlift neural-network engine.
#![warn(missing_docs)]
