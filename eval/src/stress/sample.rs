//! Block sampling as the study: per condition and finger, one eligible trajectory uniformly,
//! then one start uniformly within it; no wrapping, no rescaling.
//!
//! The stream of finger `k ∈ {0, 1}` on a condition with seed `s` is
//! `Rng::from_words(s, &[BLOCK_STREAM, k])`: the trajectory is
//! `eligible[rng.index(eligible.len())]` and the start `rng.index(len − 93 + 1)`. The draws
//! depend only on the bank and `(s, k)`, so every method on a condition sees the same two
//! blocks, and the two fingers' blocks are independent (they may come from the same
//! trajectory, as independent draws can).
use super::bank::ResidualBank;
use super::BLOCK_LEN;
use serde::{Deserialize, Serialize};
use vtlift_rng::Rng;

/// Purpose word of the block streams ("stressbk" in ASCII).
pub const BLOCK_STREAM: u64 = 0x7374_7265_7373_626b;

/// Where a block comes from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct BlockRef {
    /// Trajectory id in the bank.
    pub trajectory: String,
    /// Trajectory position in the bank (0-based).
    pub index: usize,
    /// First frame of the block within the trajectory.
    pub start: usize,
}

/// One finger's residual block: `residuals[i − 42]` is added at observation `i`.
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    /// Its source.
    pub source: BlockRef,
    /// The residuals (N), frames `start..start + 93` of the trajectory.
    pub residuals: [f64; BLOCK_LEN],
}

/// The blocks of one condition, as written to `blocks.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConditionBlocks {
    /// Episode id of the condition.
    pub episode_id: String,
    /// Its seed.
    pub seed: u64,
    /// Finger 1 and finger 2 blocks.
    pub fingers: [BlockRef; 2],
}

/// The block of `finger` (0 or 1) for a condition with seed `condition_seed`.
///
/// # Panics
/// If `finger > 1`.
pub fn sample_block(bank: &ResidualBank, condition_seed: u64, finger: usize) -> Block {
    assert!(finger < 2, "finger {finger} (0 or 1)");
    let mut rng = Rng::from_words(condition_seed, &[BLOCK_STREAM, finger as u64]);
    let eligible = bank.eligible();
    let index = eligible[rng.index(eligible.len())];
    let t = &bank.trajectories()[index];
    let start = rng.index(t.n_starts());
    let mut residuals = [0.0; BLOCK_LEN];
    residuals.copy_from_slice(&t.residuals[start..start + BLOCK_LEN]);
    Block {
        source: BlockRef {
            trajectory: t.id.clone(),
            index,
            start,
        },
        residuals,
    }
}

/// Both fingers' blocks for a condition seed.
pub fn sample_blocks(bank: &ResidualBank, condition_seed: u64) -> [Block; 2] {
    [0, 1].map(|k| sample_block(bank, condition_seed, k))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stress::bank::ResidualTrajectory;

    /// Residual value encoding (trajectory, frame) so a block shows where it came from.
    /// A residual that names its trajectory and frame (within the ±100 N a bank may hold).
    fn code(j: usize, f: usize) -> f64 {
        j as f64 + f as f64 / 1000.0
    }

    fn bank(lengths: &[usize]) -> ResidualBank {
        let t = lengths
            .iter()
            .enumerate()
            .map(|(j, &n)| ResidualTrajectory {
                id: format!("t{j}"),
                residuals: (0..n).map(|f| code(j, f)).collect(),
            })
            .collect();
        ResidualBank::new(true, "test", None, t).unwrap()
    }

    #[test]
    fn blocks_never_wrap_and_only_come_from_eligible_trajectories() {
        let lengths = [5, 93, 92, 150, 1, 100, 40];
        let b = bank(&lengths);
        let mut starts_seen = std::collections::BTreeSet::new();
        for seed in 0..4000u64 {
            for k in 0..2 {
                let blk = sample_block(&b, seed, k);
                let j = blk.source.index;
                assert!(lengths[j] >= BLOCK_LEN, "trajectory {j} is not eligible");
                assert_eq!(blk.source.trajectory, format!("t{j}"));
                assert!(blk.source.start + BLOCK_LEN <= lengths[j], "wrapped");
                // Contiguous frames of one trajectory, not rescaled.
                for (i, v) in blk.residuals.iter().enumerate() {
                    assert_eq!(*v, code(j, blk.source.start + i));
                }
                starts_seen.insert((j, blk.source.start));
            }
        }
        // Every possible start is reachable: 1 + 58 + 8.
        assert_eq!(starts_seen.len(), b.n_starts());
        assert_eq!(b.n_starts(), 67);
    }

    #[test]
    fn trajectories_are_uniform_then_starts_uniform_within() {
        // 1 start vs 58 starts: a uniform trajectory choice picks each about half the time
        // (a uniform choice over starts would pick the short one 1/59 of the time).
        let b = bank(&[93, 150]);
        let n = 20_000u64;
        let short = (0..n)
            .filter(|&s| sample_block(&b, s, 0).source.index == 0)
            .count() as f64
            / n as f64;
        assert!((short - 0.5).abs() < 0.02, "{short}");
        let mut counts = [0usize; 58];
        for s in 0..n {
            let blk = sample_block(&b, s, 1);
            if blk.source.index == 1 {
                counts[blk.source.start] += 1;
            }
        }
        let (lo, hi) = (*counts.iter().min().unwrap(), *counts.iter().max().unwrap());
        assert!(lo > 100 && hi < 250, "start counts {lo}..{hi}");
    }

    #[test]
    fn a_single_exact_length_trajectory_gives_its_whole_sequence() {
        let b = bank(&[93]);
        for seed in [0, 1, 20350000, u64::MAX] {
            for blk in sample_blocks(&b, seed) {
                assert_eq!(
                    blk.source,
                    BlockRef {
                        trajectory: "t0".into(),
                        index: 0,
                        start: 0
                    }
                );
                assert_eq!(blk.residuals[92], code(0, 92));
            }
        }
        // With short trajectories around it, still only that one.
        let b = bank(&[92, 93, 10]);
        for seed in 0..500 {
            for blk in sample_blocks(&b, seed) {
                assert_eq!((blk.source.index, blk.source.start), (1, 0));
            }
        }
    }

    #[test]
    fn blocks_depend_on_condition_seed_and_finger_only() {
        let b = bank(&[300, 200, 120]);
        let a = sample_blocks(&b, 20350007);
        assert_eq!(a, sample_blocks(&b, 20350007));
        assert_ne!(
            a[0].source, a[1].source,
            "fingers should draw independently"
        );
        assert_ne!(a[0].source, sample_blocks(&b, 20350008)[0].source);
    }
}
