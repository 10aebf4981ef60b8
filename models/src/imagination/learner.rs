//! The two training stages: WM-BC ([`train_bc`]) and WM-RL ([`train_rl`]), and the
//! imagined-return evaluation ([`evaluate_imagined`]). Neither sees a simulator: they take
//! encoded starts and a [`LatentDynamics`] model.

use serde::{Deserialize, Serialize};
use vtlift_learning::optim::ema_update;
use vtlift_learning::{clip_grad_norm, Adam, AdamConfig, Graph, Par, ParamStore, Tensor, Var};
use vtlift_rng::Rng;

use super::checkpoint::fingerprint_params;
use super::reward::{eq5_terms, RewardTerms};
use super::{expand_action, ImaginationConfig, ImaginationError, LatentDynamics, Result, Starts};
use crate::nets::{WmActor, WmValue, LATENT};

/// What the training stages report after every update.
#[derive(Clone, Debug)]
pub struct Progress {
    /// `"bc"` or `"rl"`.
    pub phase: &'static str,
    /// Updates done in this phase.
    pub step: usize,
    /// Updates of this phase.
    pub total: usize,
    /// A log line at the end of each logging window.
    pub log: Option<String>,
}

/// One BC logging window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BcLog {
    /// Last update of the window.
    pub step: usize,
    /// Mean training MSE over the window (action units²).
    pub mse: f64,
}

/// One RL logging window (means over its updates).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RlLog {
    /// Last update of the window.
    pub step: usize,
    /// Mean imagined return G₀ (with the target-value bootstrap).
    pub imagined_return: f64,
    /// Mean squared deviation from the BC prior's actions (over steps, rows and dims).
    pub bc_deviation: f64,
    /// Actor loss `−G₀ + w · deviation`.
    pub actor_loss: f64,
    /// Value regression MSE.
    pub value_loss: f64,
    /// Mean height term of the imagined rewards.
    pub height: f64,
    /// Mean force penalty of the imagined rewards.
    pub force: f64,
    /// Mean action cost of the imagined rewards.
    pub action_cost: f64,
}

/// The imagined outcome of an actor on a set of starts, without bootstrap.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImaginedEval {
    /// Mean H-step discounted reward sum `Σ_k γ^k r̃_k`.
    pub discounted_return: f64,
    /// Mean height term over steps and rows.
    pub height: f64,
    /// Mean force penalty.
    pub force: f64,
    /// Mean action cost.
    pub action_cost: f64,
    /// Rows evaluated.
    pub rows: usize,
}

/// The result of [`train_bc`].
#[derive(Clone, Debug)]
pub struct BcOutcome {
    /// The actor network.
    pub actor: WmActor,
    /// Its parameters after the final update, action range in the buffers.
    pub ps: ParamStore,
    /// Logging windows.
    pub curve: Vec<BcLog>,
}

/// The result of [`train_rl`].
#[derive(Clone, Debug)]
pub struct RlOutcome {
    /// The actor network.
    pub actor: WmActor,
    /// Actor parameters after the final update.
    pub ps: ParamStore,
    /// The value network.
    pub value: WmValue,
    /// Its parameters.
    pub value_ps: ParamStore,
    /// The EMA target value.
    pub target_ps: ParamStore,
    /// Logging windows.
    pub curve: Vec<RlLog>,
    /// [`fingerprint_params`] of the actor before the first update (equal to WM-BC's).
    pub init_fingerprint: String,
    /// The BC prior's imagined outcome on every start, before any RL update.
    pub eval_before: ImaginedEval,
    /// The final actor's imagined outcome on every start.
    pub eval_after: ImaginedEval,
}

fn sample(rng: &mut Rng, n: usize, batch: usize) -> Vec<usize> {
    (0..batch).map(|_| rng.index(n)).collect()
}

fn finite(v: f32, what: &'static str, step: usize) -> Result<f64> {
    if v.is_finite() {
        Ok(v as f64)
    } else {
        Err(ImaginationError::NonFinite { what, step })
    }
}

