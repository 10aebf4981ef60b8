//! The world-model loss of the study's Eq. (4).
//!
//! Over the K + 1 supervised states (the initial decoded state and K predicted ones):
//!
//! ```text
//! L = L_F + L_p + L_h + w_S·L_S + w_C·L_C + w_r·L_r + w_I·L_I + w_z·L_z
//!   w_S = w_C = 0.25, w_r = 0.5, w_I = 0.5, w_z = 20
//! ```
//!
//! * `L_F`, `L_p`, `L_h`: mean smooth-L1 (Huber, β = 1) between the decoded endpoint force
//!   (6), peak (2) and height (1) and their targets normalised with the training
//!   statistics.
//! * `L_r`: the same on the normalised native reward, averaged over the states that have a
//!   reward (observation index ≥ 1).
//! * `L_S`, `L_C`: mean binary cross-entropy of the support and contact logits.
//! * `L_I`: mean squared error of the sigmoid 3×16×16 image against the area-pooled
//!   newest frame / 255.
//! * `L_z`: mean squared error between the K predicted latents and the stop-gradient
//!   latents the EMA target world model encodes from the K future observations.
//!
//! Checkpoints are selected on [`LossTerms::selection`] = the total without `w_z·L_z`.

use serde::{Deserialize, Serialize};
use vtlift_learning::{Graph, Tensor, Var};

use crate::data::{NormStats, WindowBatch};
use crate::nets::Decoded;

/// Weights of Eq. (4) (force, peak and height have weight 1 in the study).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LossWeights {
    /// Endpoint force (1).
    pub force: f32,
    /// Substep peak (1).
    pub peak: f32,
    /// Relative height (1).
    pub height: f32,
    /// Support BCE (0.25).
    pub support: f32,
    /// Contact BCE (0.25).
    pub contact: f32,
    /// Native reward (0.5).
    pub reward: f32,
    /// 16×16 image MSE (0.5).
    pub image: f32,
    /// Latent consistency (20).
    pub latent: f32,
}

impl Default for LossWeights {
    fn default() -> Self {
        Self {
            force: 1.0,
            peak: 1.0,
            height: 1.0,
            support: 0.25,
            contact: 0.25,
            reward: 0.5,
            image: 0.5,
            latent: 20.0,
        }
    }
}

/// Unweighted loss terms (values).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LossTerms {
    /// `L_F`.
    pub force: f64,
    /// `L_p`.
    pub peak: f64,
    /// `L_h`.
    pub height: f64,
    /// `L_S`.
    pub support: f64,
    /// `L_C`.
    pub contact: f64,
    /// `L_r`.
    pub reward: f64,
    /// `L_I`.
    pub image: f64,
    /// `L_z`.
    pub latent: f64,
}

impl LossTerms {
    /// The weighted sum, Eq. (4).
    pub fn total(&self, w: &LossWeights) -> f64 {
        self.selection(w) + w.latent as f64 * self.latent
    }

    /// The weighted sum without the latent term (checkpoint selection).
    pub fn selection(&self, w: &LossWeights) -> f64 {
        w.force as f64 * self.force
            + w.peak as f64 * self.peak
            + w.height as f64 * self.height
            + w.support as f64 * self.support
            + w.contact as f64 * self.contact
            + w.reward as f64 * self.reward
            + w.image as f64 * self.image
    }

    /// `self + k·other` term by term (for running means).
    pub fn add_scaled(&mut self, other: &LossTerms, k: f64) {
        self.force += k * other.force;
        self.peak += k * other.peak;
        self.height += k * other.height;
        self.support += k * other.support;
        self.contact += k * other.contact;
        self.reward += k * other.reward;
        self.image += k * other.image;
        self.latent += k * other.latent;
    }
}

