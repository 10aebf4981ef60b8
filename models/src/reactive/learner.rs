//! BC and IQL updates, generic over the function approximators so that the same update runs
//! on the study's networks and on the tabular models of the unit tests.
//!
//! The IQL update follows the reference `IQLTrainer.step` (shared/bench/torch_wm_bench.py),
//! in this order on one batch:
//!
//! 1. `q̂ = min(Q̄₁, Q̄₂)(s, a_unit)` with the target critic (no gradient);
//! 2. value: expectile loss `mean(|τ − 1[q̂ − V(s) < 0]|·(q̂ − V(s))²)`, one Adam step;
//! 3. with the updated value (no gradient): advantages `A = q̂ − V(s)`, weights
//!    `min(exp(β·A), cap)` ([`awr_weights`]) and TD targets `r + γ·bootstrap·V(s′)`
//!    ([`td_targets`]);
//! 4. actor: `−mean(w · log π(a | s))`, one Adam step;
//! 5. critic: `mean((Q₁ − y)² + (Q₂ − y)²)`, one Adam step;
//! 6. target critic `← target + rate·(critic − target)`.
//!
//! Every step clips the network's global gradient norm (error on a non-finite norm).

use vtlift_learning::{
    clip_grad_norm, optim::ema_update, Adam, AdamConfig, Gradients, Graph, Par, ParamStore, Tensor,
    Var,
};

use super::{ReactiveConfig, ReactiveError, Result};

/// A Gaussian policy over 2-dim actions in a training range.
pub trait ActorModel {
    /// Observation batch type.
    type Obs;
    /// The Gaussian mean `[N, 2]` in the unit action space.
    fn mean_unit<'g>(&self, g: &'g Graph, ps: &ParamStore, obs: &Self::Obs) -> Result<Var<'g>>;
    /// Log-likelihood `[N]` of raw actions `[N, 2]` (normalised to the unit space inside).
    fn log_prob<'g>(
        &self,
        g: &'g Graph,
        ps: &ParamStore,
        obs: &Self::Obs,
        action: &Tensor,
    ) -> Result<Var<'g>>;
    /// Raw actions `[N, 2]` → unit space `[N, 2]`.
    fn normalize_action(&self, ps: &ParamStore, action: &Tensor) -> Result<Tensor>;
}

/// A twin-Q critic on unit-space actions.
pub trait CriticModel {
    /// Observation batch type.
    type Obs;
    /// `(Q₁, Q₂)`, each `[N]`.
    fn q<'g>(
        &self,
        g: &'g Graph,
        ps: &ParamStore,
        obs: &Self::Obs,
        unit_action: &Tensor,
    ) -> Result<(Var<'g>, Var<'g>)>;
}

/// A state-value function.
pub trait ValueModel {
    /// Observation batch type.
    type Obs;
    /// `V(s)`, `[N]`.
    fn v<'g>(&self, g: &'g Graph, ps: &ParamStore, obs: &Self::Obs) -> Result<Var<'g>>;
}

/// One IQL batch.
#[derive(Clone, Debug)]
pub struct IqlBatch<O> {
    /// Observations s.
    pub obs: O,
    /// Next observations s′.
    pub next_obs: O,
    /// Raw actions `[N, 2]` in the training range.
    pub action: Tensor,
    /// Rewards `[N]`.
    pub reward: Tensor,
    /// Bootstrap masks `[N]` (0 at the end of the intervention window).
    pub bootstrap: Tensor,
}

/// Advantage weights `min(exp(β·(q − v)), cap)`, computed as `exp(min(β·(q − v), ln cap))`
/// as in the reference.
pub fn awr_weights(target_q: &[f32], v: &[f32], beta: f32, cap: f32) -> Vec<f32> {
    let log_cap = cap.ln();
    target_q
        .iter()
        .zip(v)
        .map(|(q, v)| (beta * (q - v)).min(log_cap).exp())
        .collect()
}

/// TD targets `r + γ·bootstrap·V(s′)`.
pub fn td_targets(reward: &[f32], bootstrap: &[f32], v_next: &[f32], discount: f32) -> Vec<f32> {
    reward
        .iter()
        .zip(bootstrap)
        .zip(v_next)
        .map(|((r, b), v)| r + discount * b * v)
        .collect()
}

fn adam(cfg: &ReactiveConfig, ps: &ParamStore) -> Adam {
    Adam::new(
        AdamConfig {
            lr: cfg.lr,
            ..AdamConfig::default()
        },
        ps,
    )
}

