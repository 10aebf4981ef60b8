//! The study's scripted policy (protocol §9).
//!
//! It is called once per action for every method, so its noise stream is identical across
//! methods. With target := g* (the grasp target from the privileged initial box pose):
//!
//! | t | target z += | target x += | gripper rate |
//! |---|---|---|---|
//! | 0–21 | 0.065 | 0 | −1 |
//! | 22–43 | 0 | 0 | −1 |
//! | 44–61 | 0 | 0 | grip_rate |
//! | 62–77 | probe · ½(1 − cos(π (t − 62)/16)) | 0 | 0.25 grip_rate; behaviour 1 and 68 ≤ t < 72: −0.18 |
//! | 78–111 | probe + (t − 78)/34 · lift_height | 0 | behaviour 2: 0.03; else 0.25 grip_rate; behaviour 3 and 92 ≤ t < 97: −0.20 |
//! | 112–134 | lift_height | 0.008 sin(0.4 (t − 112)) | behaviour 1 or 2: 0.02; else 0.15 grip_rate |
//! | 135–149 | max(0, 1 − (t − 135)/15) · lift_height | 0 | 0.1 grip_rate |
//!
//! a\[0:3\] = clip(12 (target − eef), ±0.6); for 62 ≤ t < 135, a\[0:2\] += noise_xy and
//! a\[2\] += noise_z; a\[3:6\] = 0; a\[6\] = rate; a = clip(a, −1, 1). `eef` is the grip-site
//! position of the latest observation. (During 44 ≤ t < 135 the protocol zeroes dims 0, 1, 3, 4,
//! 5 of whatever is executed, so only noise_z reaches the arm.)
use super::noise::ScriptNoise;
use crate::condition::Condition;

/// Gain from target error (m) to action units.
pub const TRACK_GAIN: f64 = 12.0;
/// Magnitude limit of the tracking action.
pub const TRACK_LIMIT: f64 = 0.6;

/// The scripted policy of one episode.
#[derive(Clone, Debug)]
pub struct Script {
    target: [f64; 3],
    grip_rate: f64,
    probe: f64,
    lift_height: f64,
    behavior: u8,
    noise: ScriptNoise,
}

impl Script {
    /// The script of `condition`, with the study's noise for its seed.
    pub fn new(condition: &Condition) -> Self {
        Self::with_noise(condition, ScriptNoise::for_seed(condition.seed))
    }

    /// The script with explicit noise.
    pub fn with_noise(condition: &Condition, noise: ScriptNoise) -> Self {
        Script {
            target: condition.grasp_target(),
            grip_rate: condition.grip_rate,
            probe: condition.probe_amplitude,
            lift_height: condition.lift_height,
            behavior: condition.behavior,
            noise,
        }
    }

    /// The target offset (dx, dz) and gripper rate of action t.
    pub fn schedule(&self, t: usize) -> (f64, f64, f64) {
        let g = self.grip_rate;
        let b = self.behavior;
        let pi = std::f64::consts::PI;
        match t {
            0..=21 => (0.0, 0.065, -1.0),
            22..=43 => (0.0, 0.0, -1.0),
            44..=61 => (0.0, 0.0, g),
            62..=77 => {
                let dz = self.probe * 0.5 * (1.0 - (pi * (t as f64 - 62.0) / 16.0).cos());
                let rate = if b == 1 && (68..72).contains(&t) {
                    -0.18
                } else {
                    0.25 * g
                };
                (0.0, dz, rate)
            }
            78..=111 => {
                let dz = self.probe + (t as f64 - 78.0) / 34.0 * self.lift_height;
                let rate = if b == 2 {
                    0.03
                } else if b == 3 && (92..97).contains(&t) {
                    -0.20
                } else {
                    0.25 * g
                };
                (0.0, dz, rate)
            }
            112..=134 => {
                let dx = 0.008 * (0.4 * (t as f64 - 112.0)).sin();
                let rate = if b == 1 || b == 2 { 0.02 } else { 0.15 * g };
                (dx, self.lift_height, rate)
            }
            _ => {
                let f = (1.0 - (t as f64 - 135.0) / 15.0).max(0.0);
                (0.0, f * self.lift_height, 0.1 * g)
            }
        }
    }

    /// The full 7-D scripted action at t given the grip-site position `eef` (m, world).
    pub fn action(&self, t: usize, eef: &[f64; 3]) -> [f64; 7] {
        let (dx, dz, rate) = self.schedule(t);
        let target = [self.target[0] + dx, self.target[1], self.target[2] + dz];
        let mut a = [0.0; 7];
        for k in 0..3 {
            a[k] = (TRACK_GAIN * (target[k] - eef[k])).clamp(-TRACK_LIMIT, TRACK_LIMIT);
        }
        if (62..135).contains(&t) {
            let n = self.noise.at(t);
            a[0] += n[0];
            a[1] += n[1];
            a[2] += n[2];
        }
        a[6] = rate;
        a.map(|v| v.clamp(-1.0, 1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cond(behavior: u8) -> Condition {
        let mut c = crate::condition::study_test_conditions()[0].clone();
        c.behavior = behavior;
        c.grip_rate = 0.65;
        c
    }

    #[test]
    fn schedule_follows_the_table() {
        let s = Script::new(&cond(0));
        assert_eq!(s.schedule(0), (0.0, 0.065, -1.0));
        assert_eq!(s.schedule(43), (0.0, 0.0, -1.0));
        assert_eq!(s.schedule(44).2, 0.65);
        assert!((s.schedule(70).2 - 0.25 * 0.65).abs() < 1e-15);
        let (_, dz, _) = s.schedule(78);
        assert!((dz - s.probe).abs() < 1e-15);
        assert!((s.schedule(112).1 - s.lift_height).abs() < 1e-15);
        assert!((s.schedule(135).1 - s.lift_height).abs() < 1e-15);
        assert_eq!(s.schedule(149).1, s.lift_height * (1.0 - 14.0 / 15.0));
        assert_eq!(s.schedule(149).2, 0.1 * 0.65);
        let b1 = Script::new(&cond(1));
        assert_eq!(b1.schedule(68).2, -0.18);
        assert_eq!(b1.schedule(72).2, 0.25 * 0.65);
        assert_eq!(b1.schedule(120).2, 0.02);
        let b2 = Script::new(&cond(2));
        assert_eq!(b2.schedule(90).2, 0.03);
        let b3 = Script::new(&cond(3));
        assert_eq!(b3.schedule(92).2, -0.20);
        assert_eq!(b3.schedule(97).2, 0.25 * 0.65);
    }

    #[test]
    fn action_tracks_and_adds_noise_only_in_62_to_134() {
        let c = cond(0);
        let s = Script::new(&c);
        let g = c.grasp_target();
        let eef = [g[0], g[1], g[2]];
        let a = s.action(30, &eef);
        assert_eq!(a[..3], [0.0, 0.0, 0.0]);
        let far = [g[0] - 1.0, g[1], g[2]];
        assert_eq!(s.action(30, &far)[0], 0.6);
        let n = ScriptNoise::for_seed(c.seed).at(62);
        let a = s.action(62, &eef);
        assert_eq!(a[2], (TRACK_GAIN * 0.0).clamp(-0.6, 0.6) + n[2]);
        assert_eq!(a[3..6], [0.0; 3]);
    }
}
