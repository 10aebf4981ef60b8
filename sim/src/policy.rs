//! The `Policy` trait and the study's fixed controllers: script, force feedback (FFB), the
//! reactive base and its measured-force guard.
//!
//! A policy is queried at actions t = 42..134 with the history of its last three observations
//! (front-padded by repeating the first) and returns the two controlled action dims: vertical
//! motion a\[2\] and gripper rate a\[6\]. Replies at t = 42, 43 warm the history and are ignored;
//! from t = 44 they replace the script's. Learned and fixed controllers are interchangeable.
use crate::env::PolicyView;
use crate::error::Result;
use crate::protocol::{FFB_TARGET_N, FORCE_BUDGET_N};
use std::collections::VecDeque;

/// One frame of a policy's history.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Frame {
    /// 64 × 64 × 3 image, row 0 on top (present when the policy needs RGB).
    pub rgb: Option<Vec<u8>>,
    /// Tactile reading as the policy sees it (N).
    pub tactile: [f64; 6],
    /// Proprioception.
    pub proprio: [f64; 9],
}

impl Frame {
    /// A frame from an observation's policy view.
    pub fn from_view(v: &PolicyView<'_>) -> Frame {
        Frame {
            rgb: v.rgb.map(<[u8]>::to_vec),
            tactile: *v.tactile,
            proprio: *v.proprio,
        }
    }
}

/// The last [`crate::protocol::HISTORY`] frames, oldest first.
#[derive(Clone, Debug, Default)]
pub struct History {
    frames: VecDeque<Frame>,
}

impl History {
    /// An empty history.
    pub fn new() -> Self {
        History::default()
    }

    /// Appends a frame; the first frame fills every slot (front padding).
    pub fn push(&mut self, f: Frame) {
        if self.frames.is_empty() {
            for _ in 0..crate::protocol::HISTORY - 1 {
                self.frames.push_back(f.clone());
            }
        }
        self.frames.push_back(f);
        while self.frames.len() > crate::protocol::HISTORY {
            self.frames.pop_front();
        }
    }

    /// The frames, oldest first (empty before the first push).
    pub fn frames(&self) -> impl Iterator<Item = &Frame> {
        self.frames.iter()
    }

    /// The newest frame.
    pub fn last(&self) -> Option<&Frame> {
        self.frames.back()
    }

    /// Number of frames held.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// Whether no frame was pushed yet.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }
}

/// What a policy is given at one query.
#[derive(Clone, Copy, Debug)]
pub struct PolicyInput<'a> {
    /// Action index t (42..=134).
    pub t: usize,
    /// The common intervention-start indicator (t ≥ 44); adaptive controllers may use it.
    pub control_active: bool,
    /// The last three observations' policy views.
    pub history: &'a History,
    /// The common scripted command for this step. Privileged (it is computed from the true
    /// initial box pose): only the script and FFB baselines use it.
    pub script_action: &'a [f64; 7],
}

/// A policy's reply.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reply {
    /// Vertical action a\[2\] and gripper rate a\[6\], each in [−1, 1].
    pub action: [f64; 2],
    /// The measured-force guard changed or would change this action.
    pub guard_intervened: bool,
    /// A model-assisted selector found no feasible candidate and used its base.
    pub model_fallback: bool,
}