/// Fits a fresh actor (initialised from `seed`) to the recorded actions of `starts` by MSE:
/// `cfg.bc_updates` Adam updates (lr `cfg.actor_lr`) on batches of `cfg.batch` starts
/// drawn uniformly with replacement. The actor's tanh is mapped into
/// [`Starts::action_range`]. Bit-identical for the same starts, configuration and seed.
pub fn train_bc(
    starts: &Starts,
    cfg: &ImaginationConfig,
    seed: u64,
    par: Par,
    progress: &mut dyn FnMut(&Progress),
) -> Result<BcOutcome> {
    cfg.validate()?;
    if starts.is_empty() {
        return Err(ImaginationError::Config("no encoded starts".into()));
    }
    let (actor, mut ps) = WmActor::new(seed);
    let (low, high) = starts.action_range()?;
    actor.set_action_range(&mut ps, &low, &high)?;
    let mut opt = Adam::new(
        AdamConfig {
            lr: cfg.actor_lr,
            ..AdamConfig::default()
        },
        &ps,
    );
    let mut rng = Rng::for_purpose(seed, "imagination/bc-batches");
    let (mut curve, mut sum, mut n) = (Vec::new(), 0.0f64, 0usize);
    for step in 1..=cfg.bc_updates {
        let idx = sample(&mut rng, starts.len(), cfg.batch);
        let (loss, mut grads) = {
            let g = Graph::new(par);
            let a = actor.forward(&ps, g.constant(starts.latents_of(&idx)))?;
            let l = a.mse_loss(g.constant(starts.actions_of(&idx)));
            (l.item(), g.backward(l))
        };
        sum += finite(loss, "BC loss", step)?;
        n += 1;
        ps.zero_grad();
        ps.accumulate(&mut grads);
        opt.step(&mut ps)?;
        let mut log = None;
        if step % cfg.log_every == 0 || step == cfg.bc_updates {
            let mse = sum / n as f64;
            (sum, n) = (0.0, 0);
            curve.push(BcLog { step, mse });
            log = Some(format!("bc {step}: mse {mse:.5}"));
        }
        progress(&Progress {
            phase: "bc",
            step,
            total: cfg.bc_updates,
            log,
        });
    }
    Ok(BcOutcome { actor, ps, curve })
}

/// An imagined rollout of `horizon` steps from `z0`: latents z_0..z_H, actions and rewards.
struct Rollout<'g> {
    states: Vec<Var<'g>>,
    actions: Vec<Var<'g>>,
    rewards: Vec<RewardTerms<'g>>,
}

fn rollout<'g, M: LatentDynamics + ?Sized>(
    model: &M,
    actor: &WmActor,
    aps: &ParamStore,
    z0: Var<'g>,
    horizon: usize,
) -> Result<Rollout<'g>> {
    let mut r = Rollout {
        states: vec![z0],
        actions: Vec::with_capacity(horizon),
        rewards: Vec::with_capacity(horizon),
    };
    let mut z = z0;
    for _ in 0..horizon {
        let a = actor.forward(aps, z)?;
        z = model.next(z, expand_action(a))?;
        let p = model.predict(z)?;
        r.rewards.push(eq5_terms(p.height, p.peak, a));
        r.actions.push(a);
        r.states.push(z);
    }
    Ok(r)
}

/// The imagined outcome of `actor` from every row of `latents` `[S, 128]` (no gradients,
/// no bootstrap), in chunks of 1,024 rows.
pub fn evaluate_imagined<M: LatentDynamics + ?Sized>(
    model: &M,
    actor: &WmActor,
    aps: &ParamStore,
    latents: &Tensor,
    cfg: &ImaginationConfig,
    par: Par,
) -> Result<ImaginedEval> {
    let s = latents.shape()[0];
    let mut acc = [0.0f64; 4];
    for c0 in (0..s).step_by(1024) {
        let n = (s - c0).min(1024);
        let chunk = Tensor::new(
            &[n, LATENT],
            latents.data()[c0 * LATENT..(c0 + n) * LATENT].to_vec(),
        )?;
        let g = Graph::no_grad(par);
        let r = rollout(model, actor, aps, g.constant(chunk), cfg.horizon)?;
        let mut disc = 1.0f64;
        for t in &r.rewards {
            let sum = |v: Var<'_>| v.to_vec().iter().map(|&x| x as f64).sum::<f64>();
            acc[0] += disc * sum(t.total);
            acc[1] += sum(t.height);
            acc[2] += sum(t.force);
            acc[3] += sum(t.action);
            disc *= cfg.gamma as f64;
        }
    }
    let steps = (s * cfg.horizon).max(1) as f64;
    let out = ImaginedEval {
        discounted_return: acc[0] / s.max(1) as f64,
        height: acc[1] / steps,
        force: acc[2] / steps,
        action_cost: acc[3] / steps,
        rows: s,
    };
    if !out.discounted_return.is_finite() {
        return Err(ImaginationError::NonFinite {
            what: "imagined return",
            step: 0,
        });
    }
    Ok(out)
}