/// Targets of a batch, normalised with the training statistics; time-major `[K+1, B, ..]`.
#[derive(Clone, Debug)]
pub struct NormTargets {
    /// Normalised endpoint force `[K+1, B, 6]`.
    pub force: Tensor,
    /// Normalised peak `[K+1, B, 2]`.
    pub peak: Tensor,
    /// Normalised height `[K+1, B, 1]`.
    pub height: Tensor,
    /// Support `[K+1, B, 1]` (0/1).
    pub support: Tensor,
    /// Contact `[K+1, B, 2]` (0/1).
    pub contact: Tensor,
    /// Normalised reward `[K+1, B, 1]`.
    pub reward: Tensor,
    /// Reward mask `[K+1, B, 1]`.
    pub reward_mask: Tensor,
    /// Image `[K+1, B, 3, 16, 16]`.
    pub rgb16: Tensor,
}

fn normalised(t: &Tensor, mean: &[f32], std: &[f32]) -> Tensor {
    let mut v = t.data().to_vec();
    NormStats::normalise(&mut v, mean, std);
    Tensor::new(t.shape(), v).expect("same shape")
}

impl NormTargets {
    /// The batch's targets normalised with `s`.
    pub fn new(b: &WindowBatch, s: &NormStats) -> Self {
        Self {
            force: normalised(&b.force, &s.tactile_mean, &s.tactile_std),
            peak: normalised(&b.peak, &s.peak_mean, &s.peak_std),
            height: normalised(&b.height, &[s.height_mean], &[s.height_std]),
            support: b.support.clone(),
            contact: b.contact.clone(),
            reward: normalised(&b.reward, &[s.reward_mean], &[s.reward_std]),
            reward_mask: b.reward_mask.clone(),
            rgb16: b.rgb16.clone(),
        }
    }
}

/// The terms as graph variables, and their weighted sum.
#[derive(Clone, Copy, Debug)]
pub struct LossVars<'g> {
    /// `L_F, L_p, L_h, L_S, L_C, L_r, L_I, L_z` (`L_z` is a zero constant when no latent
    /// target was given).
    pub terms: [Var<'g>; 8],
    /// Eq. (4).
    pub total: Var<'g>,
}

impl LossVars<'_> {
    /// The term values.
    pub fn values(&self) -> LossTerms {
        let v: Vec<f64> = self.terms.iter().map(|t| t.item() as f64).collect();
        LossTerms {
            force: v[0],
            peak: v[1],
            height: v[2],
            support: v[3],
            contact: v[4],
            reward: v[5],
            image: v[6],
            latent: v[7],
        }
    }
}

/// Eq. (4) from decoded states `pred` (`[K+1, B, ..]`), normalised targets and, for the
/// latent term, the predicted future latents `[K, B, 128]` with their stop-gradient
/// targets (a constant of the same shape).
pub fn loss_vars<'g>(
    g: &'g Graph,
    pred: &Decoded<'g>,
    t: &NormTargets,
    latent: Option<(Var<'g>, Tensor)>,
    w: &LossWeights,
) -> LossVars<'g> {
    let c = |x: &Tensor| g.constant(x.clone());
    let force = pred.force.huber_loss(c(&t.force));
    let peak = pred.peak.huber_loss(c(&t.peak));
    let height = pred.height.huber_loss(c(&t.height));
    let support = pred.support.bce_with_logits_loss(c(&t.support));
    let contact = pred.contact.bce_with_logits_loss(c(&t.contact));
    let mask_sum = t.reward_mask.data().iter().sum::<f32>().max(1.0);
    let reward = (pred.reward.huber_elementwise(c(&t.reward), 1.0) * c(&t.reward_mask))
        .sum()
        .div_scalar(mask_sum);
    let image = pred.rgb16.mse_loss(c(&t.rgb16));
    let latent = match latent {
        Some((z, target)) => z.mse_loss(g.constant(target)),
        None => g.constant(Tensor::scalar(0.0)),
    };
    let total = force.mul_scalar(w.force)
        + peak.mul_scalar(w.peak)
        + height.mul_scalar(w.height)
        + support.mul_scalar(w.support)
        + contact.mul_scalar(w.contact)
        + reward.mul_scalar(w.reward)
        + image.mul_scalar(w.image)
        + latent.mul_scalar(w.latent);
    LossVars {
        terms: [force, peak, height, support, contact, reward, image, latent],
        total,
    }
}
