//! Open-loop forecasts in physical units.

use vtlift_learning::{Graph, ImageBatch, Par, ParamStore, Tensor, Var};
use vtlift_rng::Rng;

use super::Result;
use crate::nets::{WorldModel, LATENT, WM_ACT};

/// Decoded predictions of K + 1 states (the current one and K rolled forward), time-major
/// `[K+1, B, ..]`, in physical units.
#[derive(Clone, Debug, PartialEq)]
pub struct Forecast {
    /// K + 1.
    pub steps: usize,
    /// Batch size B.
    pub batch: usize,
    /// Endpoint tactile force `[K+1, B, 6]` (N).
    pub force: Vec<f32>,
    /// Peak normal force per finger over the preceding action's substeps `[K+1, B, 2]` (N).
    pub peak: Vec<f32>,
    /// Relative object height `[K+1, B]` (m).
    pub height: Vec<f32>,
    /// Support probability `[K+1, B]`.
    pub support: Vec<f32>,
    /// Contact probabilities `[K+1, B, 2]`.
    pub contact: Vec<f32>,
    /// Native reward `[K+1, B]`.
    pub reward: Vec<f32>,
}

/// Encodes `(rgb, tactile, proprio)` (`[B, 9, 64, 64]`, `[B, 3, 6]`, `[B, 3, 9]`, raw) and
/// rolls the latent through `actions` (`[K, B, 7]`); returns the K + 1 latents stacked
/// `[K+1, B, 128]`. `aug`: ShiftAug's random source (training) or `None`.
pub(crate) fn unroll<'g>(
    g: &'g Graph,
    wm: &WorldModel,
    ps: &ParamStore,
    obs: (&ImageBatch, &Tensor, &Tensor),
    actions: &Tensor,
    aug: Option<&mut Rng>,
) -> Result<Var<'g>> {
    let (rgb, tactile, proprio) = obs;
    let b = rgb.shape()[0];
    let k = actions.shape().first().copied().unwrap_or(0);
    crate::nets::expect_shape("actions", actions.shape(), &[k, b, WM_ACT])?;
    let mut z = wm.encode(g, ps, rgb, tactile, proprio, aug)?;
    let mut states = vec![z];
    let per = b * WM_ACT;
    for step in 0..k {
        let a = Tensor::new(
            &[b, WM_ACT],
            actions.data()[step * per..(step + 1) * per].to_vec(),
        )?;
        z = wm.next(ps, z, g.constant(a))?;
        states.push(z);
    }
    let zs = g.stack(&states, 0);
    debug_assert_eq!(zs.shape(), [k + 1, b, LATENT]);
    Ok(zs)
}

/// Forecasts K = `actions.shape()[0]` steps ahead from one observation history per batch
/// row, without gradients (eval mode: no ShiftAug).
pub fn forecast(
    wm: &WorldModel,
    ps: &ParamStore,
    obs: (&ImageBatch, &Tensor, &Tensor),
    actions: &Tensor,
    par: Par,
) -> Result<Forecast> {
    let g = Graph::no_grad(par);
    let zs = unroll(&g, wm, ps, obs, actions, None)?;
    let (steps, batch) = (zs.dim(0), zs.dim(1));
    let d = wm.decode(ps, zs)?;
    let p = wm.physical(ps, &d);
    Ok(Forecast {
        steps,
        batch,
        force: p.force.into_vec(),
        peak: p.peak.into_vec(),
        height: p.height.into_vec(),
        support: p.support.into_vec(),
        contact: p.contact.into_vec(),
        reward: p.reward.into_vec(),
    })
}