fn apply(ps: &mut ParamStore, opt: &mut Adam, grads: &mut Gradients, clip: f32) -> Result<()> {
    ps.zero_grad();
    ps.accumulate(grads);
    clip_grad_norm(ps, clip, true)?;
    opt.step(ps)?;
    Ok(())
}

fn finite(v: f32, what: &'static str, step: usize) -> Result<f32> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ReactiveError::NonFinite { what, step })
    }
}

/// Behaviour cloning: `−mean log π(a | s)` with Adam.
pub struct BcLearner<A: ActorModel> {
    /// The actor.
    pub actor: A,
    /// Its parameters.
    pub ps: ParamStore,
    opt: Adam,
    clip: f32,
    par: Par,
    steps: usize,
}

impl<A: ActorModel> BcLearner<A> {
    /// A learner with Adam(`cfg.lr`) and gradient clip `cfg.grad_clip`.
    pub fn new(actor: A, ps: ParamStore, cfg: &ReactiveConfig, par: Par) -> Self {
        let opt = adam(cfg, &ps);
        Self {
            actor,
            ps,
            opt,
            clip: cfg.grad_clip,
            par,
            steps: 0,
        }
    }

    /// One update on `(obs, raw action [N, 2])`; returns the negative log-likelihood.
    pub fn step(&mut self, obs: &A::Obs, action: &Tensor) -> Result<f32> {
        self.steps += 1;
        let (loss, mut grads) = {
            let g = Graph::new(self.par);
            let lp = self.actor.log_prob(&g, &self.ps, obs, action)?;
            let loss = -lp.mean();
            (loss.item(), g.backward(loss))
        };
        finite(loss, "BC loss", self.steps)?;
        apply(&mut self.ps, &mut self.opt, &mut grads, self.clip)?;
        Ok(loss)
    }

    /// Sum of squared unit-space errors of the mean over `obs` against raw `action`, and the
    /// number of elements (for the normalised-action MSE over several batches).
    pub fn sq_error(&self, obs: &A::Obs, action: &Tensor) -> Result<(f64, usize)> {
        let g = Graph::no_grad(self.par);
        let m = self.actor.mean_unit(&g, &self.ps, obs)?.value();
        let u = self.actor.normalize_action(&self.ps, action)?;
        let sum = m
            .data()
            .iter()
            .zip(u.data())
            .map(|(a, b)| ((a - b) as f64).powi(2))
            .sum();
        Ok((sum, u.numel()))
    }
}

/// Scalars of one IQL update.
#[derive(Clone, Debug, PartialEq)]
pub struct IqlStepOut {
    /// Expectile value loss (before the value step).
    pub value_loss: f32,
    /// Advantage-weighted actor loss `−mean(w · log π)`.
    pub actor_loss: f32,
    /// Twin-Q TD loss `mean((Q₁ − y)² + (Q₂ − y)²)`.
    pub critic_loss: f32,
    /// Mean advantage `q̂ − V(s)` (updated value).
    pub mean_advantage: f32,
    /// The advantage weights `[N]`.
    pub weights: Vec<f32>,
}

/// Implicit Q-learning with an actor, twin-Q, value and EMA target critic, each with its own
/// Adam optimiser.
pub struct IqlLearner<A, Q, V>
where
    A: ActorModel,
    Q: CriticModel<Obs = A::Obs>,
    V: ValueModel<Obs = A::Obs>,
{
    /// Actor.
    pub actor: A,
    /// Actor parameters.
    pub aps: ParamStore,
    /// Twin-Q critic.
    pub critic: Q,
    /// Critic parameters.
    pub cps: ParamStore,
    /// EMA target of the critic parameters (frozen).
    pub target: ParamStore,
    /// Value network.
    pub value: V,
    /// Value parameters.
    pub vps: ParamStore,
    opts: [Adam; 3],
    cfg: ReactiveConfig,
    par: Par,
    steps: usize,
}

