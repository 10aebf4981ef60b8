//! Hyper-parameters and presets.

use serde::{Deserialize, Serialize};

use super::loss::LossWeights;
use super::{Result, WmError};
use crate::data::{HORIZON, TRAIN_STRIDE, VAL_STRIDE};

pub use crate::Modality;

/// World-model training hyper-parameters (defaults: [`WmConfig::study`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WmConfig {
    /// Preset name (`study`, `smoke`, or `custom`).
    pub preset: String,
    /// Epochs over the training windows (25).
    pub epochs: usize,
    /// Windows per update (64).
    pub batch: usize,
    /// AdamW learning rate (3e-4).
    pub lr: f32,
    /// AdamW decoupled weight decay (1e-4).
    pub weight_decay: f32,
    /// Gradient-norm clip (20).
    pub clip: f32,
    /// EMA rate of the latent-consistency target (0.01).
    pub ema: f32,
    /// Predicted future steps K (5).
    pub horizon: usize,
    /// Training window stride (3).
    pub train_stride: usize,
    /// Validation window stride (5).
    pub val_stride: usize,
    /// ShiftAug (pad 3) on the online encoder's images during training (on).
    pub shift_aug: bool,
    /// The loss weights of Eq. (4).
    pub weights: LossWeights,
    /// Use at most this many training and validation episodes each (smoke); `None`: all.
    pub max_episodes_per_split: Option<usize>,
    /// Stop each epoch after this many updates (smoke); `None`: one pass.
    pub max_updates_per_epoch: Option<usize>,
    /// Validate on at most this many windows (smoke); `None`: all.
    pub max_val_windows: Option<usize>,
}

impl Default for WmConfig {
    fn default() -> Self {
        Self::study()
    }
}

impl WmConfig {
    /// The study's configuration.
    pub fn study() -> Self {
        Self {
            preset: "study".into(),
            epochs: 25,
            batch: 64,
            lr: 3e-4,
            weight_decay: 1e-4,
            clip: 20.0,
            ema: 0.01,
            horizon: HORIZON,
            train_stride: TRAIN_STRIDE,
            val_stride: VAL_STRIDE,
            shift_aug: true,
            weights: LossWeights::default(),
            max_episodes_per_split: None,
            max_updates_per_epoch: None,
            max_val_windows: None,
        }
    }

    /// Seconds: 2 epochs of 3 updates at batch 8 on at most 2 episodes per split,
    /// validation on 16 windows. Every code path of [`WmConfig::study`] runs.
    pub fn smoke() -> Self {
        Self {
            preset: "smoke".into(),
            epochs: 2,
            batch: 8,
            max_episodes_per_split: Some(2),
            max_updates_per_epoch: Some(3),
            max_val_windows: Some(16),
            ..Self::study()
        }
    }

    /// A minute on 2 cores: 5 epochs at batch 32 on at most 24 training / 6 validation
    /// episodes (the `quick` collection), validation on 128 windows. Real, small training.
    pub fn quick() -> Self {
        Self {
            preset: "quick".into(),
            epochs: 5,
            batch: 32,
            max_episodes_per_split: Some(24),
            max_val_windows: Some(128),
            ..Self::study()
        }
    }

    /// The configuration of preset `p`.
    pub fn of(p: crate::Preset) -> Self {
        p.pick([Self::study, Self::quick, Self::smoke])
    }

    /// Rejects configurations that cannot run.
    pub fn check(&self) -> Result<()> {
        let bad = |m: &str| Err(WmError::Config(m.into()));
        if self.epochs == 0 || self.batch == 0 || self.horizon == 0 {
            return bad("epochs, batch and horizon must be positive");
        }
        if self.train_stride == 0 || self.val_stride == 0 {
            return bad("strides must be positive");
        }
        let positive = self.lr > 0.0 && self.clip > 0.0 && self.ema > 0.0 && self.ema <= 1.0;
        if !positive {
            return bad("lr and clip must be positive and ema in (0, 1]");
        }
        if !(self.weight_decay >= 0.0) {
            return bad("weight decay must be non-negative");
        }
        Ok(())
    }
}
