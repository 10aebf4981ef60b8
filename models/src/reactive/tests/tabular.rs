//! The IQL update of [`IqlLearner`] on a tiny deterministic MDP whose expectile values,
//! Q-values and advantage weights are known in closed form.
//!
//! States 0, 1, 2 (and an absorbing 3); unit actions −1 and +1 (dim 1 always 0):
//!
//! | s | a | r | s′ | bootstrap |
//! |---|---|---|---|---|
//! | 0 | −1 | 0 | 1 | 1 |
//! | 0 | +1 | 1 | 2 | 1 |
//! | 1 | −1 | 6 | 3 | 0 |
//! | 1 | +1 | 0 | 3 | 0 |
//! | 2 | −1 | 0 | 3 | 0 |
//! | 2 | +1 | 0.5 | 3 | 0 |
//!
//! With each (s, a) once in the batch, the τ-expectile of the two Q-values {lo, hi} of a state
//! is `lo + τ·(hi − lo)`: V(1) = 0.7·6 = 4.2, V(2) = 0.35, Q(0,−1) = 0.95·4.2 = 3.99,
//! Q(0,+1) = 1 + 0.95·0.35 = 1.3325, V(0) = 1.3325 + 0.7·(3.99 − 1.3325) = 3.19275.
//! The weights are exp(3·(Q − V)) capped at 100 (state 1, action −1: exp(5.4) ≈ 221 → 100).
//! The value table starts at 10 in the absorbing state, so ignoring the bootstrap mask
//! would change every answer.

use vtlift_learning::{gaussian_log_prob, Graph, Par, ParamId, ParamStore, Tensor, Var};

use crate::reactive::{
    awr_weights, td_targets, ActorModel, CriticModel, IqlBatch, IqlLearner, ReactiveConfig, Result,
    ValueModel,
};

/// A batch of states.
type States = Vec<usize>;

struct TabActor {
    mean: ParamId,
}
struct TabQ {
    q1: ParamId,
    q2: ParamId,
}
struct TabV {
    v: ParamId,
}

fn action_index(unit: &Tensor, i: usize) -> usize {
    usize::from(unit.data()[2 * i] > 0.0)
}

impl ActorModel for TabActor {
    type Obs = States;
    fn mean_unit<'g>(&self, g: &'g Graph, ps: &ParamStore, s: &States) -> Result<Var<'g>> {
        Ok(g.param(ps, self.mean).gather_rows(s))
    }
    fn log_prob<'g>(
        &self,
        g: &'g Graph,
        ps: &ParamStore,
        s: &States,
        action: &Tensor,
    ) -> Result<Var<'g>> {
        let mean = self.mean_unit(g, ps, s)?;
        let log_std = g.constant(Tensor::zeros(&[2]));
        let u = g.constant(action.clone());
        Ok(gaussian_log_prob(u, mean, log_std).sum_axis(-1, false))
    }
    fn normalize_action(&self, _: &ParamStore, action: &Tensor) -> Result<Tensor> {
        Ok(action.clone()) // training range [−1, 1]
    }
}

impl CriticModel for TabQ {
    type Obs = States;
    fn q<'g>(
        &self,
        g: &'g Graph,
        ps: &ParamStore,
        s: &States,
        unit: &Tensor,
    ) -> Result<(Var<'g>, Var<'g>)> {
        let rows: Vec<usize> = s
            .iter()
            .enumerate()
            .map(|(i, &s)| 2 * s + action_index(unit, i))
            .collect();
        let n = s.len();
        Ok((
            g.param(ps, self.q1).gather_rows(&rows).reshape(&[n]),
            g.param(ps, self.q2).gather_rows(&rows).reshape(&[n]),
        ))
    }
}

impl ValueModel for TabV {
    type Obs = States;
    fn v<'g>(&self, g: &'g Graph, ps: &ParamStore, s: &States) -> Result<Var<'g>> {
        Ok(g.param(ps, self.v).gather_rows(s).reshape(&[s.len()]))
    }
}

const STATES: [usize; 6] = [0, 0, 1, 1, 2, 2];
const ACTIONS: [f32; 6] = [-1.0, 1.0, -1.0, 1.0, -1.0, 1.0];
const REWARDS: [f32; 6] = [0.0, 1.0, 6.0, 0.0, 0.0, 0.5];
const NEXT: [usize; 6] = [1, 2, 3, 3, 3, 3];
const BOOT: [f32; 6] = [1.0, 1.0, 0.0, 0.0, 0.0, 0.0];

