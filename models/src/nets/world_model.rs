//! The visuotactile world model (652,157 parameters).

use vtlift_learning::nn::{mlp, Activation, BufferId, Mlp};
use vtlift_learning::{Graph, ImageBatch, ImageShift, ParamStore, Tensor, Var};
use vtlift_rng::Rng;

use super::{
    check_obs, expect_shape, normalise, set_stats, stat_buffers, Result, VisualConv, CHANNELS,
    HISTORY, LATENT, PROP, SHIFT_PAD, SIMNORM, TACT, WM_ACT,
};

/// The world model: `z = fusion([SimNorm(conv(rgb)), touch(tactile), proprio(proprio)])`,
/// `z' = dynamics([z, a])`, `decode(z)` = 13 physical outputs and a 3×16×16 image.
///
/// Parameter names: `encoder.visual.conv{0..3}`, `encoder.touch.{0,1}`,
/// `encoder.proprio.{0,1}`, `encoder.fusion.{0,1}`, `dynamics.{0,1,2}`,
/// `physical_head.{0,1}`, `image_head.{0,1}` (NormedLinear layers add `.ln`). Buffers
/// (saved, not counted): `tactile_mean/std` (6), `proprio_mean/std` (9),
/// `height_mean/std`, `reward_mean/std` (1), `peak_mean/std` (2).
#[derive(Clone, Debug)]
pub struct WorldModel {
    /// `encoder.visual`: TD-MPC2 conv + SimNorm, 18,128 parameters.
    pub visual: VisualConv,
    /// `encoder.touch`: `mlp(18, [64], 64)`, 5,504.
    pub touch: Mlp,
    /// `encoder.proprio`: `mlp(27, [64], 32)`, 4,000.
    pub proprio: Mlp,
    /// `encoder.fusion`: `mlp(352, [256], 128, SimNorm)`, 124,032.
    pub fusion: Mlp,
    /// `dynamics`: `mlp(135, [384, 384], 128, SimNorm)`, 251,136.
    pub dynamics: Mlp,
    /// `physical_head`: `mlp(128, [128], 13)`, 18,445.
    pub physical_head: Mlp,
    /// `image_head`: `mlp(128, [256], 768)`, 230,912.
    pub image_head: Mlp,
    /// Vision-only variant: the normalised tactile input is zero.
    pub vision_only: bool,
    stats: Stats,
}

#[derive(Clone, Debug)]
struct Stats {
    tactile: (BufferId, BufferId),
    proprio: (BufferId, BufferId),
    height: (BufferId, BufferId),
    reward: (BufferId, BufferId),
    peak: (BufferId, BufferId),
}

/// The decoder's raw outputs (graph variables), split as the physical head's layout.
#[derive(Clone, Copy, Debug)]
pub struct Decoded<'g> {
    /// `[.., 6]` endpoint tactile force (normalised; per finger normal, t1, t2).
    pub force: Var<'g>,
    /// `[.., 1]` object height (normalised).
    pub height: Var<'g>,
    /// `[.., 1]` support logit.
    pub support: Var<'g>,
    /// `[.., 2]` contact logits, one per finger.
    pub contact: Var<'g>,
    /// `[.., 1]` reward (normalised).
    pub reward: Var<'g>,
    /// `[.., 2]` peak normal force per finger (normalised).
    pub peak: Var<'g>,
    /// `[.., 3, 16, 16]` image in [0, 1] (after the sigmoid).
    pub rgb16: Var<'g>,
}

/// Decoded predictions in physical units: de-normalised with the buffers, logits mapped
/// through the sigmoid.
#[derive(Clone, Debug)]
pub struct Physical {
    /// `[N, 6]` tactile force.
    pub force: Tensor,
    /// `[N, 1]` height.
    pub height: Tensor,
    /// `[N, 1]` support probability.
    pub support: Tensor,
    /// `[N, 2]` contact probabilities.
    pub contact: Tensor,
    /// `[N, 1]` reward.
    pub reward: Tensor,
    /// `[N, 2]` peak normal force.
    pub peak: Tensor,
}

impl WorldModel {
    /// A freshly initialised world model (PyTorch default init, seeded) and its store.
    pub fn new(seed: u64, vision_only: bool) -> (Self, ParamStore) {
        let mut rng = Rng::for_purpose(seed, "world_model/init");
        let mut ps = ParamStore::new();
        let r = &mut rng;
        let visual = VisualConv::new(&mut ps, "encoder.visual", false, true, r);
        let touch = mlp(&mut ps, "encoder.touch", HISTORY * TACT, &[64], 64, None, r);
        let proprio = mlp(
            &mut ps,
            "encoder.proprio",
            HISTORY * PROP,
            &[64],
            32,
            None,
            r,
        );
        let simnorm = Some(Activation::SimNorm(SIMNORM));
        let fusion = mlp(
            &mut ps,
            "encoder.fusion",
            16 * CHANNELS + 64 + 32,
            &[256],
            LATENT,
            simnorm,
            r,
        );
        let dynamics = mlp(
            &mut ps,
            "dynamics",
            LATENT + WM_ACT,
            &[384, 384],
            LATENT,
            simnorm,
            r,
        );
        let physical_head = mlp(&mut ps, "physical_head", LATENT, &[128], TACT + 7, None, r);
        let image_head = mlp(&mut ps, "image_head", LATENT, &[256], 3 * 16 * 16, None, r);
        let stats = Stats {
            tactile: stat_buffers(&mut ps, "", "tactile", TACT),
            proprio: stat_buffers(&mut ps, "", "proprio", PROP),
            height: stat_buffers(&mut ps, "", "height", 1),
            reward: stat_buffers(&mut ps, "", "reward", 1),
            peak: stat_buffers(&mut ps, "", "peak", 2),
        };
        (
            Self {
                visual,
                touch,
                proprio,
                fusion,
                dynamics,
                physical_head,
                image_head,
                vision_only,
                stats,
            },
            ps,
        )
    }

