//! Window batches as time-major tensors.

use rayon::prelude::*;
use vtlift_learning::{ImageBatch, Tensor};
use vtlift_sim::env::IMAGE_BYTES;

use super::episode::{Episode, RGB16_BYTES};
use super::load::Dataset;
use super::window::Window;
use super::{DataError, Result};
use crate::nets::{HISTORY, IMG_C, IMG_HW, PROP, TACT, WM_ACT};

/// A batch of B windows with K future steps, time-major: row `k·B + b` (or index
/// `[k, b, ..]`) is state k (observation `t_b + k`) of window b. Everything is in physical
/// units; the world-model loss normalises with [`super::NormStats`].
#[derive(Clone, Debug)]
pub struct WindowBatch {
    /// The windows, in batch order.
    pub windows: Vec<Window>,
    /// Future steps K.
    pub horizon: usize,
    /// Histories at the current observations, `[B, 9, 64, 64]` u8.
    pub rgb0: ImageBatch,
    /// Histories at the K future observations, `[K·B, 9, 64, 64]` (`None` when not
    /// requested: forecasts need none).
    pub rgb_future: Option<ImageBatch>,
    /// Tactile histories `[K+1, B, 3, 6]` (N).
    pub tactile: Tensor,
    /// Proprioception histories `[K+1, B, 3, 9]`.
    pub proprio: Tensor,
    /// Executed actions `[K, B, 7]`: `actions[t + k]`.
    pub action: Tensor,
    /// Endpoint-force targets `[K+1, B, 6]`: tactile of observation t + k (N).
    pub force: Tensor,
    /// Substep-peak targets `[K+1, B, 2]` (N).
    pub peak: Tensor,
    /// Relative-height targets `[K+1, B, 1]` (m).
    pub height: Tensor,
    /// Support targets `[K+1, B, 1]` (0/1).
    pub support: Tensor,
    /// Contact targets `[K+1, B, 2]` (0/1).
    pub contact: Tensor,
    /// Native-reward targets `[K+1, B, 1]`.
    pub reward: Tensor,
    /// 1 where a reward target exists (observation index ≥ 1), else 0; `[K+1, B, 1]`.
    pub reward_mask: Tensor,
    /// 16×16 RGB targets `[K+1, B, 3, 16, 16]` in [0, 1].
    pub rgb16: Tensor,
}

fn gather<const W: usize>(
    eps: &[&Episode],
    ts: &[usize],
    horizon: usize,
    f: impl Fn(&Episode, usize) -> [f32; W],
) -> Vec<f32> {
    let b = eps.len();
    let mut out = vec![0.0; (horizon + 1) * b * W];
    for k in 0..=horizon {
        for j in 0..b {
            let row = f(eps[j], ts[j] + k);
            out[(k * b + j) * W..][..W].copy_from_slice(&row);
        }
    }
    out
}

