//! The injection filter: `max(0, F + e)` on the two normal channels at observations 42..=134.
use super::sample::Block;
use super::{BLOCK_LEN, NORMAL_CHANNELS, WINDOW_FIRST, WINDOW_LAST};
use serde::{Deserialize, Serialize};
use vtlift_sim::episode::TactileFilter;

/// What the injection did in one episode. Counts are of *finger-observations* (one
/// observation of one finger's normal channel), at most 2 × 93 = 186 per episode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct InjectionCounts {
    /// Finger-observations that received a residual.
    pub injected: usize,
    /// Those where `F + e < 0` was clipped to 0.
    pub clipped: usize,
    /// Those with true `F = 0` where the injected value is `> 0` (a synthetic contact).
    pub synthetic_contacts: usize,
    /// Those with true `F = 0` (no contact force on that finger).
    pub zero_true_force: usize,
}

impl std::ops::AddAssign for InjectionCounts {
    fn add_assign(&mut self, o: Self) {
        self.injected += o.injected;
        self.clipped += o.clipped;
        self.synthetic_contacts += o.synthetic_contacts;
        self.zero_true_force += o.zero_true_force;
    }
}

/// A [`TactileFilter`] adding one residual block per finger to the normal channels.
///
/// At observation `i ∈ 42..=134`, channel `3k` (finger `k`'s normal force, N) becomes
/// `max(0, F + blocks[k].residuals[i − 42])`; tangential channels and every other
/// observation are left as they are.
#[derive(Clone, Debug)]
pub struct ResidualInjector {
    residuals: [[f64; BLOCK_LEN]; 2],
    counts: InjectionCounts,
}

impl ResidualInjector {
    /// An injector for the two fingers' blocks.
    pub fn new(blocks: &[Block; 2]) -> Self {
        Self::from_residuals([blocks[0].residuals, blocks[1].residuals])
    }

    /// An injector from raw per-finger residuals (N), `residuals[k][i − 42]`.
    pub fn from_residuals(residuals: [[f64; BLOCK_LEN]; 2]) -> Self {
        ResidualInjector {
            residuals,
            counts: InjectionCounts::default(),
        }
    }

    /// What it did so far.
    pub fn counts(&self) -> InjectionCounts {
        self.counts
    }
}

impl TactileFilter for ResidualInjector {
    fn apply(&mut self, i: usize, tactile: &mut [f64; 6]) {
        if !(WINDOW_FIRST..=WINDOW_LAST).contains(&i) {
            return;
        }
        for (k, &ch) in NORMAL_CHANNELS.iter().enumerate() {
            let f = tactile[ch];
            let v = f + self.residuals[k][i - WINDOW_FIRST];
            self.counts.injected += 1;
            if f <= 0.0 {
                self.counts.zero_true_force += 1;
                if v > 0.0 {
                    self.counts.synthetic_contacts += 1;
                }
            }
            tactile[ch] = if v < 0.0 {
                self.counts.clipped += 1;
                0.0
            } else {
                v
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn injector() -> ResidualInjector {
        let mut r = [[0.0; BLOCK_LEN]; 2];
        for i in 0..BLOCK_LEN {
            r[0][i] = 0.5 + i as f64; // positive
            r[1][i] = -1.0 - i as f64; // negative
        }
        ResidualInjector::from_residuals(r)
    }

    #[test]
    fn only_the_normal_channels_and_only_observations_42_to_134_change() {
        let mut inj = injector();
        let base = [3.0, 0.25, -0.5, 2.0, -0.125, 0.75];
        for i in 0..=150 {
            let mut tac = base;
            inj.apply(i, &mut tac);
            if (42..=134).contains(&i) {
                let k = i - 42;
                assert_eq!(tac[0], 3.0 + 0.5 + k as f64, "obs {i}");
                assert_eq!(tac[3], (2.0 - 1.0 - k as f64).max(0.0), "obs {i}");
            } else {
                assert_eq!(tac[0], base[0], "obs {i}");
                assert_eq!(tac[3], base[3], "obs {i}");
            }
            for ch in [1, 2, 4, 5] {
                assert_eq!(tac[ch], base[ch], "tangential channel {ch} at obs {i}");
            }
        }
        let c = inj.counts();
        assert_eq!(c.injected, 2 * 93);
        // Finger 2: 2 − 1 − k < 0 for k ≥ 2.
        assert_eq!(c.clipped, 93 - 2);
        assert_eq!((c.synthetic_contacts, c.zero_true_force), (0, 0));
    }

    #[test]
    fn counts_synthetic_contacts_at_zero_true_force() {
        let mut inj = injector();
        for i in 42..=134 {
            let mut tac = [0.0; 6];
            inj.apply(i, &mut tac);
            assert!(tac[0] > 0.0);
            assert_eq!(tac[3], 0.0);
        }
        let c = inj.counts();
        assert_eq!(c.zero_true_force, 186);
        assert_eq!(c.synthetic_contacts, 93); // finger 1 only
        assert_eq!(c.clipped, 93); // finger 2 only
    }

    #[test]
    fn zero_residuals_leave_the_reading_bit_identical() {
        let mut inj = ResidualInjector::from_residuals([[0.0; BLOCK_LEN]; 2]);
        for i in 42..=134 {
            let v = [i as f64 * 0.013, 0.1, 0.2, 0.0, -0.3, 0.4];
            let mut tac = v;
            inj.apply(i, &mut tac);
            assert_eq!(tac.map(f64::to_bits), v.map(f64::to_bits));
        }
        assert_eq!(inj.counts().clipped + inj.counts().synthetic_contacts, 0);
    }
}