/// Means of one RL update.
struct RlStep {
    imagined_return: f64,
    bc_deviation: f64,
    actor_loss: f64,
    value_loss: f64,
    terms: [f64; 3],
}

/// Everything one RL update touches.
struct RlLearner<'a, M: ?Sized> {
    model: &'a M,
    cfg: &'a ImaginationConfig,
    par: Par,
    actor: WmActor,
    aps: ParamStore,
    prior: ParamStore,
    value: WmValue,
    vps: ParamStore,
    target: ParamStore,
    actor_opt: Adam,
    value_opt: Adam,
}

impl<M: LatentDynamics + ?Sized> RlLearner<'_, M> {
    fn step(&mut self, z0: Tensor, bootstrap: Tensor, step: usize) -> Result<RlStep> {
        let (h, gamma, b) = (self.cfg.horizon, self.cfg.gamma, bootstrap.numel());
        let (out, states, returns, mut grads) = {
            let g = Graph::new(self.par);
            let r = rollout(self.model, &self.actor, &self.aps, g.constant(z0), h)?;
            // Deviation from the frozen BC prior at every imagined latent; the prior's
            // actions are constants (computed without a graph of their own).
            let mut dev = Vec::with_capacity(h);
            for (z, a) in r.states.iter().zip(&r.actions) {
                let pg = Graph::no_grad(self.par);
                let prior = self
                    .actor
                    .forward(&self.prior, pg.constant(z.value()))?
                    .value();
                dev.push((*a - g.constant(prior)).square().mean());
            }
            let deviation = dev
                .iter()
                .skip(1)
                .fold(dev[0], |acc, d| acc + *d)
                .div_scalar(h as f32);
            // Terminal bootstrap from the EMA target value (frozen: gradient reaches z_H).
            let v_h = self.value.forward(&self.target, r.states[h])?;
            let mut ret = v_h * g.constant(bootstrap);
            let mut returns = vec![ret; h];
            for k in (0..h).rev() {
                ret = r.rewards[k].total + ret.mul_scalar(gamma);
                returns[k] = ret;
            }
            let g0 = returns[0].mean();
            let loss = deviation.mul_scalar(self.cfg.bc_weight) - g0;
            let mean = |v: Var<'_>| v.mean().item() as f64;
            let terms = r.rewards.iter().fold([0.0; 3], |acc, t| {
                [
                    acc[0] + mean(t.height) / h as f64,
                    acc[1] + mean(t.force) / h as f64,
                    acc[2] + mean(t.action) / h as f64,
                ]
            });
            let out = RlStep {
                imagined_return: finite(g0.item(), "imagined return", step)?,
                bc_deviation: finite(deviation.item(), "BC deviation", step)?,
                actor_loss: finite(loss.item(), "actor loss", step)?,
                value_loss: 0.0,
                terms,
            };
            let states: Vec<f32> = r.states[..h].iter().flat_map(|z| z.to_vec()).collect();
            let returns: Vec<f32> = returns.iter().flat_map(|v| v.to_vec()).collect();
            (out, states, returns, g.backward(loss))
        };
        self.aps.zero_grad();
        self.aps.accumulate(&mut grads);
        drop(grads);
        clip_grad_norm(&mut self.aps, self.cfg.grad_clip, true)?;
        self.actor_opt.step(&mut self.aps)?;

        // Value regression on the detached imagined latents z_0..z_{H−1} and returns.
        let (value_loss, mut vgrads) = {
            let g = Graph::new(self.par);
            let v = self.value.forward(
                &self.vps,
                g.constant(Tensor::new(&[h * b, LATENT], states)?),
            )?;
            let l = v.mse_loss(g.constant(Tensor::new(&[h * b], returns)?));
            (l.item(), g.backward(l))
        };
        self.vps.zero_grad();
        self.vps.accumulate(&mut vgrads);
        clip_grad_norm(&mut self.vps, self.cfg.grad_clip, true)?;
        self.value_opt.step(&mut self.vps)?;
        ema_update(&mut self.target, &self.vps, self.cfg.target_rate)?;
        Ok(RlStep {
            value_loss: finite(value_loss, "value loss", step)?,
            ..out
        })
    }
}