impl<A, Q, V> IqlLearner<A, Q, V>
where
    A: ActorModel,
    Q: CriticModel<Obs = A::Obs>,
    V: ValueModel<Obs = A::Obs>,
{
    /// A learner; the target critic starts as a frozen copy of `cps`.
    pub fn new(
        (actor, aps): (A, ParamStore),
        (critic, cps): (Q, ParamStore),
        (value, vps): (V, ParamStore),
        cfg: &ReactiveConfig,
        par: Par,
    ) -> Self {
        let mut target = cps.clone();
        target.set_all_frozen(true);
        let opts = [adam(cfg, &vps), adam(cfg, &aps), adam(cfg, &cps)];
        Self {
            actor,
            aps,
            critic,
            cps,
            target,
            value,
            vps,
            opts,
            cfg: cfg.clone(),
            par,
            steps: 0,
        }
    }

    /// Updates done.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The three optimisers' states (value, actor, critic), for a resumable checkpoint
    /// beside the four parameter stores.
    pub fn optimiser_states(&self) -> [Vec<u8>; 3] {
        [0, 1, 2].map(|k| self.opts[k].state_bytes())
    }

    /// Continues from a checkpoint: the stores (`aps`, `cps`, `target`, `vps`) are set by the
    /// caller; this restores the optimisers and the update count.
    pub fn restore(&mut self, opts: &[Vec<u8>; 3], steps: usize) -> Result<()> {
        for (o, b) in self.opts.iter_mut().zip(opts) {
            o.restore_state(b)?;
        }
        self.steps = steps;
        Ok(())
    }

    /// Sets the learning rate of all three optimisers.
    pub fn set_lr(&mut self, lr: f32) {
        for o in &mut self.opts {
            o.set_lr(lr);
        }
    }

    /// `min(Q̄₁, Q̄₂)` of the target critic, `[N]`.
    pub fn target_q(&self, obs: &A::Obs, unit: &Tensor) -> Result<Tensor> {
        let g = Graph::no_grad(self.par);
        let (q1, q2) = self.critic.q(&g, &self.target, obs, unit)?;
        Ok(q1.minimum(q2).value())
    }

    /// `V(s)` without gradient, `[N]`.
    pub fn value_of(&self, obs: &A::Obs) -> Result<Tensor> {
        let g = Graph::no_grad(self.par);
        Ok(self.value.v(&g, &self.vps, obs)?.value())
    }

    /// One IQL update (see the module docs).
    pub fn step(&mut self, b: &IqlBatch<A::Obs>) -> Result<IqlStepOut> {
        self.steps += 1;
        let step = self.steps;
        let cfg = &self.cfg;
        let unit = self.actor.normalize_action(&self.aps, &b.action)?;
        let target_q = self.target_q(&b.obs, &unit)?;
        let (value_loss, mut grads) = {
            let g = Graph::new(self.par);
            let v = self.value.v(&g, &self.vps, &b.obs)?;
            let loss = (g.constant(target_q.clone()) - v).expectile_loss(cfg.expectile);
            (loss.item(), g.backward(loss))
        };
        finite(value_loss, "value loss", step)?;
        apply(&mut self.vps, &mut self.opts[0], &mut grads, cfg.grad_clip)?;

        let v = self.value_of(&b.obs)?;
        let v_next = self.value_of(&b.next_obs)?;
        let weights = awr_weights(target_q.data(), v.data(), cfg.beta, cfg.weight_cap);
        let n = weights.len();
        let mean_advantage = target_q
            .data()
            .iter()
            .zip(v.data())
            .map(|(q, v)| (q - v) as f64)
            .sum::<f64>() as f32
            / n.max(1) as f32;
        let td = td_targets(
            b.reward.data(),
            b.bootstrap.data(),
            v_next.data(),
            cfg.discount,
        );

        let (actor_loss, mut grads) = {
            let g = Graph::new(self.par);
            let lp = self.actor.log_prob(&g, &self.aps, &b.obs, &b.action)?;
            let w = g.constant(Tensor::new(&[n], weights.clone())?);
            let loss = -(w * lp).mean();
            (loss.item(), g.backward(loss))
        };
        finite(actor_loss, "actor loss", step)?;
        apply(&mut self.aps, &mut self.opts[1], &mut grads, cfg.grad_clip)?;

        let (critic_loss, mut grads) = {
            let g = Graph::new(self.par);
            let (q1, q2) = self.critic.q(&g, &self.cps, &b.obs, &unit)?;
            let y = g.constant(Tensor::new(&[n], td)?);
            let loss = ((q1 - y).square() + (q2 - y).square()).mean();
            (loss.item(), g.backward(loss))
        };
        finite(critic_loss, "critic loss", step)?;
        apply(&mut self.cps, &mut self.opts[2], &mut grads, cfg.grad_clip)?;
        ema_update(&mut self.target, &self.cps, cfg.target_ema)?;
        Ok(IqlStepOut {
            value_loss,
            actor_loss,
            critic_loss,
            mean_advantage,
            weights,
        })
    }
}
