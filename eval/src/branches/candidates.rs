//! The nine constant five-step candidates around the feedback action (protocol §16).
//!
//! dz runs over [`VERTICAL_OFFSETS`] (outer), dg over [`GRIPPER_OFFSETS`] (inner), so
//! candidate `3 · i + j` has offsets `(VERTICAL_OFFSETS[i], GRIPPER_OFFSETS[j])` and index
//! [`CENTRE`] = 4 is the unchanged feedback action. Each candidate action is
//! `a2 = clip(base2 + dz, ±0.6)`, `a6 = clip(base6 + dg, −0.25, 0.35)`, every other dim 0.
//! Clipping can make two candidates identical; such duplicates are kept (the grid always
//! has nine entries) and counted ([`Candidate::duplicate_of`], [`distinct_count`]).
use serde::{Deserialize, Serialize};
use vtlift_sim::policy::{GRIP_HIGH, GRIP_LOW, VERTICAL_LIMIT};

/// Vertical offsets (action units), the outer loop of the grid.
pub const VERTICAL_OFFSETS: [f64; 3] = [-0.06, 0.0, 0.06];
/// Gripper-rate offsets (action units), the inner loop of the grid.
pub const GRIPPER_OFFSETS: [f64; 3] = [-0.10, 0.0, 0.10];
/// Candidates per branch state.
pub const N_CANDIDATES: usize = 9;
/// Index of the centre candidate (both offsets zero).
pub const CENTRE: usize = 4;
/// Actions each candidate is held for.
pub const BRANCH_STEPS: usize = 5;

/// One candidate of a branch state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Index 0..9 in grid order (dz outer, dg inner).
    pub index: usize,
    /// Vertical offset dz (action units).
    pub dz: f64,
    /// Gripper-rate offset dg (action units).
    pub dg: f64,
    /// The 7-D action held for [`BRANCH_STEPS`] steps (only dims 2 and 6 nonzero).
    pub action: [f64; 7],
    /// The lowest index whose action is identical to this one after clipping, if lower than
    /// this one's (i.e. this candidate is a clipping duplicate of that one).
    pub duplicate_of: Option<usize>,
}

impl Candidate {
    /// The constant action sequence of this candidate.
    pub fn sequence(&self) -> [[f64; 7]; BRANCH_STEPS] {
        [self.action; BRANCH_STEPS]
    }
}

/// The nine candidates around the base (feedback) action's vertical command `base2` and
/// gripper rate `base6`.
pub fn candidate_grid(base2: f64, base6: f64) -> [Candidate; N_CANDIDATES] {
    let mut out = [Candidate {
        index: 0,
        dz: 0.0,
        dg: 0.0,
        action: [0.0; 7],
        duplicate_of: None,
    }; N_CANDIDATES];
    for (i, &dz) in VERTICAL_OFFSETS.iter().enumerate() {
        for (j, &dg) in GRIPPER_OFFSETS.iter().enumerate() {
            let index = 3 * i + j;
            let mut action = [0.0; 7];
            action[2] = (base2 + dz).clamp(-VERTICAL_LIMIT, VERTICAL_LIMIT);
            action[6] = (base6 + dg).clamp(GRIP_LOW, GRIP_HIGH);
            let duplicate_of = out[..index]
                .iter()
                .find(|c| c.action == action)
                .map(|c| c.duplicate_of.unwrap_or(c.index));
            out[index] = Candidate {
                index,
                dz,
                dg,
                action,
                duplicate_of,
            };
        }
    }
    out
}

/// Number of distinct actions in a grid (nine minus the clipping duplicates).
pub fn distinct_count(grid: &[Candidate]) -> usize {
    grid.iter().filter(|c| c.duplicate_of.is_none()).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interior_grid_has_nine_distinct_candidates_and_centre_4() {
        let g = candidate_grid(0.1, 0.05);
        assert_eq!(distinct_count(&g), 9);
        assert_eq!(g[CENTRE].action[2], 0.1);
        assert_eq!(g[CENTRE].action[6], 0.05);
        assert_eq!((g[CENTRE].dz, g[CENTRE].dg), (0.0, 0.0));
        // dz outer, dg inner.
        assert_eq!((g[0].dz, g[0].dg), (-0.06, -0.10));
        assert_eq!((g[1].dz, g[1].dg), (-0.06, 0.0));
        assert_eq!((g[3].dz, g[3].dg), (0.0, -0.10));
        assert_eq!((g[8].dz, g[8].dg), (0.06, 0.10));
        assert!((g[8].action[2] - 0.16).abs() < 1e-15);
        for c in &g {
            for d in [0, 1, 3, 4, 5] {
                assert_eq!(c.action[d], 0.0);
            }
            assert_eq!(c.sequence(), [c.action; 5]);
        }
    }

    #[test]
    fn clipping_duplicates_are_kept_and_counted() {
        // Feedback rate at its upper limit 0.35: +0.10 clips back onto the centre row.
        let g = candidate_grid(0.0, 0.35);
        assert_eq!(g.len(), 9);
        assert_eq!(g[2].action[6], 0.35);
        assert_eq!(g[2].duplicate_of, Some(1));
        assert_eq!(g[5].duplicate_of, Some(CENTRE));
        assert_eq!(g[8].duplicate_of, Some(7));
        assert_eq!(distinct_count(&g), 6);
        // Lower limit −0.25 and the vertical limit +0.6 together.
        let g = candidate_grid(0.6, -0.25);
        assert_eq!(g[0].action[6], -0.25);
        assert_eq!(g[1].duplicate_of, Some(0)); // (−0.06, 0) → (0.54, −0.25)
        assert_eq!(g[4].duplicate_of, Some(3)); // the centre itself can be a duplicate
        assert_eq!(g[6].duplicate_of, Some(3)); // (+0.06, −0.10) → (0.6, −0.25)
        assert_eq!(g[7].duplicate_of, Some(3));
        assert_eq!(g[8].duplicate_of, Some(5));
        // Distinct: (0.54, −0.25), (0.54, −0.15), (0.6, −0.25), (0.6, −0.15).
        assert_eq!(distinct_count(&g), 4);
        // A duplicate points to the first of its class, and every first is unmarked.
        for c in &g {
            if let Some(k) = c.duplicate_of {
                assert!(k < c.index && g[k].duplicate_of.is_none());
                assert_eq!(g[k].action, c.action);
            }
        }
    }
}
