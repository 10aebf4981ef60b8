//! Hyper-parameters of WM-BC and WM-RL (the study's values) and a seconds-long preset.

use serde::{Deserialize, Serialize};

use super::{ImaginationError, Result};

/// WM-BC and WM-RL hyper-parameters. [`ImaginationConfig::study`] holds the study's values
/// (§IV-B); [`ImaginationConfig::smoke`] only shortens the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImaginationConfig {
    /// Preset name (`study`, `smoke` or `custom`).
    pub preset: String,
    /// BC updates (study: 1,000).
    pub bc_updates: usize,
    /// Imagined (RL) updates (study: 1,500).
    pub rl_updates: usize,
    /// Starts per update, sampled uniformly with replacement (study: 256).
    pub batch: usize,
    /// Adam learning rate of the actor, BC and RL (study: 2e-4).
    pub actor_lr: f32,
    /// Adam learning rate of the value network (study: 3e-4).
    pub value_lr: f32,
    /// Imagined steps per rollout H (study: 5).
    pub horizon: usize,
    /// Discount γ (study: 0.95).
    pub gamma: f32,
    /// EMA rate of the target value (study: 0.01).
    pub target_rate: f32,
    /// Weight of the mean squared deviation from the frozen BC prior (study: 2).
    pub bc_weight: f32,
    /// Global gradient-norm clip of each RL update, actor and value separately (10, as in
    /// the authors' release; BC is not clipped).
    pub grad_clip: f32,
    /// First encoded start (action index; study: 44, the takeover).
    pub start: usize,
    /// Distance between encoded starts (study: 2).
    pub stride: usize,
    /// The intervention boundary (study: 135): starts run to `boundary − horizon` (130), and
    /// a rollout that reaches it gets no bootstrap.
    pub boundary: usize,
    /// Mean losses are logged over windows of this many updates (study preset: 100).
    pub log_every: usize,
    /// Histories encoded per no-grad batch (memory only; no effect on results).
    pub encode_chunk: usize,
    /// Use at most this many training episodes, the first in file-name order (smoke, like
    /// the world model's smoke preset); `None`: all.
    pub max_episodes: Option<usize>,
}

impl ImaginationConfig {
    /// The study's values.
    pub fn study() -> Self {
        Self {
            preset: "study".into(),
            bc_updates: 1_000,
            rl_updates: 1_500,
            batch: 256,
            actor_lr: 2e-4,
            value_lr: 3e-4,
            horizon: 5,
            gamma: 0.95,
            target_rate: 0.01,
            bc_weight: 2.0,
            grad_clip: 10.0,
            start: vtlift_sim::protocol::TAKEOVER,
            stride: 2,
            boundary: vtlift_sim::protocol::CONTROL_END,
            log_every: 100,
            encode_chunk: 128,
            max_episodes: None,
        }
    }

    /// Seconds: 20 BC and 10 RL updates at batch 32 on at most 2 training episodes, logs
    /// every 5; every code path runs.
    pub fn smoke() -> Self {
        Self {
            preset: "smoke".into(),
            bc_updates: 20,
            rl_updates: 10,
            batch: 32,
            log_every: 5,
            max_episodes: Some(2),
            ..Self::study()
        }
    }

    /// Seconds on 2 cores: 200 BC and 100 RL updates at batch 64 on at most 24 training
    /// episodes (the `quick` collection); the study's algorithm otherwise.
    pub fn quick() -> Self {
        Self {
            preset: "quick".into(),
            bc_updates: 200,
            rl_updates: 100,
            batch: 64,
            log_every: 50,
            max_episodes: Some(24),
            ..Self::study()
        }
    }

    /// The configuration of preset `p`.
    pub fn of(p: crate::Preset) -> Self {
        p.pick([Self::study, Self::quick, Self::smoke])
    }

    /// Checks every value's range.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: &str| Err(ImaginationError::Config(m.to_string()));
        if self.batch == 0 || self.horizon == 0 || self.stride == 0 || self.log_every == 0 {
            return bad("batch, horizon, stride and log_every must be positive");
        }
        if self.encode_chunk == 0 {
            return bad("encode_chunk must be positive");
        }
        if self.start + self.horizon > self.boundary {
            return bad("start + horizon must not exceed the boundary");
        }
        let pos = [self.actor_lr, self.value_lr, self.grad_clip];
        if pos.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return bad("learning rates and grad_clip must be finite and positive");
        }
        if !(self.gamma >= 0.0 && self.gamma <= 1.0) {
            return bad("gamma must be in [0, 1]");
        }
        if !(self.target_rate > 0.0 && self.target_rate <= 1.0) {
            return bad("target_rate must be in (0, 1]");
        }
        if !(self.bc_weight >= 0.0 && self.bc_weight.is_finite()) {
            return bad("bc_weight must be finite and non-negative");
        }
        Ok(())
    }
}

impl Default for ImaginationConfig {
    fn default() -> Self {
        Self::study()
    }
}
