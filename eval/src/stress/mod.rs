//! The tactile residual stress test (study §V-D, protocol §17): empirical normal-force
//! errors injected into everything a policy sees of the tactile stream.
//!
//! # Procedure
//!
//! 1. A [`ResidualBank`] holds per-trajectory sequences of normal-force residuals
//!    (prediction minus label, N), one per 20 Hz observation ([`bank`] documents the file
//!    format). The study's bank (TacBench/Sparsh GelSight residuals, CC BY-NC 4.0) is not
//!    shipped; [`synthetic`] writes a clearly labelled synthetic stand-in.
//! 2. For every condition and finger, [`sample`] draws one [`BLOCK_LEN`]-frame block
//!    (observations [`WINDOW_FIRST`]`..=`[`WINDOW_LAST`] = 42..=134): an eligible
//!    trajectory (length ≥ 93) uniformly, then a start uniformly within it, without
//!    wrapping or rescaling. The draws depend only on the condition seed and the finger, so
//!    every method on a condition sees the same two blocks.
//! 3. [`inject::ResidualInjector`], a [`vtlift_sim::episode::TactileFilter`], sets channels
//!    0 and 3 of observation `i` to `max(0, F + e[i − 42])` before the policy's history frame
//!    is built, so encoders, force feedback, guards and anchoring all see the perturbed
//!    stream; tangential channels are untouched and the physics, recordings and outcomes
//!    use the true forces. Clipped values (`F + e < 0`) and synthetic contacts (`F = 0`,
//!    injected `> 0`) are counted.
//! 4. [`run`] executes every method on every condition clean (through
//!    [`crate::runner::run_protocol`], `OUT/clean/`) and stressed (`OUT/stress/`, the same
//!    record layout plus injection counts), both resumable; [`analysis`] pairs them per
//!    condition and reports stress-minus-clean J/L/V per method group with paired
//!    environment-bootstrap intervals (2,000 draws, seed 20401010); [`tables`] writes them
//!    beside the study's numbers.
pub mod analysis;
pub mod bank;
pub mod inject;
pub mod run;
pub mod sample;
pub mod study;
pub mod synthetic;
pub mod tables;

pub use analysis::{analyze, GroupDelta, PolicyDelta, StressSummary};
pub use bank::{BankError, ResidualBank, ResidualTrajectory};
pub use inject::{InjectionCounts, ResidualInjector};
pub use run::{run_experiment, run_stressed, StressConfig, StressError, StressRecord};
pub use sample::{sample_blocks, Block, BlockRef};
pub use synthetic::SyntheticSpec;

use vtlift_sim::protocol::{CONTROL_END, FIRST_QUERY};

/// First perturbed observation index (the first policy query).
pub const WINDOW_FIRST: usize = FIRST_QUERY;
/// Last perturbed observation index (the last policy query).
pub const WINDOW_LAST: usize = CONTROL_END - 1;
/// Frames per injected block: observations 42..=134.
pub const BLOCK_LEN: usize = WINDOW_LAST - WINDOW_FIRST + 1;
/// Tactile channels that receive residuals: finger 1 and finger 2 normal force.
pub const NORMAL_CHANNELS: [usize; 2] = [0, 3];

/// The study's 11 stress configurations, in the study's order.
pub const STUDY_METHODS: [&str; 11] = [
    "wm-rl-vt-s0",
    "wm-rl-vt-s1",
    "wm-rl-vt-s2",
    "iql-vt-s0",
    "iql-vt-s1",
    "iql-vt-s2",
    "model-guard-s0",
    "model-guard-s1",
    "model-guard-s2",
    "ffb",
    "reactive-guard",
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_window_is_observations_42_to_134() {
        assert_eq!((WINDOW_FIRST, WINDOW_LAST, BLOCK_LEN), (42, 134, 93));
    }
}
