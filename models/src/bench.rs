//! Throughput benchmark of the learning stack on the study's network shapes.
//!
//! The three measurements replicate `shared/bench/torch_wm_bench.py` computation for
//! computation, so the two can be compared on one machine:
//!
//! * `wm_train`: `WorldModelTrainer.step` at batch 64, horizon 5: encode the observation at
//!   t with ShiftAug, roll the latent 5 steps with 7-dim actions, decode all 6 states,
//!   encode the 5 future observations with the EMA target without grad, the same loss
//!   terms, AdamW (3e-4, weight decay 1e-4), grad-norm clip 20, EMA 0.01.
//! * `encoder_fwd`: the world-model encoder (and the reactive encoder) forward, no grad,
//!   eval mode, batch 256.
//! * `iql_update`: `IQLTrainer.step` at batch 256: expectile value step, AWR actor step,
//!   TD twin-Q step, each with Adam 3e-4 and clip 10, target-critic EMA 0.005.
//!
//! FLOPs are counted as the torch script counts them: 2 × MACs of every Linear/Conv2d
//! call, plus the weight gradient where the weight is trained and the input gradient where
//! the input requires one. Everything else (ShiftAug, activations, norms, losses,
//! optimisers, EMA) is in the timings but not in the FLOPs. Inputs are random data made
//! once before timing, as in the torch script.

use std::time::Instant;

use serde_json::{json, Value};
use vtlift_learning::kernels::peak;
use vtlift_learning::optim::ema_update;
use vtlift_learning::{
    clip_grad_norm, Adam, AdamConfig, Graph, ImageBatch, Par, ParamStore, Tensor,
};
use vtlift_rng::Rng;

use crate::nets::{
    ReactiveActor, ReactiveEncoder, TwinQ, ValueNet, WorldModel, HISTORY, IMG_C, IMG_HW, LATENT,
    POLICY_ACT, PROP, TACT, WM_ACT,
};

const HORIZON: usize = 5;
const WM_BATCH: usize = 64;
const ENC_BATCH: usize = 256;
const IQL_BATCH: usize = 256;
const WARMUP: usize = 3;
const REPEATS: usize = 3;
/// A repeat during which other processes used more than this share of the CPUs is redone
/// (at most `3·REPEATS` repeats in all), as in the torch script.
const MAX_FOREIGN: f64 = 0.05;

