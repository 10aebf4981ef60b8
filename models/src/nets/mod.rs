//! The study's networks on the `vtlift-learning` engine, exactly as the study specifies them
//! (layer by layer; the tests hold every parameter count to the study's and `vtlift params`
//! prints them), with PyTorch-style parameter names.
//!
//! Every network is a struct of modules plus a [`ParamStore`] returned by its constructor;
//! forward functions take a [`Graph`], the store, and batch inputs. Another store of the
//! same layout (a `clone()`, an EMA target, a loaded checkpoint) works with the same struct.
//!
//! | network | constructor | parameters |
//! |---|---|---:|
//! | world model | [`WorldModel::new`] | 652,157 |
//! | imagined-RL actor | [`WmActor::new`] | 33,282 |
//! | imagination value | [`WmValue::new`] | 33,153 |
//! | reactive encoder (one copy) | [`ReactiveEncoder::new`] | 151,408 |
//! | reactive Gaussian actor | [`ReactiveActor::new`] | 184,692 |
//! | reactive twin-Q | [`TwinQ::new`] | 350,578 |
//! | reactive value | [`ValueNet::new`] | 250,481 |
//! | target twin-Q | `twin_q_store.clone()`, frozen | 350,578 |
//!
//! Inputs: `rgb` u8 `[N, 9, 64, 64]` (three stacked RGB frames), `tactile` `[N, 3, 6]`,
//! `proprio` `[N, 3, 9]` (raw; each network normalises them with its buffers).

mod imagination;
mod reactive;
mod visual;
mod world_model;

pub use imagination::{WmActor, WmValue};
pub use reactive::{ReactiveActor, ReactiveEncoder, TwinQ, ValueNet};
pub use visual::VisualConv;
pub use world_model::{Decoded, Physical, WorldModel};

use vtlift_learning::nn::BufferId;
use vtlift_learning::{Graph, ImageBatch, ParamStore, Tensor, Var};

/// Frames of history in an observation.
pub const HISTORY: usize = 3;
/// Image channels: three stacked RGB frames.
pub const IMG_C: usize = 3 * HISTORY;
/// Image height and width.
pub const IMG_HW: usize = 64;
/// Tactile values per frame (per finger: normal, two shear).
pub const TACT: usize = 6;
/// Proprioceptive values per frame.
pub const PROP: usize = 9;
/// World-model action width (robosuite OSC_POSE).
pub const WM_ACT: usize = 7;
/// Policy action width (vertical motion, gripper).
pub const POLICY_ACT: usize = 2;
/// Latent width of the world model and of the reactive encoders' features.
pub const LATENT: usize = 128;
/// Convolution channels.
pub const CHANNELS: usize = 16;
/// SimNorm group size.
pub const SIMNORM: usize = 8;
/// ShiftAug padding (pixels).
pub const SHIFT_PAD: usize = 3;

/// Errors of the networks' entry points.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NetError {
    /// An input tensor has the wrong shape.
    #[error("{what}: expected shape {expected:?}, got {got:?}")]
    Input {
        /// Which input.
        what: &'static str,
        /// The shape required.
        expected: Vec<usize>,
        /// The shape given.
        got: Vec<usize>,
    },
    /// Buffer values that cannot be used (e.g. a non-positive std).
    #[error("invalid {what}: {reason}")]
    Invalid {
        /// Which value.
        what: &'static str,
        /// Why.
        reason: String,
    },
    /// An engine error (checkpoint I/O and the like).
    #[error(transparent)]
    Learning(#[from] vtlift_learning::Error),
}

/// Result alias of the networks.
pub type Result<T> = std::result::Result<T, NetError>;

pub(crate) fn expect_shape(what: &'static str, got: &[usize], expected: &[usize]) -> Result<()> {
    if got == expected {
        Ok(())
    } else {
        Err(NetError::Input {
            what,
            expected: expected.to_vec(),
            got: got.to_vec(),
        })
    }
}

/// Checks an observation batch and returns its size N.
pub(crate) fn check_obs(rgb: &ImageBatch, tactile: &Tensor, proprio: &Tensor) -> Result<usize> {
    let n = rgb.shape()[0];
    expect_shape("rgb", &rgb.shape(), &[n, IMG_C, IMG_HW, IMG_HW])?;
    expect_shape("tactile", tactile.shape(), &[n, HISTORY, TACT])?;
    expect_shape("proprio", proprio.shape(), &[n, HISTORY, PROP])?;
    Ok(n)
}

