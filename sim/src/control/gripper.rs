//! The study's continuous gripper-rate interface (robosuite's Panda gripper with the sign
//! replaced by a continuous rate).
//!
//! An internal state c = (c1, c2) ∈ [−1, 1]², zero after every reset, moves once per action:
//! c ← clip(c + (−1, +1) · 0.2 · clip(a6, −1, 1), −1, 1). The finger position-actuator
//! targets are ctrl_i = mid_i + half_i · c_i over each actuator's control range, i.e.
//! ctrl1 = 0.02 + 0.02 c1 ∈ [0, 0.04] m and ctrl2 = −0.02 + 0.02 c2 ∈ [−0.04, 0] m.
//! a6 > 0 closes, a6 < 0 opens, a6 = 0 holds; the full stroke takes 10 actions at |a6| = 1.

/// robosuite 1.5.1 `PandaGripper.speed`: state change per action at |a6| = 1.
pub const GRIPPER_SPEED: f64 = 0.2;

/// The gripper-rate state and its mapping to finger targets.
#[derive(Clone, Debug, PartialEq)]
pub struct GripperRate {
    c: [f64; 2],
    ranges: [[f64; 2]; 2],
}

impl GripperRate {
    /// A gripper whose two actuators have control ranges `ranges` (m), state zero.
    pub fn new(ranges: [[f64; 2]; 2]) -> Self {
        GripperRate {
            c: [0.0; 2],
            ranges,
        }
    }

    /// The Panda's ranges: finger 1 [0, 0.04] m, finger 2 [−0.04, 0] m.
    pub fn panda() -> Self {
        Self::new([[0.0, 0.04], [-0.04, 0.0]])
    }

    /// Back to c = 0.
    pub fn reset(&mut self) {
        self.c = [0.0; 2];
    }

    /// Applies one action's gripper rate (non-finite rates must be rejected by the caller).
    pub fn apply(&mut self, rate: f64) {
        let r = rate.clamp(-1.0, 1.0);
        self.c[0] = (self.c[0] - GRIPPER_SPEED * r).clamp(-1.0, 1.0);
        self.c[1] = (self.c[1] + GRIPPER_SPEED * r).clamp(-1.0, 1.0);
    }

    /// The internal state c.
    pub fn state(&self) -> [f64; 2] {
        self.c
    }

    /// Restores a saved state.
    pub fn set_state(&mut self, c: [f64; 2]) {
        self.c = [c[0].clamp(-1.0, 1.0), c[1].clamp(-1.0, 1.0)];
    }

    /// Finger targets (m) for the current state, clipped to the control ranges.
    pub fn targets(&self) -> [f64; 2] {
        let mut t = [0.0; 2];
        for k in 0..2 {
            let [lo, hi] = self.ranges[k];
            let mid = 0.5 * (lo + hi);
            let half = 0.5 * (hi - lo);
            t[k] = (mid + half * self.c[k]).clamp(lo, hi);
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_moves_targets_by_4mm_per_full_action_and_saturates() {
        let mut g = GripperRate::panda();
        assert_eq!(g.targets(), [0.02, -0.02]);
        g.apply(1.0); // close
        let t = g.targets();
        assert!((t[0] - 0.016).abs() < 1e-12 && (t[1] + 0.016).abs() < 1e-12);
        g.apply(-0.5); // open by half a step
        assert!((g.targets()[0] - 0.018).abs() < 1e-12);
        for _ in 0..20 {
            g.apply(-3.0); // clipped to -1
        }
        assert_eq!(g.state(), [1.0, -1.0]);
        assert_eq!(g.targets(), [0.04, -0.04]);
        // Full stroke open -> closed in 10 actions.
        for _ in 0..10 {
            g.apply(1.0);
        }
        assert!(g.targets()[0].abs() < 1e-12 && g.targets()[1].abs() < 1e-12);
        g.apply(0.0);
        assert!(g.targets()[0].abs() < 1e-12);
    }
}
