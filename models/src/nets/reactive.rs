//! The reactive BC/IQL networks: encoder, Gaussian actor, twin-Q and value.

use vtlift_learning::nn::{dense, join, Activation, BufferId, Dense, LayerNorm, Linear};
use vtlift_learning::{gaussian_log_prob, Graph, ImageBatch, ParamId, ParamStore, Tensor, Var};
use vtlift_rng::Rng;

use super::{
    check_obs, expect_shape, normalise, set_stats, stat_buffers, ActionRange, NetError, Result,
    VisualConv, CHANNELS, HISTORY, LATENT, POLICY_ACT, PROP, TACT,
};

/// The reactive encoder (151,408 parameters): raw RGB through the TD-MPC2 conv (ReLU after
/// the last conv, no SimNorm, no ShiftAug), `touch` Linear(18,64)→ELU→Linear(64,64),
/// `proprio` Linear(27,64)→ELU→Linear(64,32), then `fusion` Linear(352,256)→LN→ELU→
/// Linear(256,128)→LN→ELU. Names under `<prefix>`: `visual.conv{0..3}`, `touch.{0,2}`,
/// `proprio.{0,2}`, `fusion.{0,1,3,4}`; buffers `tactile_mean/std`, `proprio_mean/std`.
#[derive(Clone, Debug)]
pub struct ReactiveEncoder {
    /// Convolutional trunk.
    pub visual: VisualConv,
    /// Tactile branch.
    pub touch: Dense,
    /// Proprioception branch.
    pub proprio: Dense,
    /// `fusion.0`.
    pub fusion0: Linear,
    /// `fusion.1`.
    pub fusion1: LayerNorm,
    /// `fusion.3`.
    pub fusion3: Linear,
    /// `fusion.4`.
    pub fusion4: LayerNorm,
    /// Vision-only variant: the normalised tactile input is zero.
    pub vision_only: bool,
    tactile: (BufferId, BufferId),
    proprio_stats: (BufferId, BufferId),
}

impl ReactiveEncoder {
    /// Registers an encoder under `prefix` (e.g. `"encoder"`).
    pub fn build(ps: &mut ParamStore, prefix: &str, vision_only: bool, rng: &mut Rng) -> Self {
        let visual = VisualConv::new(ps, &join(prefix, "visual"), true, false, rng);
        let touch = dense(
            ps,
            &join(prefix, "touch"),
            HISTORY * TACT,
            &[64],
            64,
            Activation::Elu,
            rng,
        );
        let proprio = dense(
            ps,
            &join(prefix, "proprio"),
            HISTORY * PROP,
            &[64],
            32,
            Activation::Elu,
            rng,
        );
        let f = join(prefix, "fusion");
        let fusion0 = Linear::new(ps, &join(&f, "0"), 16 * CHANNELS + 96, 256, rng);
        let fusion1 = LayerNorm::new(ps, &join(&f, "1"), 256);
        let fusion3 = Linear::new(ps, &join(&f, "3"), 256, LATENT, rng);
        let fusion4 = LayerNorm::new(ps, &join(&f, "4"), LATENT);
        let bp = format!("{prefix}.");
        let tactile = stat_buffers(ps, &bp, "tactile", TACT);
        let proprio_stats = stat_buffers(ps, &bp, "proprio", PROP);
        Self {
            visual,
            touch,
            proprio,
            fusion0,
            fusion1,
            fusion3,
            fusion4,
            vision_only,
            tactile,
            proprio_stats,
        }
    }

    /// A stand-alone encoder (prefix `encoder`) and its store.
    pub fn new(seed: u64, vision_only: bool) -> (Self, ParamStore) {
        let mut ps = ParamStore::new();
        let e = Self::build(
            &mut ps,
            "encoder",
            vision_only,
            &mut Rng::for_purpose(seed, "reactive_encoder/init"),
        );
        (e, ps)
    }

    /// Sets the tactile (`which = "tactile"`) or proprioception statistics.
    pub fn set_stats(
        &self,
        ps: &mut ParamStore,
        which: &str,
        mean: &[f32],
        std: &[f32],
    ) -> Result<()> {
        let ids = match which {
            "tactile" => self.tactile,
            "proprio" => self.proprio_stats,
            _ => {
                return Err(NetError::Invalid {
                    what: "statistics name",
                    reason: which.to_string(),
                })
            }
        };
        set_stats(ps, ids, mean, std, "reactive-encoder statistics")
    }

