//! Hyper-parameters of reactive BC + IQL (the study's defaults) (the input modality is [`crate::Modality`]).

use serde::{Deserialize, Serialize};

use super::{ReactiveError, Result};

pub use crate::Modality;

/// BC and IQL hyper-parameters. [`ReactiveConfig::study`] holds the study's values (§IV-C);
/// [`ReactiveConfig::smoke`] only shortens the run (fewer updates, smaller batches) for tests
/// and development.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReactiveConfig {
    /// BC updates (study: 2,000).
    pub bc_updates: usize,
    /// Validation normalised-action MSE every this many BC updates (and after the last);
    /// the minimum is kept (study preset: 50).
    pub bc_val_every: usize,
    /// IQL updates (study: 10,000); the final one is deployed.
    pub iql_updates: usize,
    /// Transitions per update, sampled uniformly with replacement (study: 256).
    pub batch: usize,
    /// Adam learning rate of every network, BC and IQL (study: 3e-4).
    pub lr: f32,
    /// Global gradient-norm clip of every update, BC and IQL (study: 10).
    pub grad_clip: f32,
    /// Value expectile τ (study: 0.7).
    pub expectile: f32,
    /// Inverse temperature β of the advantage weights exp(β·A) (study: 3).
    pub beta: f32,
    /// Maximum advantage weight (study: 100).
    pub weight_cap: f32,
    /// Discount γ (study: 0.95).
    pub discount: f32,
    /// Target-critic EMA rate (study: 0.005).
    pub target_ema: f32,
    /// Mean IQL losses are logged over windows of this many updates (study preset: 100).
    pub iql_log_every: usize,
}

impl ReactiveConfig {
    /// The study's values.
    pub fn study() -> Self {
        Self {
            bc_updates: 2_000,
            bc_val_every: 50,
            iql_updates: 10_000,
            batch: 256,
            lr: 3e-4,
            grad_clip: 10.0,
            expectile: 0.7,
            beta: 3.0,
            weight_cap: 100.0,
            discount: 0.95,
            target_ema: 0.005,
            iql_log_every: 100,
        }
    }

    /// A seconds-long run with the study's algorithm: 12 BC updates (validation every 4),
    /// 12 IQL updates, batch 16.
    pub fn smoke() -> Self {
        Self {
            bc_updates: 12,
            bc_val_every: 4,
            iql_updates: 12,
            batch: 16,
            iql_log_every: 4,
            ..Self::study()
        }
    }

    /// Tens of seconds on 2 cores: 100 BC updates (validation every 25), 100 IQL updates,
    /// batch 32; the study's algorithm otherwise.
    pub fn quick() -> Self {
        Self {
            bc_updates: 100,
            bc_val_every: 25,
            iql_updates: 100,
            batch: 32,
            iql_log_every: 25,
            ..Self::study()
        }
    }

    /// The configuration of preset `p`.
    pub fn of(p: crate::Preset) -> Self {
        p.pick([Self::study, Self::quick, Self::smoke])
    }

    /// Checks every value's range.
    pub fn validate(&self) -> Result<()> {
        let bad = |what: &str| Err(ReactiveError::Config(what.to_string()));
        if self.bc_updates == 0 || self.bc_val_every == 0 || self.batch == 0 {
            return bad("bc_updates, bc_val_every and batch must be positive");
        }
        if self.iql_log_every == 0 {
            return bad("iql_log_every must be positive");
        }
        let pos = [self.lr, self.grad_clip, self.beta, self.weight_cap];
        if pos.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return bad("lr, grad_clip, beta and weight_cap must be finite and positive");
        }
        if !(self.expectile > 0.0 && self.expectile < 1.0) {
            return bad("expectile must be in (0, 1)");
        }
        if !(self.discount >= 0.0 && self.discount <= 1.0) {
            return bad("discount must be in [0, 1]");
        }
        if !(self.target_ema > 0.0 && self.target_ema <= 1.0) {
            return bad("target_ema must be in (0, 1]");
        }
        Ok(())
    }
}

impl Default for ReactiveConfig {
    fn default() -> Self {
        Self::study()
    }
}