fn batch() -> IqlBatch<States> {
    IqlBatch {
        obs: STATES.to_vec(),
        next_obs: NEXT.to_vec(),
        action: Tensor::new(&[6, 2], ACTIONS.iter().flat_map(|&a| [a, 0.0]).collect()).unwrap(),
        reward: Tensor::new(&[6], REWARDS.to_vec()).unwrap(),
        bootstrap: Tensor::new(&[6], BOOT.to_vec()).unwrap(),
    }
}

fn learner(cfg: &ReactiveConfig) -> IqlLearner<TabActor, TabQ, TabV> {
    let mut aps = ParamStore::new();
    let mean = aps.add("mean", Tensor::zeros(&[4, 2]));
    let mut cps = ParamStore::new();
    let q1 = cps.add("q1", Tensor::from_fn(&[8, 1], |i| 0.3 * i as f32 - 1.0));
    let q2 = cps.add("q2", Tensor::from_fn(&[8, 1], |i| 1.0 - 0.2 * i as f32));
    let mut vps = ParamStore::new();
    let v = vps.add(
        "v",
        Tensor::new(&[4, 1], vec![0.0, 0.0, 0.0, 10.0]).unwrap(),
    );
    IqlLearner::new(
        (TabActor { mean }, aps),
        (TabQ { q1, q2 }, cps),
        (TabV { v }, vps),
        cfg,
        Par::Seq,
    )
}

#[test]
fn tabular_iql_learns_the_expectile_values_and_capped_weights() {
    let cfg = ReactiveConfig {
        lr: 0.05,
        target_ema: 0.05,
        batch: 6,
        ..ReactiveConfig::study()
    };
    let mut iql = learner(&cfg);
    let b = batch();
    let mut out = None;
    for (lr, steps) in [(0.05, 2000), (0.01, 1000), (0.002, 1000), (5e-4, 1000)] {
        iql.set_lr(lr);
        for _ in 0..steps {
            out = Some(iql.step(&b).unwrap());
        }
    }
    let out = out.unwrap();
    let v_true = [3.19275f32, 4.2, 0.35];
    let q_true = [3.99f32, 1.3325, 6.0, 0.0, 0.0, 0.5];
    // Learned expectile values against the analytic τ-expectiles.
    let v = iql.value_of(&vec![0, 1, 2]).unwrap();
    for s in 0..3 {
        assert!(
            (v.data()[s] - v_true[s]).abs() < 5e-3,
            "V({s}) = {}, analytic {}",
            v.data()[s],
            v_true[s]
        );
    }
    // Both critics and the target converge to r + γ·bootstrap·V(s′).
    let unit = b.action.clone();
    let tq = iql.target_q(&b.obs, &unit).unwrap();
    for i in 0..6 {
        assert!(
            (tq.data()[i] - q_true[i]).abs() < 5e-3,
            "min target Q of transition {i} = {}, analytic {}",
            tq.data()[i],
            q_true[i]
        );
    }
    // The update's weights against exp(3·(Q − V)) capped at 100, from the analytic values.
    for i in 0..6 {
        let want = (3.0 * (q_true[i] - v_true[STATES[i]])).exp().min(100.0);
        let got = out.weights[i];
        assert!(
            (got - want).abs() <= 0.02 * want,
            "weight of transition {i} = {got}, analytic {want}"
        );
    }
    assert!((out.weights[2] - 100.0).abs() < 1e-3, "{}", out.weights[2]);
    // AWR with a unit-variance Gaussian: the mean is the weight-averaged action.
    let g = Graph::no_grad(Par::Seq);
    let m = iql
        .actor
        .mean_unit(&g, &iql.aps, &vec![0, 1, 2])
        .unwrap()
        .to_vec();
    for s in 0..3 {
        let (w0, w1) = (out.weights[2 * s], out.weights[2 * s + 1]);
        let want = (w1 - w0) / (w0 + w1);
        assert!(
            (m[2 * s] - want).abs() < 0.02,
            "actor mean at {s}: {}, weighted mean {want}",
            m[2 * s]
        );
    }
}

#[test]
fn weights_are_capped_and_td_targets_respect_the_bootstrap() {
    let w = awr_weights(&[0.0, 1.0, 5.0], &[0.5, 0.0, 0.0], 3.0, 100.0);
    assert!((w[0] - (-1.5f32).exp()).abs() < 1e-6);
    assert!((w[1] - 3f32.exp()).abs() < 1e-4);
    assert!((w[2] - 100.0).abs() < 1e-3);
    let y = td_targets(&[1.0, 2.0], &[1.0, 0.0], &[10.0, 10.0], 0.95);
    assert_eq!(y, vec![1.0 + 9.5, 2.0]);
}