    /// Features `[N, 128]`.
    pub fn forward<'g>(
        &self,
        g: &'g Graph,
        ps: &ParamStore,
        rgb: &ImageBatch,
        tactile: &Tensor,
        proprio: &Tensor,
    ) -> Result<Var<'g>> {
        check_obs(rgb, tactile, proprio)?;
        let v = self.visual.forward(g, ps, rgb, None);
        let t = normalise(
            g,
            ps,
            tactile,
            self.tactile.0,
            self.tactile.1,
            self.vision_only,
        );
        let p = normalise(
            g,
            ps,
            proprio,
            self.proprio_stats.0,
            self.proprio_stats.1,
            false,
        );
        let h = g.concat(
            &[v, self.touch.forward(ps, t), self.proprio.forward(ps, p)],
            -1,
        );
        let h = self.fusion1.forward(ps, self.fusion0.forward(ps, h)).elu();
        Ok(self.fusion4.forward(ps, self.fusion3.forward(ps, h)).elu())
    }
}

/// The deployed reactive policy (184,692 parameters): its own encoder, `head`
/// Linear(128,128)→ELU→Linear(128,128)→ELU→Linear(128,2)→tanh (the Gaussian mean in the
/// unit action space) and a state-independent `log_std` (2 values), clamped to \[−5, 2\]. Buffers
/// `action_low/high` hold the training-action range.
#[derive(Clone, Debug)]
pub struct ReactiveActor {
    /// `encoder.*`.
    pub encoder: ReactiveEncoder,
    /// `head.{0,2,4}`.
    pub head: Dense,
    /// `log_std`.
    pub log_std: ParamId,
    range: ActionRange,
}

impl ReactiveActor {
    /// A freshly initialised actor and its store.
    pub fn new(seed: u64, vision_only: bool) -> (Self, ParamStore) {
        let mut rng = Rng::for_purpose(seed, "reactive_actor/init");
        let mut ps = ParamStore::new();
        let encoder = ReactiveEncoder::build(&mut ps, "encoder", vision_only, &mut rng);
        let head = dense(
            &mut ps,
            "head",
            LATENT,
            &[128, 128],
            POLICY_ACT,
            Activation::Elu,
            &mut rng,
        );
        let log_std = ps.add("log_std", Tensor::zeros(&[POLICY_ACT]));
        let range = ActionRange::register(&mut ps);
        (
            Self {
                encoder,
                head,
                log_std,
                range,
            },
            ps,
        )
    }

    /// Sets the training-action range; it must be finite, non-degenerate and inside [−1, 1].
    pub fn set_action_range(&self, ps: &mut ParamStore, low: &[f32], high: &[f32]) -> Result<()> {
        self.range.set(ps, low, high)
    }

    /// `2·(a − low)/(high − low) − 1` per dimension: actions `[N, 2]` in the unit space.
    pub fn normalize_action(&self, ps: &ParamStore, a: &Tensor) -> Result<Tensor> {
        let n = a.shape().first().copied().unwrap_or(0);
        expect_shape("action", a.shape(), &[n, POLICY_ACT])?;
        let (lo, hi) = self.range.get(ps);
        let (lo, hi) = (lo.data(), hi.data());
        Ok(Tensor::from_fn(a.shape(), |i| {
            let j = i % POLICY_ACT;
            2.0 * (a.data()[i] - lo[j]) / (hi[j] - lo[j]) - 1.0
        }))
    }

    /// Maps unit-space actions back to the training range: `low + (u + 1)/2·(high − low)`.
    pub fn denormalize_action(&self, ps: &ParamStore, u: &Tensor) -> Tensor {
        let (lo, hi) = self.range.get(ps);
        let (lo, hi) = (lo.data(), hi.data());
        Tensor::from_fn(u.shape(), |i| {
            let j = i % POLICY_ACT;
            lo[j] + (u.data()[i] + 1.0) / 2.0 * (hi[j] - lo[j])
        })
    }

