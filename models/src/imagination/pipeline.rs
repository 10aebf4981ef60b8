//! One actor run end to end: load the frozen world model, encode the training starts, train
//! WM-BC or WM-RL, and write the actor directory (or only time the updates).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use vtlift_learning::Par;

use super::checkpoint::{DataRef, WorldModelRef};
use super::learner::{evaluate_imagined, train_bc, train_rl, Progress};
use super::{
    encode_starts, fingerprint_params, load_actor_dir, method_dir_name, save_actor_dir,
    ActorSidecar, FrozenWorldModel, ImaginationConfig, ImaginationError, Result, Stage, Starts,
    ACTOR_FILE, FORMAT, TARGET_FILE, VALUE_FILE,
};
use crate::data::{Dataset, Split};
use crate::world_model::load_world_model;

/// What [`run_stage`] does.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The world-model directory (`model.json` + `model.safetensors`).
    pub wm_dir: PathBuf,
    /// The models directory; the run writes `out/wm-<stage>-<m>-s<seed>/`.
    pub out: PathBuf,
    /// BC or RL.
    pub stage: Stage,
    /// Seed of the actor run.
    pub seed: u64,
    /// Hyper-parameters.
    pub config: ImaginationConfig,
    /// For RL: the WM-BC directory (default `out/wm-bc-<m>-s<seed>/`).
    pub bc_dir: Option<PathBuf>,
    /// Worker threads (0: all cores). Results are bit-identical for a seed and thread count.
    pub threads: usize,
    /// Profile instead: make this many BC and then RL updates (RL from that BC actor),
    /// time them, write nothing.
    pub profile_updates: Option<usize>,
}

/// Timings of a run (s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timings {
    /// Loading the world model and encoding the starts.
    pub encode_s: f64,
    /// Mean BC update.
    pub bc_update_s: f64,
    /// Mean RL update.
    pub rl_update_s: f64,
    /// One imagined evaluation over every start.
    pub eval_s: f64,
}

impl Timings {
    /// Projected wall time of a BC + RL pair under `cfg` (both stages encode once; RL
    /// evaluates twice, BC once).
    pub fn project(&self, cfg: &ImaginationConfig) -> f64 {
        2.0 * self.encode_s
            + cfg.bc_updates as f64 * self.bc_update_s
            + cfg.rl_updates as f64 * self.rl_update_s
            + 3.0 * self.eval_s
    }
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// The actor directory written (`None` when profiling).
    pub dir: Option<PathBuf>,
    /// Its sidecar (`None` when profiling).
    pub sidecar: Option<ActorSidecar>,
    /// Encoded starts.
    pub starts: usize,
    /// Timings.
    pub timings: Timings,
}

fn data_ref(ds: &Dataset, train: &[usize], starts: &Starts) -> DataRef {
    DataRef {
        dir: if ds.root.as_os_str().is_empty() {
            "in-memory".into()
        } else {
            ds.root.display().to_string()
        },
        hash: ds.hash_of(train),
        train_episodes: train.len(),
        starts: starts.len(),
    }
}

/// Trains one stage on the training split of `ds` and writes its directory (layout in the
/// [module docs](super)); `progress` is called after every update. WM-RL loads its WM-BC
/// directory and refuses one trained on another world model or other data.
pub fn run_stage(
    ds: &Dataset,
    opts: &RunOptions,
    progress: &mut (dyn FnMut(&Progress) + Send),
) -> Result<RunSummary> {
    opts.config.validate()?;
    crate::in_pool(opts.threads, |threads| run(ds, opts, threads, progress))?
}