    /// Encoder parameters in `ps` (the `encoder.` subtree; 151,664).
    pub fn encoder_params(ps: &ParamStore) -> usize {
        ps.num_params_under("encoder.")
    }

    /// Sets normalisation statistics (`which` ∈ tactile, proprio, height, reward, peak).
    pub fn set_stats(
        &self,
        ps: &mut ParamStore,
        which: &str,
        mean: &[f32],
        std: &[f32],
    ) -> Result<()> {
        let ids = match which {
            "tactile" => self.stats.tactile,
            "proprio" => self.stats.proprio,
            "height" => self.stats.height,
            "reward" => self.stats.reward,
            "peak" => self.stats.peak,
            _ => {
                return Err(super::NetError::Invalid {
                    what: "statistics name",
                    reason: which.to_string(),
                })
            }
        };
        set_stats(ps, ids, mean, std, "world-model statistics")
    }

    /// Latent `[N, 128]` of a batch of observations. `aug`: ShiftAug's random source in
    /// training mode (`None` in eval mode, which applies no shift).
    pub fn encode<'g>(
        &self,
        g: &'g Graph,
        ps: &ParamStore,
        rgb: &ImageBatch,
        tactile: &Tensor,
        proprio: &Tensor,
        aug: Option<&mut Rng>,
    ) -> Result<Var<'g>> {
        let n = check_obs(rgb, tactile, proprio)?;
        let shift = aug.map(|r| ImageShift::random(n, SHIFT_PAD, r));
        let v = self.visual.forward(g, ps, rgb, shift);
        let t = normalise(
            g,
            ps,
            tactile,
            self.stats.tactile.0,
            self.stats.tactile.1,
            self.vision_only,
        );
        let p = normalise(
            g,
            ps,
            proprio,
            self.stats.proprio.0,
            self.stats.proprio.1,
            false,
        );
        let h = g.concat(
            &[v, self.touch.forward(ps, t), self.proprio.forward(ps, p)],
            -1,
        );
        Ok(self.fusion.forward(ps, h))
    }

    /// Next latent `[N, 128]` from `z [N, 128]` and the 7-dim action `[N, 7]`.
    pub fn next<'g>(&self, ps: &ParamStore, z: Var<'g>, action: Var<'g>) -> Result<Var<'g>> {
        let n = z.dim(0);
        expect_shape("latent", &z.shape(), &[n, LATENT])?;
        expect_shape("action", &action.shape(), &[n, WM_ACT])?;
        Ok(self
            .dynamics
            .forward(ps, z.graph().concat(&[z, action], -1)))
    }

    /// The decoder on latents `[.., 128]` (any leading dims).
    pub fn decode<'g>(&self, ps: &ParamStore, z: Var<'g>) -> Result<Decoded<'g>> {
        let s = z.shape();
        if s.last() != Some(&LATENT) {
            return Err(super::NetError::Input {
                what: "latent",
                expected: vec![LATENT],
                got: s,
            });
        }
        let raw = self.physical_head.forward(ps, z);
        let parts = raw.split(-1, &[6, 1, 1, 2, 1, 2]);
        let mut img_shape = s[..s.len() - 1].to_vec();
        img_shape.extend([3, 16, 16]);
        let rgb16 = self.image_head.forward(ps, z).sigmoid().reshape(&img_shape);
        Ok(Decoded {
            force: parts[0],
            height: parts[1],
            support: parts[2],
            contact: parts[3],
            reward: parts[4],
            peak: parts[5],
            rgb16,
        })
    }

    /// Decoded outputs in physical units (de-normalised; sigmoid on the logits).
    pub fn physical(&self, ps: &ParamStore, d: &Decoded<'_>) -> Physical {
        let denorm = |v: Var<'_>, ids: (BufferId, BufferId)| {
            let t = v.value();
            let (m, s) = (ps.buffer(ids.0).data(), ps.buffer(ids.1).data());
            let w = m.len();
            Tensor::from_fn(t.shape(), |i| t.data()[i] * s[i % w].max(1e-3) + m[i % w])
        };
        let sig = |v: Var<'_>| {
            let t = v.value();
            Tensor::from_fn(t.shape(), |i| 1.0 / (1.0 + (-t.data()[i]).exp()))
        };
        Physical {
            force: denorm(d.force, self.stats.tactile),
            height: denorm(d.height, self.stats.height),
            support: sig(d.support),
            contact: sig(d.contact),
            reward: denorm(d.reward, self.stats.reward),
            peak: denorm(d.peak, self.stats.peak),
        }
    }
}
