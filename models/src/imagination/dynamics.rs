//! What imagined training needs from a world model: latent transitions and the predicted
//! height and substep peaks of a latent, differentiable with respect to the latent and the
//! action.

use vtlift_learning::{Graph, ParamStore, Tensor, Var};

use super::{ImaginationError, Result};
use crate::nets::{WorldModel, LATENT, POLICY_ACT, WM_ACT};

/// Physical predictions of a batch of latents (graph variables, physical units).
#[derive(Clone, Copy, Debug)]
pub struct Predicted<'g> {
    /// `[N]` relative box height (m).
    pub height: Var<'g>,
    /// `[N, 2]` per-finger peak normal force over the preceding action's substeps (N).
    pub peak: Var<'g>,
}

/// A frozen latent model: `next` and `predict` must let gradients flow to `z` and `action`
/// (and must not train anything themselves).
pub trait LatentDynamics {
    /// `z_{k+1}` `[N, 128]` from `z_k` `[N, 128]` and the 7-dim action `[N, 7]`.
    fn next<'g>(&self, z: Var<'g>, action: Var<'g>) -> Result<Var<'g>>;
    /// Predicted height and peaks of latents `[N, 128]`.
    fn predict<'g>(&self, z: Var<'g>) -> Result<Predicted<'g>>;
}

/// The policy action `[N, 2]` written into the 7-dim world-model action `[N, 7]` (index 2 =
/// vertical, index 6 = gripper, the rest exactly zero), differentiably.
pub fn expand_action<'g>(a: Var<'g>) -> Var<'g> {
    let n = a.dim(0);
    assert_eq!(a.shape(), [n, POLICY_ACT], "policy action [N, 2]");
    let g = a.graph();
    let zeros = |w: usize| g.constant(Tensor::zeros(&[n, w]));
    let out = g.concat(
        &[zeros(2), a.narrow(1, 0, 1), zeros(3), a.narrow(1, 1, 1)],
        -1,
    );
    debug_assert_eq!(out.shape(), [n, WM_ACT]);
    out
}

/// A trained [`WorldModel`] with every parameter frozen: `next` is its transition, and
/// `predict` runs only the physical head (not the image head) and de-normalises height and
/// peaks with the checkpoint's buffers (`x · max(std, 1e-3) + mean`).
#[derive(Debug)]
pub struct FrozenWorldModel {
    wm: WorldModel,
    ps: ParamStore,
    height: (f32, f32),
    peak_mean: Tensor,
    peak_std: Tensor,
}

fn buffer(ps: &ParamStore, name: &str) -> Result<Tensor> {
    let id = ps
        .buffer_id(name)
        .ok_or_else(|| ImaginationError::Config(format!("world model has no buffer `{name}`")))?;
    Ok(ps.buffer(id).clone())
}

impl FrozenWorldModel {
    /// Freezes `ps` (a loaded checkpoint of `wm`) and reads its height and peak statistics.
    pub fn new(wm: WorldModel, mut ps: ParamStore) -> Result<Self> {
        ps.set_all_frozen(true);
        let (hm, hs) = (buffer(&ps, "height_mean")?, buffer(&ps, "height_std")?);
        let (pm, psd) = (buffer(&ps, "peak_mean")?, buffer(&ps, "peak_std")?);
        if hm.numel() != 1 || hs.numel() != 1 || pm.numel() != 2 || psd.numel() != 2 {
            return Err(ImaginationError::Config(
                "world-model height/peak statistics have the wrong size".into(),
            ));
        }
        let peak_std = Tensor::from_fn(&[2], |j| psd.data()[j].max(crate::data::MIN_STD));
        Ok(Self {
            height: (hm.data()[0], hs.data()[0].max(crate::data::MIN_STD)),
            peak_mean: pm,
            peak_std,
            wm,
            ps,
        })
    }

    /// The network.
    pub fn world_model(&self) -> &WorldModel {
        &self.wm
    }

    /// Its (frozen) parameters and buffers.
    pub fn params(&self) -> &ParamStore {
        &self.ps
    }

    /// Latents `[N, 128]` of raw observation histories (eval mode: no ShiftAug), no gradient.
    pub fn encode(
        &self,
        g: &Graph,
        rgb: &vtlift_learning::ImageBatch,
        tactile: &Tensor,
        proprio: &Tensor,
    ) -> Result<Tensor> {
        let z = self.wm.encode(g, &self.ps, rgb, tactile, proprio, None)?;
        Ok(z.value())
    }
}

impl LatentDynamics for FrozenWorldModel {
    fn next<'g>(&self, z: Var<'g>, action: Var<'g>) -> Result<Var<'g>> {
        Ok(self.wm.next(&self.ps, z, action)?)
    }

    fn predict<'g>(&self, z: Var<'g>) -> Result<Predicted<'g>> {
        let n = z.dim(0);
        crate::nets::expect_shape("latent", &z.shape(), &[n, LATENT])?;
        let g = z.graph();
        let raw = self.wm.physical_head.forward(&self.ps, z);
        // Physical head layout: force 0..6, height 6, support 7, contact 8..10, reward 10,
        // peak 11..13.
        let height = raw
            .narrow(1, 6, 1)
            .mul_scalar(self.height.1)
            .add_scalar(self.height.0)
            .reshape(&[n]);
        let peak = raw.narrow(1, 11, 2) * g.constant(self.peak_std.clone())
            + g.constant(self.peak_mean.clone());
        Ok(Predicted { height, peak })
    }
}