/// Why the learning benchmark could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    /// `VTLIFT_SIMD` names no kernel level this CPU runs.
    #[error("VTLIFT_SIMD: {0}")]
    Simd(String),
    /// The worker pool could not be started.
    #[error("thread pool: {0}")]
    Pool(#[from] crate::PoolError),
    /// An engine error (a tensor of the wrong shape, the optimiser).
    #[error(transparent)]
    Learning(#[from] vtlift_learning::Error),
    /// A network entry point rejected its input.
    #[error(transparent)]
    Net(#[from] crate::nets::NetError),
}

type BenchResult<T> = Result<T, BenchError>;

fn err<E: Into<BenchError>>(e: E) -> BenchError {
    e.into()
}

fn images(n: usize, rng: &mut Rng) -> BenchResult<ImageBatch> {
    let len = n * IMG_C * IMG_HW * IMG_HW;
    ImageBatch::new(
        [n, IMG_C, IMG_HW, IMG_HW],
        (0..len).map(|_| rng.below(256) as u8).collect(),
    )
    .map_err(err)
}

fn randn(shape: &[usize], rng: &mut Rng) -> Tensor {
    Tensor::from_fn(shape, |_| rng.standard_normal() as f32)
}

fn bernoulli(shape: &[usize], rng: &mut Rng) -> Tensor {
    Tensor::from_fn(shape, |_| rng.below(2) as f32)
}

/// Rows `t·per .. (t+1)·per` of a time-major tensor.
fn time_slice(t: &Tensor, start: usize, len: usize) -> BenchResult<Tensor> {
    let per: usize = t.shape()[1..].iter().product();
    let mut shape = t.shape().to_vec();
    shape[0] = len;
    Tensor::new(&shape, t.data()[start * per..(start + len) * per].to_vec()).map_err(err)
}

/// Time-major world-model batch, as `make_wm_batch`.
struct WmBatch {
    rgb0: ImageBatch,
    rgb_future: ImageBatch,
    tactile: Tensor,
    proprio: Tensor,
    action: Vec<Tensor>,
    t_force: Tensor,
    t_height: Tensor,
    t_peak: Tensor,
    t_support: Tensor,
    t_contact: Tensor,
    t_reward: Tensor,
    t_rgb16: Tensor,
}

impl WmBatch {
    fn new(b: usize, rng: &mut Rng) -> BenchResult<Self> {
        let t1 = HORIZON + 1;
        let all = images(t1 * b, rng)?;
        // Image target: the newest frame of each observation, area-pooled 64 → 16, / 255.
        let mut rgb16 = vec![0.0f32; t1 * b * 3 * 256];
        for n in 0..t1 * b {
            for c in 0..3 {
                let src = &all.data()[(n * IMG_C + IMG_C - 3 + c) * 4096..][..4096];
                for y in 0..16 {
                    for x in 0..16 {
                        let mut s = 0.0f32;
                        for dy in 0..4 {
                            for dx in 0..4 {
                                s += src[(4 * y + dy) * 64 + 4 * x + dx] as f32 / 255.0;
                            }
                        }
                        rgb16[((n * 3 + c) * 16 + y) * 16 + x] = s / 16.0;
                    }
                }
            }
        }
        let tactile = randn(&[t1, b, HISTORY, TACT], rng);
        let proprio = randn(&[t1, b, HISTORY, PROP], rng);
        let action = (0..HORIZON)
            .map(|_| Tensor::from_fn(&[b, WM_ACT], |_| rng.next_f32() * 2.0 - 1.0))
            .collect();
        Ok(Self {
            rgb0: all.narrow(0, b),
            rgb_future: all.narrow(b, HORIZON * b),
            t_force: randn(&[t1, b, TACT], rng),
            t_height: randn(&[t1, b, 1], rng),
            t_peak: randn(&[t1, b, 2], rng),
            t_support: bernoulli(&[t1, b, 1], rng),
            t_contact: bernoulli(&[t1, b, 2], rng),
            t_reward: randn(&[t1, b, 1], rng),
            t_rgb16: Tensor::new(&[t1, b, 3, 16, 16], rgb16).map_err(err)?,
            tactile,
            proprio,
            action,
        })
    }
}

struct WmTrainer {
    wm: WorldModel,
    ps: ParamStore,
    target: ParamStore,
    opt: Adam,
    aug: Rng,
    par: Par,
}

impl WmTrainer {
    fn new(par: Par) -> Self {
        let (wm, ps) = WorldModel::new(0, false);
        let mut target = ps.clone();
        target.set_all_frozen(true);
        let opt = Adam::adamw(
            AdamConfig {
                lr: 3e-4,
                weight_decay: 1e-4,
                ..AdamConfig::default()
            },
            &ps,
        );
        Self {
            wm,
            ps,
            target,
            opt,
            aug: Rng::for_purpose(0, "bench/shift-aug"),
            par,
        }
    }

    fn step(&mut self, b: &WmBatch) -> BenchResult<f32> {
        let (wm, ps) = (&self.wm, &self.ps);
        let bsz = b.rgb0.shape()[0];
        let (loss_value, mut grads) = {
            let g = Graph::new(self.par);
            let tact0 = time_slice(&b.tactile, 0, 1)?
                .reshape(&[bsz, HISTORY, TACT])
                .map_err(err)?;
            let prop0 = time_slice(&b.proprio, 0, 1)?
                .reshape(&[bsz, HISTORY, PROP])
                .map_err(err)?;
            let mut z = wm
                .encode(&g, ps, &b.rgb0, &tact0, &prop0, Some(&mut self.aug))
                .map_err(err)?;
            let mut states = vec![z];
            for a in &b.action {
                z = wm.next(ps, z, g.constant(a.clone())).map_err(err)?;
                states.push(z);
            }
            let zs = g.stack(&states, 0);
            let pred = wm.decode(ps, zs).map_err(err)?;
            let z_tgt = {
                let tg = Graph::no_grad(self.par);
                let n = HORIZON * bsz;
                let tact = time_slice(&b.tactile, 1, HORIZON)?
                    .reshape(&[n, HISTORY, TACT])
                    .map_err(err)?;
                let prop = time_slice(&b.proprio, 1, HORIZON)?
                    .reshape(&[n, HISTORY, PROP])
                    .map_err(err)?;
                let zt = wm
                    .encode(&tg, &self.target, &b.rgb_future, &tact, &prop, None)
                    .map_err(err)?;
                zt.value().reshape(&[HORIZON, bsz, LATENT]).map_err(err)?
            };
            let c = |t: &Tensor| g.constant(t.clone());
            // reward: masked mean with has_reward = 1 for every sample.
            let mask = g.constant(Tensor::ones(&[1, bsz, 1]));
            let denom = ((bsz * (HORIZON + 1)) as f32).max(1.0);
            let reward = (pred.reward.huber_elementwise(c(&b.t_reward), 1.0) * mask)
                .sum()
                .div_scalar(denom);
            let latent = zs.narrow(0, 1, HORIZON).mse_loss(g.constant(z_tgt));
            let bce = pred.support.bce_with_logits_loss(c(&b.t_support))
                + pred.contact.bce_with_logits_loss(c(&b.t_contact));
            let loss = pred.force.huber_loss(c(&b.t_force))
                + pred.height.huber_loss(c(&b.t_height))
                + pred.peak.huber_loss(c(&b.t_peak))
                + bce.mul_scalar(0.25)
                + reward.mul_scalar(0.5)
                + pred.rgb16.mse_loss(c(&b.t_rgb16)).mul_scalar(0.5)
                + latent.mul_scalar(20.0);
            (loss.item(), g.backward(loss))
        };
        self.ps.zero_grad();
        self.ps.accumulate(&mut grads);
        clip_grad_norm(&mut self.ps, 20.0, false).map_err(err)?;
        self.opt.step(&mut self.ps).map_err(err)?;
        ema_update(&mut self.target, &self.ps, 0.01).map_err(err)?;
        Ok(loss_value)
    }
}

/// One observation batch of the reactive networks.
struct Obs {
    rgb: ImageBatch,
    tactile: Tensor,
    proprio: Tensor,
}

impl Obs {
    fn new(b: usize, rng: &mut Rng) -> BenchResult<Self> {
        Ok(Self {
            rgb: images(b, rng)?,
            tactile: randn(&[b, HISTORY, TACT], rng),
            proprio: randn(&[b, HISTORY, PROP], rng),
        })
    }
}

struct IqlBatch {
    obs: Obs,
    next_obs: Obs,
    action: Tensor,
    reward: Tensor,
    bootstrap: Tensor,
}

struct IqlTrainer {
    actor: ReactiveActor,
    aps: ParamStore,
    critic: TwinQ,
    cps: ParamStore,
    value: ValueNet,
    vps: ParamStore,
    target: ParamStore,
    opts: [Adam; 3],
    par: Par,
}

const DISCOUNT: f32 = 0.95;
const EXPECTILE: f32 = 0.7;
const BETA: f32 = 3.0;
const WEIGHT_CAP: f32 = 100.0;
const IQL_EMA: f32 = 0.005;
const IQL_CLIP: f32 = 10.0;

fn update(
    ps: &mut ParamStore,
    opt: &mut Adam,
    grads: &mut vtlift_learning::Gradients,
) -> BenchResult<()> {
    ps.zero_grad();
    ps.accumulate(grads);
    clip_grad_norm(ps, IQL_CLIP, true).map_err(err)?;
    opt.step(ps).map_err(err)
}

impl IqlTrainer {
    fn new(par: Par) -> Self {
        let (actor, aps) = ReactiveActor::new(1, false);
        let (critic, cps) = TwinQ::new(2, false);
        let (value, vps) = ValueNet::new(3, false);
        let mut target = cps.clone();
        target.set_all_frozen(true);
        let cfg = AdamConfig {
            lr: 3e-4,
            ..AdamConfig::default()
        };
        let opts = [
            Adam::new(cfg, &vps),
            Adam::new(cfg, &aps),
            Adam::new(cfg, &cps),
        ];
        Self {
            actor,
            aps,
            critic,
            cps,
            value,
            vps,
            target,
            opts,
            par,
        }
    }

    fn step(&mut self, b: &IqlBatch) -> BenchResult<f32> {
        let o = &b.obs;
        let unit = self
            .actor
            .normalize_action(&self.aps, &b.action)
            .map_err(err)?;
        let target_q = {
            let g = Graph::no_grad(self.par);
            let (q1, q2) = self
                .critic
                .forward(&g, &self.target, &o.rgb, &o.tactile, &o.proprio, &unit)
                .map_err(err)?;
            q1.minimum(q2).value()
        };
        // Value: expectile regression towards min of the target twin-Q.
        let (v_loss, mut grads) = {
            let g = Graph::new(self.par);
            let v = self
                .value
                .forward(&g, &self.vps, &o.rgb, &o.tactile, &o.proprio)
                .map_err(err)?;
            let loss = (g.constant(target_q.clone()) - v).expectile_loss(EXPECTILE);
            (loss.item(), g.backward(loss))
        };
        update(&mut self.vps, &mut self.opts[0], &mut grads)?;
        let (weights, td) = {
            let g = Graph::no_grad(self.par);
            let v = self
                .value
                .forward(&g, &self.vps, &o.rgb, &o.tactile, &o.proprio)
                .map_err(err)?
                .value();
            let cap = WEIGHT_CAP.ln();
            let w = Tensor::from_fn(v.shape(), |i| {
                (BETA * (target_q.data()[i] - v.data()[i])).min(cap).exp()
            });
            let n = &b.next_obs;
            let vn = self
                .value
                .forward(&g, &self.vps, &n.rgb, &n.tactile, &n.proprio)
                .map_err(err)?
                .value();
            let td = Tensor::from_fn(vn.shape(), |i| {
                b.reward.data()[i] + DISCOUNT * b.bootstrap.data()[i] * vn.data()[i]
            });
            (w, td)
        };
        // Actor: advantage-weighted Gaussian log-likelihood of the dataset action.
        let (a_loss, mut grads) = {
            let g = Graph::new(self.par);
            let lp = self
                .actor
                .log_prob(&g, &self.aps, &o.rgb, &o.tactile, &o.proprio, &b.action)
                .map_err(err)?;
            let loss = -(g.constant(weights) * lp).mean();
            (loss.item(), g.backward(loss))
        };
        update(&mut self.aps, &mut self.opts[1], &mut grads)?;
        // Twin-Q: TD regression to r + γ·V(s').
        let (q_loss, mut grads) = {
            let g = Graph::new(self.par);
            let (q1, q2) = self
                .critic
                .forward(&g, &self.cps, &o.rgb, &o.tactile, &o.proprio, &unit)
                .map_err(err)?;
            let tdv = g.constant(td);
            let loss = ((q1 - tdv).square() + (q2 - tdv).square()).mean();
            (loss.item(), g.backward(loss))
        };
        update(&mut self.cps, &mut self.opts[2], &mut grads)?;
        ema_update(&mut self.target, &self.cps, IQL_EMA).map_err(err)?;
        Ok(v_loss + a_loss + q_loss)
    }
}

/// 2·MACs of a Linear on `rows` rows.
fn lin(rows: usize, i: usize, o: usize) -> u64 {
    2 * (rows * i * o) as u64
}

/// Forward FLOPs of the four convolutions per image, one entry per layer.
fn conv_flops() -> [u64; 4] {
    [
        2 * 16 * 29 * 29 * 9 * 49,
        2 * 16 * 13 * 13 * 16 * 25,
        2 * 16 * 6 * 6 * 16 * 9,
        2 * 16 * 4 * 4 * 16 * 9,
    ]
}

/// FLOPs of an encoder pass on `n` images: forward only (`grad = false`) or with the
/// weight gradients everywhere and input gradients where the input requires one.
fn encoder_flops(n: usize, grad: bool) -> u64 {
    let c = conv_flops();
    let (first, rest) = if grad { (2, 3) } else { (1, 1) };
    let conv = n as u64 * (first * c[0] + rest * (c[1] + c[2] + c[3]));
    let mlps = first * (lin(n, 18, 64) + lin(n, 27, 64))
        + rest * (lin(n, 64, 64) + lin(n, 64, 32) + lin(n, 352, 256) + lin(n, 256, 128));
    conv + mlps
}

/// FLOPs of one world-model training step.
fn wm_flops(b: usize) -> u64 {
    let dynamics = HORIZON as u64 * 3 * (lin(b, 135, 384) + lin(b, 384, 384) + lin(b, 384, 128));
    let m = (HORIZON + 1) * b;
    let heads = 3 * (lin(m, 128, 128) + lin(m, 128, 13) + lin(m, 128, 256) + lin(m, 256, 768));
    encoder_flops(b, true) + dynamics + heads + encoder_flops(HORIZON * b, false)
}

/// FLOPs of one IQL update.
fn iql_flops(b: usize) -> u64 {
    let q_head = |k: u64| 2 * k * (lin(b, 130, 256) + lin(b, 256, 256) + lin(b, 256, 1));
    let v_head = |k: u64| k * (lin(b, 128, 256) + lin(b, 256, 256) + lin(b, 256, 1));
    let a_head = 3 * (lin(b, 128, 128) + lin(b, 128, 128) + lin(b, 128, 2));
    let target = encoder_flops(b, false) + q_head(1);
    let value = encoder_flops(b, true) + v_head(3);
    let value_nograd = 2 * (encoder_flops(b, false) + v_head(1));
    let actor = encoder_flops(b, true) + a_head;
    let critic = encoder_flops(b, true) + q_head(3);
    target + value + value_nograd + actor + critic
}

/// (machine busy CPU seconds, this process's CPU seconds) from /proc, if readable.
fn cpu_snapshot() -> Option<(f64, f64)> {
    const TICK: f64 = 100.0; // Linux USER_HZ
    let stat = std::fs::read_to_string("/proc/stat").ok()?;
    let v: Vec<f64> = stat
        .lines()
        .next()?
        .split_whitespace()
        .skip(1)
        .filter_map(|x| x.parse().ok())
        .collect();
    let busy = (v.first()? + v.get(1)? + v.get(2)? + v.get(5)? + v.get(6)?) / TICK;
    let own = std::fs::read_to_string("/proc/self/stat").ok()?;
    let after = own.rsplit_once(')')?.1;
    let f: Vec<f64> = after
        .split_whitespace()
        .filter_map(|x| x.parse().ok())
        .collect();
    // Fields after the command: state(0) ppid(1) … utime(11) stime(12) (state is not numeric).
    let utime = *f.get(10)?;
    let stime = *f.get(11)?;
    Some((busy, (utime + stime) / TICK))
}

/// Share of the machine's CPU time used by other processes between two snapshots.
fn foreign_share(a: (f64, f64), b: (f64, f64), wall: f64, ncpu: f64) -> f64 {
    ((b.0 - a.0) - (b.1 - a.1)).max(0.0) / (wall * ncpu)
}

/// Waits (up to two minutes) until other processes use at most `MAX_FOREIGN` of the CPUs
/// over half a second, like the torch script's `wait_for_quiet`.
fn wait_for_quiet(ncpu: f64) {
    let deadline = Instant::now() + std::time::Duration::from_secs(120);
    loop {
        let (Some(a), t) = (cpu_snapshot(), Instant::now()) else {
            return;
        };
        std::thread::sleep(std::time::Duration::from_millis(500));
        let Some(b) = cpu_snapshot() else { return };
        if foreign_share(a, b, t.elapsed().as_secs_f64(), ncpu) <= MAX_FOREIGN
            || Instant::now() > deadline
        {
            return;
        }
    }
}

/// Times `f`: warm-up, then repeats of `steps` calls, each after waiting for a quiet
/// machine; repeats disturbed by other processes are redone. Returns (seconds per call:
/// best, median, log).
fn time_it(
    steps: usize,
    wait: bool,
    mut f: impl FnMut() -> BenchResult<()>,
) -> BenchResult<(f64, f64, Vec<Value>)> {
    for _ in 0..WARMUP {
        f()?;
    }
    let ncpu = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    let mut log = Vec::new();
    let mut clean = Vec::new();
    let mut all = Vec::new();
    while clean.len() < REPEATS && all.len() < 3 * REPEATS {
        if wait {
            wait_for_quiet(ncpu);
        }
        f()?;
        let a = cpu_snapshot();
        let t = Instant::now();
        for _ in 0..steps.max(1) {
            f()?;
        }
        let wall = t.elapsed().as_secs_f64();
        let foreign = match (a, cpu_snapshot()) {
            (Some(a), Some(b)) => foreign_share(a, b, wall, ncpu),
            _ => 0.0,
        };
        let per = wall / steps.max(1) as f64;
        all.push(per);
        if foreign <= MAX_FOREIGN {
            clean.push(per);
        }
        log.push(json!({"sec_per_step": per, "foreign_cpu_share": (foreign * 1e4).round() / 1e4, "clean": foreign <= MAX_FOREIGN}));
    }
    let mut use_ = if clean.len() >= REPEATS { clean } else { all };
    use_.sort_by(f64::total_cmp);
    Ok((use_[0], use_[use_.len() / 2], log))
}

fn report(flops: u64, best: f64, median: f64, log: Vec<Value>, per_item: usize) -> Value {
    json!({
        "flops_per_step": flops,
        "ms_per_step_median": median * 1e3,
        "ms_per_step_best": best * 1e3,
        "per_s_median": per_item as f64 / median,
        "per_s_best": per_item as f64 / best,
        "gflops_per_s_median": flops as f64 / median / 1e9,
        "repeat_log": log,
    })
}

/// Per-phase profile of `steps` more calls of `f` (after the timed repeats): for each phase
/// seconds and GFLOP per call, GFLOP/s and share of the call; `other` is the rest of the
/// call (activations, norms, losses, data handling).
fn profile_of(steps: usize, mut f: impl FnMut() -> BenchResult<()>) -> BenchResult<Value> {
    use vtlift_learning::profile::{self, Phase};
    let steps = steps.max(1);
    profile::reset();
    profile::enable(true);
    let t = Instant::now();
    let run = (0..steps).try_for_each(|_| f());
    let wall = t.elapsed().as_secs_f64() / steps as f64;
    profile::enable(false);
    run?;
    let totals = profile::totals();
    let mut out = serde_json::Map::new();
    let mut listed = 0.0;
    for (p, tot) in Phase::ALL.iter().zip(totals) {
        let sec = tot.seconds / steps as f64;
        let gflop = tot.flops as f64 / steps as f64 / 1e9;
        listed += sec;
        out.insert(
            p.name().into(),
            json!({
                "ms_per_step": sec * 1e3,
                "gflop_per_step": gflop,
                "gflops_per_s": if tot.flops > 0 { json!(gflop / sec) } else { Value::Null },
                "share": sec / wall,
            }),
        );
    }
    out.insert(
        "other".into(),
        json!({"ms_per_step": (wall - listed) * 1e3, "share": (wall - listed) / wall}),
    );
    out.insert("ms_per_step".into(), json!(wall * 1e3));
    Ok(Value::Object(out))
}

fn run(o: &BenchOptions, threads: usize) -> BenchResult<Value> {
    let (steps, wait) = (o.steps, o.wait_for_quiet);
    let par = if threads > 1 {
        Par::rayon(threads)
    } else {
        Par::Seq
    };
    let mut rng = Rng::for_purpose(0, "bench/data");
    let want = |p: BenchPart| o.parts.contains(&p);
    let skipped = || json!({"skipped": true});
    // Measured before and after the timings (the better of the two): a shared machine's
    // speed drifts within a sitting.
    let peak_before = peak::measure(5);
    let mut wm_rep = if want(BenchPart::Wm) {
        let wm_batch = WmBatch::new(WM_BATCH, &mut rng)?;
        let mut wm = WmTrainer::new(par);
        let (best, med, log) = time_it(steps, wait, || wm.step(&wm_batch).map(|_| ()))?;
        let mut r = report(wm_flops(WM_BATCH), best, med, log, 1);
        r["profile"] = profile_of(steps, || wm.step(&wm_batch).map(|_| ()))?;
        r
    } else {
        skipped()
    };
    let (enc_rep, rx_rep) = if want(BenchPart::Enc) {
        encoder_reports(steps, wait, par, &mut rng)?
    } else {
        (skipped(), skipped())
    };
    let mut iql_rep = if want(BenchPart::Iql) {
        let iql_batch = IqlBatch {
            obs: Obs::new(IQL_BATCH, &mut rng)?,
            next_obs: Obs::new(IQL_BATCH, &mut rng)?,
            action: Tensor::from_fn(&[IQL_BATCH, POLICY_ACT], |_| rng.next_f32() * 2.0 - 1.0),
            reward: randn(&[IQL_BATCH], &mut rng),
            bootstrap: Tensor::ones(&[IQL_BATCH]),
        };
        let mut iql = IqlTrainer::new(par);
        let (best, med, log) =
            time_it(steps.div_ceil(2), wait, || iql.step(&iql_batch).map(|_| ()))?;
        let mut r = report(iql_flops(IQL_BATCH), best, med, log, 1);
        r["profile"] = profile_of(steps.div_ceil(2), || iql.step(&iql_batch).map(|_| ()))?;
        r
    } else {
        skipped()
    };
    let val = |r: &Value, k: &str| r[k].as_f64().unwrap_or(f64::NAN);
    let peak = match (peak_before, peak::measure(5)) {
        (Some(a), Some(b)) => Some(if a.gflops >= b.gflops { a } else { b }),
        (a, b) => a.or(b),
    };
    if let Some(p) = peak {
        for r in [&mut wm_rep, &mut iql_rep] {
            if let Some(g) = r["gflops_per_s_median"].as_f64() {
                r["share_of_fma_peak"] = json!(g / p.gflops);
            }
        }
    }
    let fma_peak = match peak {
        Some(p) => json!({"gflops": p.gflops, "level": p.level.name(), "threads": p.threads,
            "how": "independent register FMAs on every worker thread, best of 5 before and 5 after the timings"}),
        None => json!({"skipped": "this CPU has no AVX2/AVX-512 FMA level"}),
    };
    Ok(json!({
        "fma_peak": fma_peak,
        "wm_train_steps_per_s": val(&wm_rep, "per_s_median"),
        "encoder_images_per_s": val(&enc_rep, "per_s_median"),
        "iql_updates_per_s": val(&iql_rep, "per_s_median"),
        "gflops": val(&wm_rep, "gflops_per_s_median"),
        "threads": threads,
        "simd": format!("{:?}", vtlift_learning::kernels::simd::level()),
        "simd_level": vtlift_learning::kernels::simd::level().name(),
        "simd_best_on_cpu": vtlift_learning::kernels::simd::detect().name(),
        "wm_train": wm_rep,
        "encoder_fwd": {"wm_encoder": enc_rep, "reactive_encoder": rx_rep},
        "iql_update": iql_rep,
        "batch": {"wm": WM_BATCH, "horizon": HORIZON, "encoder": ENC_BATCH, "iql": IQL_BATCH},
    }))
}

/// Encoder forward timings (world-model encoder, reactive encoder), no grad, batch 256.
fn encoder_reports(
    steps: usize,
    wait: bool,
    par: Par,
    rng: &mut Rng,
) -> BenchResult<(Value, Value)> {
    let enc_obs = Obs::new(ENC_BATCH, rng)?;
    let (wm_model, wm_ps) = WorldModel::new(0, false);
    let (best, med, log) = time_it(steps, wait, || {
        let g = Graph::no_grad(par);
        wm_model
            .encode(
                &g,
                &wm_ps,
                &enc_obs.rgb,
                &enc_obs.tactile,
                &enc_obs.proprio,
                None,
            )
            .map(|_| ())
            .map_err(err)
    })?;
    let enc_rep = report(encoder_flops(ENC_BATCH, false), best, med, log, ENC_BATCH);
    let (rx, rx_ps) = ReactiveEncoder::new(0, false);
    let (best, med, log) = time_it(steps, wait, || {
        let g = Graph::no_grad(par);
        rx.forward(&g, &rx_ps, &enc_obs.rgb, &enc_obs.tactile, &enc_obs.proprio)
            .map(|_| ())
            .map_err(err)
    })?;
    let rx_rep = report(encoder_flops(ENC_BATCH, false), best, med, log, ENC_BATCH);
    Ok((enc_rep, rx_rep))
}

/// A part of the learning benchmark.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum BenchPart {
    /// The world-model training step.
    Wm,
    /// The encoders' forward pass.
    Enc,
    /// The IQL update.
    Iql,
}

impl BenchPart {
    /// Every part, in the order they run.
    pub const ALL: [BenchPart; 3] = [BenchPart::Wm, BenchPart::Enc, BenchPart::Iql];

    /// The name `bench learning --only` takes.
    pub fn name(self) -> &'static str {
        match self {
            BenchPart::Wm => "wm",
            BenchPart::Enc => "enc",
            BenchPart::Iql => "iql",
        }
    }
}