    /// The Gaussian mean `[N, 2]` in the unit action space.
    pub fn mean<'g>(
        &self,
        g: &'g Graph,
        ps: &ParamStore,
        rgb: &ImageBatch,
        tactile: &Tensor,
        proprio: &Tensor,
    ) -> Result<Var<'g>> {
        Ok(self
            .head
            .forward(ps, self.encoder.forward(g, ps, rgb, tactile, proprio)?)
            .tanh())
    }

    /// Log-likelihood `[N]` of dataset actions `[N, 2]` (in the training range) under the
    /// policy, in the unit action space.
    pub fn log_prob<'g>(
        &self,
        g: &'g Graph,
        ps: &ParamStore,
        rgb: &ImageBatch,
        tactile: &Tensor,
        proprio: &Tensor,
        action: &Tensor,
    ) -> Result<Var<'g>> {
        let mean = self.mean(g, ps, rgb, tactile, proprio)?;
        let log_std = g.param(ps, self.log_std).clamp(-5.0, 2.0);
        let u = g.constant(self.normalize_action(ps, action)?);
        Ok(gaussian_log_prob(u, mean, log_std).sum_axis(-1, false))
    }

    /// The deployed action `[N, 2]`: the mean mapped back to the training range.
    pub fn act(
        &self,
        g: &Graph,
        ps: &ParamStore,
        rgb: &ImageBatch,
        tactile: &Tensor,
        proprio: &Tensor,
    ) -> Result<Tensor> {
        let m = self.mean(g, ps, rgb, tactile, proprio)?.value();
        Ok(self.denormalize_action(ps, &m))
    }
}

/// The twin-Q critic (350,578 parameters): its own encoder and two heads `q1`, `q2`, each
/// Linear(130,256)→ELU→Linear(256,256)→ELU→Linear(256,1) on `[feature, a_unit]`.
/// The target critic is a frozen `clone()` of this network's store.
#[derive(Clone, Debug)]
pub struct TwinQ {
    /// `encoder.*`.
    pub encoder: ReactiveEncoder,
    /// `q1.{0,2,4}`.
    pub q1: Dense,
    /// `q2.{0,2,4}`.
    pub q2: Dense,
}

impl TwinQ {
    /// A freshly initialised twin-Q and its store.
    pub fn new(seed: u64, vision_only: bool) -> (Self, ParamStore) {
        let mut rng = Rng::for_purpose(seed, "twin_q/init");
        let mut ps = ParamStore::new();
        let encoder = ReactiveEncoder::build(&mut ps, "encoder", vision_only, &mut rng);
        let q1 = dense(
            &mut ps,
            "q1",
            LATENT + POLICY_ACT,
            &[256, 256],
            1,
            Activation::Elu,
            &mut rng,
        );
        let q2 = dense(
            &mut ps,
            "q2",
            LATENT + POLICY_ACT,
            &[256, 256],
            1,
            Activation::Elu,
            &mut rng,
        );
        (Self { encoder, q1, q2 }, ps)
    }

    /// `(q1, q2)`, each `[N]`, for unit-space actions `[N, 2]`.
    pub fn forward<'g>(
        &self,
        g: &'g Graph,
        ps: &ParamStore,
        rgb: &ImageBatch,
        tactile: &Tensor,
        proprio: &Tensor,
        unit_action: &Tensor,
    ) -> Result<(Var<'g>, Var<'g>)> {
        let n = rgb.shape()[0];
        expect_shape("unit action", unit_action.shape(), &[n, POLICY_ACT])?;
        let f = self.encoder.forward(g, ps, rgb, tactile, proprio)?;
        let x = g.concat(&[f, g.constant(unit_action.clone())], -1);
        Ok((
            self.q1.forward(ps, x).reshape(&[n]),
            self.q2.forward(ps, x).reshape(&[n]),
        ))
    }
}

/// The state value (250,481 parameters): its own encoder and `head`
/// Linear(128,256)→ELU→Linear(256,256)→ELU→Linear(256,1).
#[derive(Clone, Debug)]
pub struct ValueNet {
    /// `encoder.*`.
    pub encoder: ReactiveEncoder,
    /// `head.{0,2,4}`.
    pub head: Dense,
}

impl ValueNet {
    /// A freshly initialised value network and its store.
    pub fn new(seed: u64, vision_only: bool) -> (Self, ParamStore) {
        let mut rng = Rng::for_purpose(seed, "value/init");
        let mut ps = ParamStore::new();
        let encoder = ReactiveEncoder::build(&mut ps, "encoder", vision_only, &mut rng);
        let head = dense(
            &mut ps,
            "head",
            LATENT,
            &[256, 256],
            1,
            Activation::Elu,
            &mut rng,
        );
        (Self { encoder, head }, ps)
    }

    /// `V(s)`, `[N]`.
    pub fn forward<'g>(
        &self,
        g: &'g Graph,
        ps: &ParamStore,
        rgb: &ImageBatch,
        tactile: &Tensor,
        proprio: &Tensor,
    ) -> Result<Var<'g>> {
        let n = rgb.shape()[0];
        Ok(self
            .head
            .forward(ps, self.encoder.forward(g, ps, rgb, tactile, proprio)?)
            .reshape(&[n]))
    }
}
