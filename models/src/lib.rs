//! The study's networks and how they learn.
#![warn(missing_docs)]

pub mod bench;
pub mod data;
pub mod nets;
pub mod world_model;

/// Parameter counts of every network the project defines, by name (see `vtlift params`).
pub fn param_counts() -> Vec<(&'static str, usize)> {
    let (_, wm) = nets::WorldModel::new(0, false);
    vec![("world_model", wm.num_params())]
}