/// A controller of the intervention window.
pub trait Policy: Send {
    /// The method name used in records (e.g. `script`, `ffb`, `reactive-guard`).
    fn name(&self) -> String;
    /// Where its behaviour comes from (recorded in every record's provenance): a fixed
    /// controller by default; learned policies list the checkpoints they loaded.
    fn source(&self) -> crate::provenance::PolicySource {
        crate::provenance::PolicySource::fixed(self.name())
    }
    /// Called at the start of every episode.
    fn reset(&mut self) {}
    /// Whether the policy needs camera images (so the environment renders).
    fn needs_rgb(&self) -> bool {
        false
    }
    /// The reply to one query.
    fn act(&mut self, input: &PolicyInput<'_>) -> Result<Reply>;
    /// What the policy weighed for its last reply, for explorers and teaching (e.g. a
    /// selector's scored candidates); `None` for policies with nothing to show.
    fn last_decision(&self) -> Option<serde_json::Value> {
        None
    }
}

/// The script baseline: keeps its own vertical and gripper commands.
#[derive(Clone, Debug, Default)]
pub struct ScriptPolicy;

impl Policy for ScriptPolicy {
    fn name(&self) -> String {
        "script".into()
    }
    fn act(&mut self, input: &PolicyInput<'_>) -> Result<Reply> {
        Ok(Reply {
            action: [input.script_action[2], input.script_action[6]],
            ..Reply::default()
        })
    }
}

/// Force-feedback gains: a6 = clip(0.12 (5 − mean normal), −0.25, 0.35).
pub const FORCE_GAIN: f64 = 0.12;
/// Lower limit of the feedback gripper rate.
pub const GRIP_LOW: f64 = -0.25;
/// Upper limit of the feedback gripper rate.
pub const GRIP_HIGH: f64 = 0.35;

/// The feedback gripper rate for normals `n1`, `n2` (N).
pub fn feedback_rate(n1: f64, n2: f64) -> f64 {
    (FORCE_GAIN * (FFB_TARGET_N - 0.5 * (n1 + n2))).clamp(GRIP_LOW, GRIP_HIGH)
}

/// The FFB baseline: the script's vertical command, the gripper on 5 N force feedback.
#[derive(Clone, Debug, Default)]
pub struct FfbPolicy;

impl Policy for FfbPolicy {
    fn name(&self) -> String {
        "ffb".into()
    }
    fn act(&mut self, input: &PolicyInput<'_>) -> Result<Reply> {
        let tac = &input
            .history
            .last()
            .expect("history has the current frame")
            .tactile;
        Ok(Reply {
            action: [input.script_action[2], feedback_rate(tac[0], tac[3])],
            ..Reply::default()
        })
    }
}

/// Vertical gain of the reactive base.
pub const VERTICAL_GAIN: f64 = 12.0;
/// Vertical command limit.
pub const VERTICAL_LIMIT: f64 = 0.6;
/// Grip-site lift of the reactive base relative to its first active observation (m).
pub const TARGET_EEF_LIFT_M: f64 = 0.14;
/// Active steps before the lift ramp starts.
pub const GRASP_STEPS: usize = 18;
/// Length of the lift ramp (active steps).
pub const LIFT_RAMP_STEPS: usize = 50;
/// Upward motion stops when either normal is below this (N).
pub const MIN_BILATERAL_NORMAL_N: f64 = 0.25;
/// The guard acts at this normal force: budget − 0.75 N.
pub const GUARD_THRESHOLD_N: f64 = FORCE_BUDGET_N - 0.75;

/// State of the reactive base: active steps so far and the first active grip-site height.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReactiveBase {
    k: usize,
    z0: Option<f64>,
}

impl ReactiveBase {
    /// Active steps so far (0 at t = 44).
    pub fn k(&self) -> usize {
        self.k
    }

    /// The raw (unguarded) base action for the latest tactile and proprioception.
    pub fn raw(&mut self, tactile: &[f64; 6], proprio: &[f64; 9]) -> [f64; 2] {
        let z0 = *self.z0.get_or_insert(proprio[2]);
        let lam = ((self.k as f64 - GRASP_STEPS as f64) / LIFT_RAMP_STEPS as f64).clamp(0.0, 1.0);
        let target = z0 + TARGET_EEF_LIFT_M * lam;
        let mut a2 = (VERTICAL_GAIN * (target - proprio[2])).clamp(-VERTICAL_LIMIT, VERTICAL_LIMIT);
        let n = [tactile[0].max(0.0), tactile[3].max(0.0)];
        if n[0].min(n[1]) < MIN_BILATERAL_NORMAL_N {
            a2 = a2.min(0.0);
        }
        [a2, feedback_rate(n[0], n[1])]
    }

    /// Counts one executed active step.
    pub fn advance(&mut self) {
        self.k += 1;
    }
}

/// The measured-force guard: opens at −0.25 and stops upward motion when either current normal
/// reaches 7.25 N. Returns the guarded action and whether the guard acted.
pub fn guard(action: [f64; 2], tactile: &[f64; 6]) -> ([f64; 2], bool) {
    if tactile[0].max(tactile[3]) >= GUARD_THRESHOLD_N {
        ([action[0].min(0.0), GRIP_LOW], true)
    } else {
        (action, false)
    }
}

/// The reactive base controller, with or without the guard.
#[derive(Clone, Debug, Default)]
pub struct ReactivePolicy {
    guarded: bool,
    base: ReactiveBase,
}