/// Imagined policy improvement from the BC actor `bc` (its exact weights; a frozen copy is
/// the prior) on the frozen `model`: `cfg.rl_updates` updates of the actor (Adam
/// `cfg.actor_lr`) and the value (Adam `cfg.value_lr`, initialised from `seed`, EMA target
/// at `cfg.target_rate`), batches of `cfg.batch` starts with replacement. Bit-identical for
/// the same model, starts, BC actor, configuration and seed.
pub fn train_rl<M: LatentDynamics + ?Sized>(
    model: &M,
    starts: &Starts,
    bc: (&WmActor, &ParamStore),
    cfg: &ImaginationConfig,
    seed: u64,
    par: Par,
    progress: &mut dyn FnMut(&Progress),
) -> Result<RlOutcome> {
    cfg.validate()?;
    if starts.is_empty() {
        return Err(ImaginationError::Config("no encoded starts".into()));
    }
    let aps = bc.1.clone();
    let init_fingerprint = fingerprint_params(&aps);
    let mut prior = bc.1.clone();
    prior.set_all_frozen(true);
    let (value, vps) = WmValue::new(seed);
    let mut target = vps.clone();
    target.set_all_frozen(true);
    let adam = |lr: f32, ps: &ParamStore| {
        Adam::new(
            AdamConfig {
                lr,
                ..AdamConfig::default()
            },
            ps,
        )
    };
    let eval_before = evaluate_imagined(model, bc.0, &prior, &starts.latents, cfg, par)?;
    let mut l = RlLearner {
        model,
        cfg,
        par,
        actor: bc.0.clone(),
        actor_opt: adam(cfg.actor_lr, &aps),
        value_opt: adam(cfg.value_lr, &vps),
        aps,
        prior,
        value,
        vps,
        target,
    };
    let mut rng = Rng::for_purpose(seed, "imagination/rl-batches");
    let mut curve = Vec::new();
    let mut window: Vec<RlStep> = Vec::new();
    for step in 1..=cfg.rl_updates {
        let idx = sample(&mut rng, starts.len(), cfg.batch);
        window.push(l.step(starts.latents_of(&idx), starts.bootstrap_of(&idx), step)?);
        let mut log = None;
        if step % cfg.log_every == 0 || step == cfg.rl_updates {
            let k = window.len() as f64;
            let m = |f: &dyn Fn(&RlStep) -> f64| window.iter().map(f).sum::<f64>() / k;
            let row = RlLog {
                step,
                imagined_return: m(&|s| s.imagined_return),
                bc_deviation: m(&|s| s.bc_deviation),
                actor_loss: m(&|s| s.actor_loss),
                value_loss: m(&|s| s.value_loss),
                height: m(&|s| s.terms[0]),
                force: m(&|s| s.terms[1]),
                action_cost: m(&|s| s.terms[2]),
            };
            window.clear();
            log = Some(format!(
                "rl {step}: imagined return {:+.4}, bc deviation {:.5}, value loss {:.5}, \
                 height {:.3}, force {:.4}, action {:.5}",
                row.imagined_return,
                row.bc_deviation,
                row.value_loss,
                row.height,
                row.force,
                row.action_cost
            ));
            curve.push(row);
        }
        progress(&Progress {
            phase: "rl",
            step,
            total: cfg.rl_updates,
            log,
        });
    }
    let eval_after = evaluate_imagined(model, &l.actor, &l.aps, &starts.latents, cfg, par)?;
    Ok(RlOutcome {
        actor: l.actor,
        ps: l.aps,
        value: l.value,
        value_ps: l.vps,
        target_ps: l.target,
        curve,
        init_fingerprint,
        eval_before,
        eval_after,
    })
}
