//! The study's networks.
#![warn(missing_docs)]