/// `(x − mean) / max(std, 1e-3)` per last-dimension entry, flattened to `[N, HISTORY·width]`;
/// all zeros when `zero` (the vision-only variant's tactile input).
pub(crate) fn normalise<'g>(
    g: &'g Graph,
    ps: &ParamStore,
    x: &Tensor,
    mean: BufferId,
    std: BufferId,
    zero: bool,
) -> Var<'g> {
    let n = x.shape()[0];
    let width = x.shape()[2];
    let (m, s) = (ps.buffer(mean).data(), ps.buffer(std).data());
    let data: Vec<f32> = if zero {
        vec![0.0; x.numel()]
    } else {
        x.data()
            .iter()
            .enumerate()
            .map(|(i, &v)| (v - m[i % width]) / s[i % width].max(1e-3))
            .collect()
    };
    g.constant(Tensor::new(&[n, HISTORY * width], data).expect("same element count"))
}

/// Writes a policy action `[N, 2]` into the world model's 7-dim action (index 2 =
/// vertical, index 6 = gripper; the rest zero).
pub fn expand_policy_action(a: &Tensor) -> Result<Tensor> {
    let n = a.shape().first().copied().unwrap_or(0);
    expect_shape("policy action", a.shape(), &[n, POLICY_ACT])?;
    let mut out = vec![0.0; n * WM_ACT];
    for i in 0..n {
        out[i * WM_ACT + 2] = a.data()[i * 2];
        out[i * WM_ACT + 6] = a.data()[i * 2 + 1];
    }
    Ok(Tensor::new(&[n, WM_ACT], out)?)
}

/// Registers `<prefix><name>_mean` (zeros) and `<prefix><name>_std` (ones) of `width`.
pub(crate) fn stat_buffers(
    ps: &mut ParamStore,
    prefix: &str,
    name: &str,
    width: usize,
) -> (BufferId, BufferId) {
    (
        ps.add_buffer(&format!("{prefix}{name}_mean"), Tensor::zeros(&[width])),
        ps.add_buffer(&format!("{prefix}{name}_std"), Tensor::ones(&[width])),
    )
}

/// Sets a mean/std buffer pair after checking width and that every std is finite and > 0.
pub(crate) fn set_stats(
    ps: &mut ParamStore,
    ids: (BufferId, BufferId),
    mean: &[f32],
    std: &[f32],
    what: &'static str,
) -> Result<()> {
    let width = ps.buffer(ids.0).numel();
    if mean.len() != width || std.len() != width {
        return Err(NetError::Input {
            what,
            expected: vec![width],
            got: vec![mean.len(), std.len()],
        });
    }
    if let Some(s) = std.iter().find(|s| !s.is_finite() || **s <= 0.0) {
        return Err(NetError::Invalid {
            what,
            reason: format!("std {s} must be finite and positive"),
        });
    }
    if mean.iter().any(|m| !m.is_finite()) {
        return Err(NetError::Invalid {
            what,
            reason: "mean must be finite".into(),
        });
    }
    ps.set_buffer(ids.0, Tensor::new(&[width], mean.to_vec())?)?;
    ps.set_buffer(ids.1, Tensor::new(&[width], std.to_vec())?)?;
    Ok(())
}

#[cfg(test)]
mod tests;

/// The training-action range, buffers `action_low` and `action_high` (`[2]`, initially
/// [−1, 1]), shared by the actors that map to it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ActionRange {
    low: BufferId,
    high: BufferId,
}

impl ActionRange {
    /// Registers the two buffers (their place in the store's order is the caller's).
    pub(crate) fn register(ps: &mut ParamStore) -> Self {
        Self {
            low: ps.add_buffer("action_low", Tensor::full(&[POLICY_ACT], -1.0)),
            high: ps.add_buffer("action_high", Tensor::ones(&[POLICY_ACT])),
        }
    }

    /// Sets the range: two values each, finite, `low < high`, inside [−1, 1].
    pub(crate) fn set(&self, ps: &mut ParamStore, low: &[f32], high: &[f32]) -> Result<()> {
        if low.len() != POLICY_ACT || high.len() != POLICY_ACT {
            return Err(NetError::Input {
                what: "action range",
                expected: vec![POLICY_ACT],
                got: vec![low.len(), high.len()],
            });
        }
        for (l, h) in low.iter().zip(high) {
            if !(l.is_finite() && h.is_finite() && *l < *h && *l >= -1.0 && *h <= 1.0) {
                return Err(NetError::Invalid {
                    what: "action range",
                    reason: format!("[{l}, {h}]"),
                });
            }
        }
        ps.set_buffer(self.low, Tensor::new(&[POLICY_ACT], low.to_vec())?)?;
        ps.set_buffer(self.high, Tensor::new(&[POLICY_ACT], high.to_vec())?)?;
        Ok(())
    }

    /// `(low, high)` as stored.
    pub(crate) fn get<'a>(&self, ps: &'a ParamStore) -> (&'a Tensor, &'a Tensor) {
        (ps.buffer(self.low), ps.buffer(self.high))
    }
}