fn run(
    ds: &Dataset,
    opts: &RunOptions,
    threads: usize,
    progress: &mut (dyn FnMut(&Progress) + Send),
) -> Result<RunSummary> {
    let par = if threads > 1 {
        Par::rayon(threads)
    } else {
        Par::Seq
    };
    let cfg = &opts.config;
    let t0 = Instant::now();
    let loaded = load_world_model(&opts.wm_dir)?;
    let modality = loaded.sidecar.modality;
    let name = method_dir_name(opts.stage, modality, opts.seed);
    let dir = opts.out.join(&name);
    let mut train = ds.indices(Split::Train);
    if let Some(m) = cfg.max_episodes {
        train.truncate(m);
    }
    if train.is_empty() {
        return Err(ImaginationError::Config("no training episodes".into()));
    }
    let model = FrozenWorldModel::new(loaded.wm.clone(), loaded.ps.clone())?;
    let starts = encode_starts(&model, ds, &train, cfg, par)?;
    let mut timings = Timings {
        encode_s: t0.elapsed().as_secs_f64(),
        ..Timings::default()
    };
    let (low, high) = starts.action_range()?;

    if let Some(n) = opts.profile_updates {
        let mut c = cfg.clone();
        (c.bc_updates, c.rl_updates) = (n.max(1), n.max(1));
        let t = Instant::now();
        let bc = train_bc(&starts, &c, opts.seed, par, progress)?;
        timings.bc_update_s = t.elapsed().as_secs_f64() / c.bc_updates as f64;
        let t = Instant::now();
        evaluate_imagined(&model, &bc.actor, &bc.ps, &starts.latents, &c, par)?;
        timings.eval_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        train_rl(
            &model,
            &starts,
            (&bc.actor, &bc.ps),
            &c,
            opts.seed,
            par,
            progress,
        )?;
        // train_rl evaluates twice; remove that from the update time.
        let rl = t.elapsed().as_secs_f64() - 2.0 * timings.eval_s;
        timings.rl_update_s = rl.max(0.0) / c.rl_updates as f64;
        return Ok(RunSummary {
            dir: None,
            sidecar: None,
            starts: starts.len(),
            timings,
        });
    }

    // The models directory must exist for the world model's sibling name to be recorded.
    std::fs::create_dir_all(&opts.out).map_err(super::io_err(&opts.out))?;
    let mut sidecar = ActorSidecar {
        format: FORMAT.into(),
        method: name.clone(),
        stage: opts.stage,
        modality,
        seed: opts.seed,
        threads,
        config: cfg.clone(),
        world_model: WorldModelRef::describe(&opts.wm_dir, &loaded, &dir)?,
        data: data_ref(ds, &train, &starts),
        action_low: low,
        action_high: high,
        action_dims: vtlift_sim::protocol::CONTROL_DIMS,
        actor_fingerprint: String::new(),
        bc_dir: None,
        bc_fingerprint: None,
        init_fingerprint: None,
        bc_curve: Vec::new(),
        rl_curve: Vec::new(),
        eval_bc: None,
        eval_rl: None,
        param_counts: BTreeMap::new(),
        wall_s: 0.0,
        mean_update_s: 0.0,
    };
    match opts.stage {
        Stage::Bc => {
            let t = Instant::now();
            let bc = train_bc(&starts, cfg, opts.seed, par, progress)?;
            timings.bc_update_s = t.elapsed().as_secs_f64() / cfg.bc_updates.max(1) as f64;
            let t = Instant::now();
            sidecar.eval_bc = Some(evaluate_imagined(
                &model,
                &bc.actor,
                &bc.ps,
                &starts.latents,
                cfg,
                par,
            )?);
            timings.eval_s = t.elapsed().as_secs_f64();
            sidecar.actor_fingerprint = fingerprint_params(&bc.ps);
            sidecar.bc_curve = bc.curve;
            sidecar.param_counts = BTreeMap::from([("actor".into(), bc.ps.num_params())]);
            sidecar.mean_update_s = timings.bc_update_s;
            sidecar.wall_s = t0.elapsed().as_secs_f64();
            save_actor_dir(&dir, &sidecar, &[(ACTOR_FILE, &bc.ps)])?;
        }
        Stage::Rl => {
            let bc_dir = opts.bc_dir.clone().unwrap_or_else(|| {
                opts.out
                    .join(method_dir_name(Stage::Bc, modality, opts.seed))
            });
            let bc = load_actor_dir(&bc_dir)?;
            check_bc(&bc_dir, &bc.sidecar, &sidecar)?;
            let t = Instant::now();
            let rl = train_rl(
                &model,
                &starts,
                (&bc.actor, &bc.ps),
                cfg,
                opts.seed,
                par,
                progress,
            )?;
            timings.rl_update_s = t.elapsed().as_secs_f64() / cfg.rl_updates.max(1) as f64;
            if rl.init_fingerprint != bc.sidecar.actor_fingerprint {
                return Err(ImaginationError::Checkpoint {
                    path: bc_dir,
                    reason: "RL did not start from the BC actor's exact weights".into(),
                });
            }
            sidecar.actor_fingerprint = fingerprint_params(&rl.ps);
            sidecar.bc_dir = Some(
                std::fs::canonicalize(&bc_dir)
                    .unwrap_or(bc_dir.clone())
                    .display()
                    .to_string(),
            );
            sidecar.bc_fingerprint = Some(bc.sidecar.actor_fingerprint.clone());
            sidecar.init_fingerprint = Some(rl.init_fingerprint.clone());
            sidecar.bc_curve = bc.sidecar.bc_curve.clone();
            sidecar.rl_curve = rl.curve;
            sidecar.eval_bc = Some(rl.eval_before);
            sidecar.eval_rl = Some(rl.eval_after);
            sidecar.param_counts = BTreeMap::from([
                ("actor".into(), rl.ps.num_params()),
                ("value".into(), rl.value_ps.num_params()),
                ("target_value".into(), rl.target_ps.num_params()),
            ]);
            sidecar.mean_update_s = timings.rl_update_s;
            sidecar.wall_s = t0.elapsed().as_secs_f64();
            save_actor_dir(
                &dir,
                &sidecar,
                &[
                    (ACTOR_FILE, &rl.ps),
                    (VALUE_FILE, &rl.value_ps),
                    (TARGET_FILE, &rl.target_ps),
                ],
            )?;
        }
    }
    Ok(RunSummary {
        dir: Some(dir),
        sidecar: Some(sidecar),
        starts: starts.len(),
        timings,
    })
}

/// A WM-BC directory must be BC, on the same world model (fingerprint) and the same data.
fn check_bc(dir: &Path, bc: &ActorSidecar, rl: &ActorSidecar) -> Result<()> {
    let bad = |reason: String| ImaginationError::Checkpoint {
        path: dir.to_path_buf(),
        reason,
    };
    if bc.stage != Stage::Bc {
        return Err(bad(format!(
            "holds a `{}` actor, not BC",
            bc.stage.as_str()
        )));
    }
    if bc.world_model.fingerprint != rl.world_model.fingerprint {
        return Err(bad(format!(
            "BC used world model {} ({}), this run {} ({})",
            bc.world_model.path,
            bc.world_model.fingerprint,
            rl.world_model.path,
            rl.world_model.fingerprint
        )));
    }
    if bc.data.hash != rl.data.hash {
        return Err(bad(format!(
            "BC was trained on data {} ({}), this run uses {} ({})",
            bc.data.dir, bc.data.hash, rl.data.dir, rl.data.hash
        )));
    }
    if bc.action_low != rl.action_low || bc.action_high != rl.action_high {
        return Err(bad(
            "BC's training-action range differs from this data's".into()
        ));
    }
    Ok(())
}
