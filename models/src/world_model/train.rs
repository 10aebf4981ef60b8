//! The world-model training loop.

use std::time::Instant;

use serde::{Deserialize, Serialize};
use vtlift_learning::optim::ema_update;
use vtlift_learning::{clip_grad_norm, Adam, AdamConfig, Graph, Par, ParamStore};
use vtlift_rng::Rng;

use super::checkpoint::{DataInfo, WmSidecar, FORMAT, FORMAT_VERSION};
use super::config::{Modality, WmConfig};
use super::loss::{loss_vars, LossTerms, LossVars, NormTargets};
use super::rollout::unroll;
use super::{apply_stats, Result, WmError};
use crate::data::{shuffled, windows, Dataset, NormStats, Split, Window, WindowBatch, WindowSpec};
use crate::nets::{WorldModel, LATENT};

/// What to train.
#[derive(Clone, Debug)]
pub struct TrainOptions {
    /// Visuotactile or vision only.
    pub modality: Modality,
    /// Training seed: initialisation, shuffles and ShiftAug derive from it.
    pub seed: u64,
    /// Hyper-parameters.
    pub config: WmConfig,
    /// Worker threads of GEMM, convolution and batch assembly (≤ 1: sequential).
    pub threads: usize,
    /// Stop after this many updates in all, without validating (step-time profiling);
    /// `None`: the full run.
    pub profile_updates: Option<usize>,
}

/// Progress reports of [`train_world_model`].
#[derive(Clone, Debug)]
pub enum Progress<'a> {
    /// Before the first update.
    Start {
        /// Updates the run will make.
        total_updates: usize,
        /// Training windows per epoch.
        train_windows: usize,
        /// Validation windows.
        val_windows: usize,
    },
    /// After every update.
    Update {
        /// Epoch (1-based).
        epoch: usize,
        /// Updates so far.
        update: usize,
        /// Unweighted loss terms of this update.
        terms: &'a LossTerms,
        /// Eq. (4) of this update.
        loss: f64,
    },
    /// After every epoch's validation.
    Epoch(&'a EpochRecord),
}

/// One point of the validation curve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpochRecord {
    /// Epoch (1-based).
    pub epoch: usize,
    /// Updates so far.
    pub updates: usize,
    /// Mean training terms of the epoch.
    pub train: LossTerms,
    /// Validation terms (eval mode: no ShiftAug).
    pub val: LossTerms,
    /// Validation Eq. (4).
    pub val_total: f64,
    /// Validation Eq. (4) without the latent term (the selection criterion).
    pub val_selection: f64,
    /// Seconds since the start of training.
    #[serde(default)]
    pub elapsed_s: f64,
}

/// A trained world model: the selected parameters and the sidecar describing them.
#[derive(Clone, Debug)]
pub struct Trained {
    /// The network.
    pub wm: WorldModel,
    /// Parameters and buffers of the selected epoch.
    pub ps: ParamStore,
    /// The sidecar (written next to the checkpoint).
    pub sidecar: WmSidecar,
}

/// Both stores and the pieces one update needs.
struct Learner<'a> {
    wm: WorldModel,
    ps: ParamStore,
    target: ParamStore,
    opt: Adam,
    aug: Rng,
    par: Par,
    cfg: &'a WmConfig,
    stats: &'a NormStats,
}