impl ReactivePolicy {
    /// The reactive base; `guarded` adds the measured-force guard.
    pub fn new(guarded: bool) -> Self {
        ReactivePolicy {
            guarded,
            base: ReactiveBase::default(),
        }
    }
}

impl Policy for ReactivePolicy {
    fn name(&self) -> String {
        if self.guarded {
            "reactive-guard"
        } else {
            "reactive"
        }
        .into()
    }
    fn reset(&mut self) {
        self.base = ReactiveBase::default();
    }
    fn act(&mut self, input: &PolicyInput<'_>) -> Result<Reply> {
        let f = input.history.last().expect("history has the current frame");
        if !input.control_active {
            return Ok(Reply::default());
        }
        let raw = self.base.raw(&f.tactile, &f.proprio);
        self.base.advance();
        let (action, hit) = if self.guarded {
            guard(raw, &f.tactile)
        } else {
            (raw, false)
        };
        Ok(Reply {
            action,
            guard_intervened: hit,
            model_fallback: false,
        })
    }
}

/// A fixed controller by its method name: `script`, `ffb`, `reactive`, `reactive-guard`.
pub fn fixed(name: &str) -> Option<Box<dyn Policy>> {
    Some(match name {
        "script" => Box::new(ScriptPolicy),
        "ffb" | "force_feedback" => Box::new(FfbPolicy),
        "reactive" | "reactive_no_guard" => Box::new(ReactivePolicy::new(false)),
        "reactive-guard" | "reactive_guard" => Box::new(ReactivePolicy::new(true)),
        _ => return None,
    })
}

/// The fixed controllers' names.
pub const FIXED_METHODS: [&str; 4] = ["script", "ffb", "reactive", "reactive-guard"];

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(n1: f64, n2: f64, z: f64) -> Frame {
        Frame {
            rgb: None,
            tactile: [n1, 0.0, 0.0, n2, 0.0, 0.0],
            proprio: [0.0, 0.0, z, 0.0, 0.0, 0.0, 1.0, 0.02, -0.02],
        }
    }

    #[test]
    fn history_is_front_padded_and_keeps_three() {
        let mut h = History::new();
        h.push(frame(1.0, 0.0, 0.0));
        assert_eq!(h.len(), 3);
        assert!(h.frames().all(|f| f.tactile[0] == 1.0));
        h.push(frame(2.0, 0.0, 0.0));
        h.push(frame(3.0, 0.0, 0.0));
        h.push(frame(4.0, 0.0, 0.0));
        let v: Vec<f64> = h.frames().map(|f| f.tactile[0]).collect();
        assert_eq!(v, [2.0, 3.0, 4.0]);
    }

    #[test]
    fn reactive_base_ramps_after_18_steps_and_needs_bilateral_contact() {
        let mut b = ReactiveBase::default();
        let f = frame(5.0, 5.0, 1.0);
        for _ in 0..18 {
            let a = b.raw(&f.tactile, &f.proprio);
            assert_eq!(a, [0.0, 0.0]);
            b.advance();
        }
        b.advance(); // k = 19: λ = 1/50, target 1.0028
        let a = b.raw(&f.tactile, &f.proprio);
        assert!((a[0] - 12.0 * 0.14 / 50.0).abs() < 1e-12);
        // One finger below 0.25 N: no upward motion.
        let a = b.raw(&[5.0, 0.0, 0.0, 0.2, 0.0, 0.0], &f.proprio);
        assert_eq!(a[0], 0.0);
        // Feedback rate limits.
        assert_eq!(feedback_rate(0.0, 0.0), 0.35);
        assert_eq!(feedback_rate(20.0, 20.0), -0.25);
        assert!((feedback_rate(4.0, 5.0) - 0.12 * 0.5).abs() < 1e-12);
    }

    #[test]
    fn guard_acts_at_7_25_n() {
        let (a, hit) = guard([0.3, 0.2], &[7.25, 0.0, 0.0, 1.0, 0.0, 0.0]);
        assert!(hit);
        assert_eq!(a, [0.0, -0.25]);
        let (a, hit) = guard([-0.3, 0.2], &[1.0, 0.0, 0.0, 7.2499, 0.0, 0.0]);
        assert!(!hit);
        assert_eq!(a, [-0.3, 0.2]);
    }
}