impl std::str::FromStr for BenchPart {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        BenchPart::ALL
            .into_iter()
            .find(|p| p.name() == s.trim())
            .ok_or_else(|| format!("unknown benchmark part `{s}`: expected wm, enc or iql"))
    }
}

/// What [`learning_bench`] times, and how.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Timed calls per repeat (half as many for the IQL update).
    pub steps: usize,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// The parts to time; the others report `{"skipped": true}`.
    pub parts: Vec<BenchPart>,
    /// Before each repeat, wait (up to two minutes) until other processes leave the CPUs
    /// nearly idle, as the torch script does; off for profiling on a busy machine.
    pub wait_for_quiet: bool,
}

impl BenchOptions {
    /// Every part, `steps` calls per repeat, waiting for a quiet machine.
    pub fn all(steps: usize, threads: usize) -> Self {
        Self {
            steps,
            threads,
            parts: BenchPart::ALL.to_vec(),
            wait_for_quiet: true,
        }
    }
}

/// Runs the learning benchmark and returns its JSON report.
pub fn learning_bench(o: &BenchOptions) -> Result<serde_json::Value, BenchError> {
    // A bad VTLIFT_SIMD is an error here rather than a panic inside the first kernel.
    vtlift_learning::kernels::simd::from_env(std::env::var("VTLIFT_SIMD").ok().as_deref())
        .map_err(BenchError::Simd)?;
    crate::in_pool(o.threads, |threads| run(o, threads))?
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bench_parts_parse_by_name() {
        for p in BenchPart::ALL {
            assert_eq!(p.name().parse::<BenchPart>(), Ok(p));
        }
        assert!("gpu"
            .parse::<BenchPart>()
            .unwrap_err()
            .contains("wm, enc or iql"));
    }

    #[test]
    fn flop_counts_equal_the_torch_scripts() {
        // Printed by torch_wm_bench.py (shape hooks == FlopCounterMode).
        assert_eq!(wm_flops(64), 7_728_977_920);
        assert_eq!(iql_flops(256), 36_240_596_992);
        assert_eq!(encoder_flops(256, false), 3_720_912_896);
    }

    #[test]
    fn one_step_of_each_runs_and_is_finite() {
        let mut rng = Rng::for_purpose(1, "bench-test");
        let b = WmBatch::new(2, &mut rng).unwrap();
        let mut wm = WmTrainer::new(Par::Seq);
        let l0 = wm.step(&b).unwrap();
        assert!(l0.is_finite());
        let mk = |rng: &mut Rng| Obs::new(2, rng).unwrap();
        let batch = IqlBatch {
            obs: mk(&mut rng),
            next_obs: mk(&mut rng),
            action: Tensor::from_fn(&[2, 2], |i| i as f32 * 0.3 - 0.5),
            reward: Tensor::ones(&[2]),
            bootstrap: Tensor::ones(&[2]),
        };
        let mut iql = IqlTrainer::new(Par::Seq);
        assert!(iql.step(&batch).unwrap().is_finite());
        // The EMA target moved towards the trained critic.
        let id = iql.cps.ids().next().unwrap();
        assert_ne!(
            iql.target.value(id),
            IqlTrainer::new(Par::Seq).cps.value(id)
        );
    }
}
