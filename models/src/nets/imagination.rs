//! The imagined-RL actor and value on the frozen world-model latent.

use vtlift_learning::nn::{dense, Activation, Dense};
use vtlift_learning::{ParamStore, Tensor, Var};
use vtlift_rng::Rng;

use super::{expect_shape, ActionRange, Result, LATENT, POLICY_ACT};

/// The imagined-RL actor (33,282 parameters): `net` Linear(128,128)→ELU→Linear(128,128)→
/// ELU→Linear(128,2)→tanh, mapped to `low + (tanh + 1)/2·(high − low)` (buffers
/// `action_low/high`, the training-action range). Deterministic; no log-std.
#[derive(Clone, Debug)]
pub struct WmActor {
    /// `net.{0,2,4}`.
    pub net: Dense,
    range: ActionRange,
}

impl WmActor {
    /// A freshly initialised actor and its store.
    pub fn new(seed: u64) -> (Self, ParamStore) {
        let mut ps = ParamStore::new();
        let net = dense(
            &mut ps,
            "net",
            LATENT,
            &[128, 128],
            POLICY_ACT,
            Activation::Elu,
            &mut Rng::for_purpose(seed, "wm_actor/init"),
        );
        let range = ActionRange::register(&mut ps);
        (Self { net, range }, ps)
    }

    /// Sets the training-action range (finite, `low < high`, inside [−1, 1]).
    pub fn set_action_range(&self, ps: &mut ParamStore, low: &[f32], high: &[f32]) -> Result<()> {
        self.range.set(ps, low, high)
    }

    /// Actions `[N, 2]` in the training range from latents `[N, 128]`.
    pub fn forward<'g>(&self, ps: &ParamStore, z: Var<'g>) -> Result<Var<'g>> {
        let n = z.dim(0);
        expect_shape("latent", &z.shape(), &[n, LATENT])?;
        let g = z.graph();
        let (lo, hi) = self.range.get(ps);
        let (lo, hi) = (lo.clone(), hi.clone());
        let span = Tensor::from_fn(&[POLICY_ACT], |j| hi.data()[j] - lo.data()[j]);
        let t = self.net.forward(ps, z).tanh();
        Ok((t.add_scalar(1.0).div_scalar(2.0) * g.constant(span)) + g.constant(lo))
    }
}

/// The imagination value (33,153 parameters): `net` Linear(128,128)→ELU→Linear(128,128)→
/// ELU→Linear(128,1).
#[derive(Clone, Debug)]
pub struct WmValue {
    /// `net.{0,2,4}`.
    pub net: Dense,
}

impl WmValue {
    /// A freshly initialised value network and its store.
    pub fn new(seed: u64) -> (Self, ParamStore) {
        let mut ps = ParamStore::new();
        let net = dense(
            &mut ps,
            "net",
            LATENT,
            &[128, 128],
            1,
            Activation::Elu,
            &mut Rng::for_purpose(seed, "wm_value/init"),
        );
        (Self { net }, ps)
    }

    /// `V(z)`, `[N]`, from latents `[N, 128]`.
    pub fn forward<'g>(&self, ps: &ParamStore, z: Var<'g>) -> Result<Var<'g>> {
        let n = z.dim(0);
        expect_shape("latent", &z.shape(), &[n, LATENT])?;
        Ok(self.net.forward(ps, z).reshape(&[n]))
    }
}