impl Learner<'_> {
    /// Eq. (4) on a batch; the latent target is the EMA model's encoding of the K future
    /// observations without gradients. Online images are shifted when `train` and
    /// ShiftAug is on.
    fn loss<'g>(&mut self, g: &'g Graph, b: &WindowBatch, train: bool) -> Result<LossVars<'g>> {
        let k = b.horizon;
        let tactile0 = b.tactile_at(0)?;
        let proprio0 = b.proprio_at(0)?;
        let aug = (train && self.cfg.shift_aug).then_some(&mut self.aug);
        let zs = unroll(
            g,
            &self.wm,
            &self.ps,
            (&b.rgb0, &tactile0, &proprio0),
            &b.action,
            aug,
        )?;
        let pred = self.wm.decode(&self.ps, zs)?;
        let future_rgb = b
            .rgb_future
            .as_ref()
            .ok_or_else(|| WmError::Config("batch without future images".into()))?;
        let z_target = {
            let tg = Graph::no_grad(self.par);
            let tac = WindowBatch::steps(&b.tactile, 1, k)?;
            let prop = WindowBatch::steps(&b.proprio, 1, k)?;
            let z = self
                .wm
                .encode(&tg, &self.target, future_rgb, &tac, &prop, None)?;
            z.value().reshape(&[k, b.size(), LATENT])?
        };
        let targets = NormTargets::new(b, self.stats);
        Ok(loss_vars(
            g,
            &pred,
            &targets,
            Some((zs.narrow(0, 1, k), z_target)),
            &self.cfg.weights,
        ))
    }

    fn update(&mut self, b: &WindowBatch) -> Result<LossTerms> {
        let (terms, mut grads) = {
            let g = Graph::new(self.par);
            let l = self.loss(&g, b, true)?;
            (l.values(), g.backward(l.total))
        };
        self.ps.zero_grad();
        self.ps.accumulate(&mut grads);
        clip_grad_norm(&mut self.ps, self.cfg.clip, true)?;
        self.opt.step(&mut self.ps)?;
        ema_update(&mut self.target, &self.ps, self.cfg.ema)?;
        Ok(terms)
    }

    fn validate(&mut self, ds: &Dataset, val: &[Window]) -> Result<LossTerms> {
        let mut mean = LossTerms::default();
        for chunk in val.chunks(self.cfg.batch.max(64)) {
            let b = WindowBatch::build(ds, chunk, self.cfg.horizon, true)?;
            let g = Graph::no_grad(self.par);
            let terms = self.loss(&g, &b, false)?.values();
            mean.add_scaled(&terms, chunk.len() as f64 / val.len() as f64);
        }
        Ok(mean)
    }
}

fn capped(mut v: Vec<usize>, cap: Option<usize>) -> Vec<usize> {
    if let Some(c) = cap {
        v.truncate(c);
    }
    v
}