impl WindowBatch {
    /// Assembles `windows` of `ds` with K = `horizon` (histories front-padded at
    /// observation 0). `future_rgb`: also stack the future observations' images (for the
    /// latent-consistency target).
    pub fn build(
        ds: &Dataset,
        windows: &[Window],
        horizon: usize,
        future_rgb: bool,
    ) -> Result<WindowBatch> {
        let b = windows.len();
        if b == 0 {
            return Err(DataError::Empty("a batch of no windows".into()));
        }
        let mut eps = Vec::with_capacity(b);
        for w in windows {
            let e = ds.episodes.get(w.episode).ok_or_else(|| {
                DataError::Request(format!("window episode {} of {}", w.episode, ds.len()))
            })?;
            if w.t + horizon > e.n_actions() {
                return Err(DataError::Request(format!(
                    "{}: window at t = {} with K = {horizon} exceeds {} actions",
                    e.id,
                    w.t,
                    e.n_actions()
                )));
            }
            eps.push(e);
        }
        let ts: Vec<usize> = windows.iter().map(|w| w.t).collect();
        let k1 = horizon + 1;
        let hist_bytes = IMG_C * IMG_HW * IMG_HW;
        debug_assert_eq!(hist_bytes, HISTORY * IMAGE_BYTES);
        let steps = if future_rgb { k1 } else { 1 };
        let mut rgb = vec![0u8; steps * b * hist_bytes];
        let mut tactile = vec![0.0f32; k1 * b * HISTORY * TACT];
        let mut proprio = vec![0.0f32; k1 * b * HISTORY * PROP];
        let mut scratch_rgb = vec![0u8; hist_bytes];
        for k in 0..k1 {
            for j in 0..b {
                let row = k * b + j;
                let target = if k < steps {
                    &mut rgb[row * hist_bytes..(row + 1) * hist_bytes]
                } else {
                    &mut scratch_rgb[..]
                };
                eps[j].write_history(
                    ts[j] + k,
                    0,
                    target,
                    &mut tactile[row * HISTORY * TACT..(row + 1) * HISTORY * TACT],
                    &mut proprio[row * HISTORY * PROP..(row + 1) * HISTORY * PROP],
                );
            }
        }
        let mut action = vec![0.0f32; horizon * b * WM_ACT];
        for k in 0..horizon {
            for j in 0..b {
                action[(k * b + j) * WM_ACT..][..WM_ACT].copy_from_slice(eps[j].action(ts[j] + k));
            }
        }
        let mut rgb16 = vec![0.0f32; k1 * b * RGB16_BYTES];
        rgb16
            .par_chunks_mut(RGB16_BYTES)
            .enumerate()
            .for_each(|(row, out)| {
                let (k, j) = (row / b, row % b);
                let i = ts[j] + k;
                out.copy_from_slice(&eps[j].rgb16[i * RGB16_BYTES..(i + 1) * RGB16_BYTES]);
            });
        let force = gather::<TACT>(&eps, &ts, horizon, |e, i| {
            e.tactile_at(i).try_into().expect("6 values")
        });
        let peak = gather::<2>(&eps, &ts, horizon, |e, i| {
            [e.peak[2 * i], e.peak[2 * i + 1]]
        });
        let height = gather::<1>(&eps, &ts, horizon, |e, i| [e.height[i]]);
        let support = gather::<1>(&eps, &ts, horizon, |e, i| [e.support[i]]);
        let contact = gather::<2>(&eps, &ts, horizon, |e, i| {
            [e.contact[2 * i], e.contact[2 * i + 1]]
        });
        let reward = gather::<1>(&eps, &ts, horizon, |e, i| [e.reward[i]]);
        let reward_mask = gather::<1>(&eps, &ts, horizon, |_, i| [(i >= 1) as u8 as f32]);
        let (rgb0, rgb_future) = if future_rgb {
            let future = rgb.split_off(b * hist_bytes);
            (
                ImageBatch::new([b, IMG_C, IMG_HW, IMG_HW], rgb)?,
                Some(ImageBatch::new(
                    [horizon * b, IMG_C, IMG_HW, IMG_HW],
                    future,
                )?),
            )
        } else {
            (ImageBatch::new([b, IMG_C, IMG_HW, IMG_HW], rgb)?, None)
        };
        Ok(WindowBatch {
            windows: windows.to_vec(),
            horizon,
            rgb0,
            rgb_future,
            tactile: Tensor::new(&[k1, b, HISTORY, TACT], tactile)?,
            proprio: Tensor::new(&[k1, b, HISTORY, PROP], proprio)?,
            action: Tensor::new(&[horizon, b, WM_ACT], action)?,
            force: Tensor::new(&[k1, b, TACT], force)?,
            peak: Tensor::new(&[k1, b, 2], peak)?,
            height: Tensor::new(&[k1, b, 1], height)?,
            support: Tensor::new(&[k1, b, 1], support)?,
            contact: Tensor::new(&[k1, b, 2], contact)?,
            reward: Tensor::new(&[k1, b, 1], reward)?,
            reward_mask: Tensor::new(&[k1, b, 1], reward_mask)?,
            rgb16: Tensor::new(&[k1, b, 3, 16, 16], rgb16)?,
        })
    }

    /// Batch size B.
    pub fn size(&self) -> usize {
        self.windows.len()
    }

    /// Rows `k0 .. k0 + len` of a time-major tensor `[K+1, B, ..]`, as `[len·B, ..]`.
    pub fn steps(t: &Tensor, k0: usize, len: usize) -> Result<Tensor> {
        let s = t.shape();
        let per: usize = s[1..].iter().product();
        if k0 + len > s[0] {
            return Err(DataError::Request(format!(
                "steps {k0}..{} of a tensor with {} steps",
                k0 + len,
                s[0]
            )));
        }
        let mut shape = vec![len * s[1]];
        shape.extend_from_slice(&s[2..]);
        Ok(Tensor::new(
            &shape,
            t.data()[k0 * per..(k0 + len) * per].to_vec(),
        )?)
    }

    /// Tactile histories of state k, `[B, 3, 6]`.
    pub fn tactile_at(&self, k: usize) -> Result<Tensor> {
        Self::steps(&self.tactile, k, 1)
    }

    /// Proprioception histories of state k, `[B, 3, 9]`.
    pub fn proprio_at(&self, k: usize) -> Result<Tensor> {
        Self::steps(&self.proprio, k, 1)
    }

    /// Action k, `[B, 7]`.
    pub fn action_at(&self, k: usize) -> Result<Tensor> {
        Self::steps(&self.action, k, 1)
    }
}