/// Trains a world model on the dataset's training episodes, selecting the epoch with the
/// lowest validation loss without the latent term. Deterministic for a seed and thread
/// count. `progress` receives [`Progress`] reports (e.g. for a progress bar).
pub fn train_world_model(
    ds: &Dataset,
    opts: &TrainOptions,
    progress: &mut (dyn FnMut(Progress<'_>) + Send),
) -> Result<Trained> {
    let cfg = &opts.config;
    cfg.check()?;
    crate::in_pool(opts.threads.max(1), |threads| {
        run(ds, opts, threads, progress)
    })?
}

fn run(
    ds: &Dataset,
    opts: &TrainOptions,
    threads: usize,
    progress: &mut (dyn FnMut(Progress<'_>) + Send),
) -> Result<Trained> {
    let cfg = &opts.config;
    let start = Instant::now();
    let train_eps = capped(ds.indices(Split::Train), cfg.max_episodes_per_split);
    let val_eps = capped(ds.indices(Split::Val), cfg.max_episodes_per_split);
    if train_eps.is_empty() || val_eps.is_empty() {
        return Err(WmError::Config(format!(
            "need training and validation episodes, found {} and {}",
            train_eps.len(),
            val_eps.len()
        )));
    }
    let stats = NormStats::from_episodes(ds, &train_eps);
    let spec = |stride| WindowSpec {
        horizon: cfg.horizon,
        stride,
        ..WindowSpec::train()
    };
    let train_w = windows(ds, &train_eps, &spec(cfg.train_stride));
    let mut val_w = windows(ds, &val_eps, &spec(cfg.val_stride));
    if let Some(c) = cfg.max_val_windows {
        val_w.truncate(c);
    }
    if train_w.is_empty() || val_w.is_empty() {
        return Err(WmError::Config("no training or validation windows".into()));
    }
    let per_epoch = {
        let full = train_w.len().div_ceil(cfg.batch);
        cfg.max_updates_per_epoch.map_or(full, |m| m.min(full))
    };
    let total_updates = opts
        .profile_updates
        .map_or(per_epoch * cfg.epochs, |p| p.min(per_epoch * cfg.epochs));
    let (wm, mut ps) = WorldModel::new(opts.seed, opts.modality.vision_only());
    apply_stats(&wm, &mut ps, &stats)?;
    let mut target = ps.clone();
    target.set_all_frozen(true);
    let opt = Adam::adamw(
        AdamConfig {
            lr: cfg.lr,
            weight_decay: cfg.weight_decay,
            ..AdamConfig::default()
        },
        &ps,
    );
    let mut learner = Learner {
        wm,
        ps,
        target,
        opt,
        aug: Rng::for_purpose(opts.seed, "world_model/shift-aug"),
        par: if threads > 1 {
            Par::rayon(threads)
        } else {
            Par::Seq
        },
        cfg,
        stats: &stats,
    };
    progress(Progress::Start {
        total_updates,
        train_windows: train_w.len(),
        val_windows: val_w.len(),
    });
    let mut curve = Vec::new();
    let mut best: Option<(f64, usize, ParamStore)> = None;
    let mut updates = 0usize;
    let mut update_time = 0.0f64;
    'epochs: for epoch in 1..=cfg.epochs {
        let order = shuffled(&train_w, opts.seed, epoch - 1);
        let mut mean = LossTerms::default();
        let mut seen = 0usize;
        for chunk in order.chunks(cfg.batch).take(per_epoch) {
            let t0 = Instant::now();
            let b = WindowBatch::build(ds, chunk, cfg.horizon, true)?;
            let terms = learner.update(&b)?;
            update_time += t0.elapsed().as_secs_f64();
            updates += 1;
            seen += chunk.len();
            mean.add_scaled(&terms, chunk.len() as f64);
            progress(Progress::Update {
                epoch,
                update: updates,
                terms: &terms,
                loss: terms.total(&cfg.weights),
            });
            if opts.profile_updates.is_some_and(|p| updates >= p) {
                break 'epochs;
            }
        }
        let mut train_mean = LossTerms::default();
        train_mean.add_scaled(&mean, 1.0 / seen.max(1) as f64);
        let val = learner.validate(ds, &val_w)?;
        let record = EpochRecord {
            epoch,
            updates,
            train: train_mean,
            val,
            val_total: val.total(&cfg.weights),
            val_selection: val.selection(&cfg.weights),
            elapsed_s: start.elapsed().as_secs_f64(),
        };
        if !record.val_selection.is_finite() {
            return Err(WmError::Config(format!(
                "validation loss is not finite at epoch {epoch}"
            )));
        }
        if best
            .as_ref()
            .is_none_or(|(v, _, _)| record.val_selection < *v)
        {
            best = Some((record.val_selection, epoch, learner.ps.clone()));
        }
        progress(Progress::Epoch(&record));
        curve.push(record);
    }
    let (best_val, best_epoch, best_ps) = match best {
        Some(b) => b,
        // Profiling run stopped before the first validation: keep the current parameters.
        None => (f64::NAN, 0, learner.ps.clone()),
    };
    let mut data_eps = train_eps.clone();
    data_eps.extend(&val_eps);
    let sidecar = WmSidecar {
        format: FORMAT.into(),
        version: FORMAT_VERSION,
        modality: opts.modality,
        seed: opts.seed,
        config: cfg.clone(),
        stats: stats.clone(),
        data: DataInfo {
            dir: ds.root.display().to_string(),
            hash: ds.hash_of(&data_eps),
            train_episodes: train_eps.len(),
            val_episodes: val_eps.len(),
            train_windows: train_w.len(),
            val_windows: val_w.len(),
        },
        params: best_ps.num_params(),
        threads,
        updates,
        best_epoch,
        best_val_selection: best_val,
        curve,
        wall_time_s: start.elapsed().as_secs_f64(),
        mean_update_s: update_time / updates.max(1) as f64,
        checkpoint: super::CHECKPOINT.into(),
    };
    Ok(Trained {
        wm: learner.wm,
        ps: best_ps,
        sidecar,
    })
}
