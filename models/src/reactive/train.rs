//! One reactive run: BC (minimum validation MSE kept), then IQL from that actor (final update
//! kept), written as two method directories with JSON sidecars.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::{json, Value};
use vtlift_learning::{Par, ParamStore};
use vtlift_rng::Rng;

use super::models::{new_actor, new_critic, new_value};
use super::{
    io_err, BcLearner, IqlLearner, Modality, ReactiveConfig, ReactiveData, ReactiveError, Result,
    Transition,
};

/// File name of a method directory's sidecar (written last).
pub const SIDECAR: &str = "reactive.json";
/// Sidecar format tag.
pub(crate) const FORMAT: &str = "vtlift-reactive/1";
/// Validation batches are evaluated in chunks of this many transitions.
const EVAL_CHUNK: usize = 256;

/// What [`train_reactive`] reports to its caller after every update.
#[derive(Clone, Debug)]
pub struct Progress {
    /// `"bc"` or `"iql"`.
    pub phase: &'static str,
    /// Updates done in this phase.
    pub step: usize,
    /// Updates of this phase.
    pub total: usize,
    /// A log line when one was produced at this update (validation, IQL window means).
    pub log: Option<String>,
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// The BC method directory.
    pub bc_dir: PathBuf,
    /// The IQL method directory.
    pub iql_dir: PathBuf,
    /// BC update with the minimum validation MSE.
    pub bc_best_step: usize,
    /// That MSE (normalised actions).
    pub bc_best_val_mse: f64,
    /// The last IQL log window (`value_loss`, `critic_loss`, `actor_loss`, `mean_advantage`,
    /// `mean_weight`), if any update ran.
    pub iql_last: Option<Value>,
    /// Wall time of BC and IQL (s).
    pub wall_s: (f64, f64),
}

/// Directory name of a method: `<algo>-<modality>-s<seed>`.
pub fn method_dir_name(algo: &str, modality: Modality, seed: u64) -> String {
    format!("{algo}-{modality}-s{seed}")
}

fn sample(rng: &mut Rng, n: usize, batch: usize) -> Vec<usize> {
    (0..batch).map(|_| rng.index(n)).collect()
}

/// Creates `dir` and removes a stale sidecar, so the directory reads as incomplete until
/// [`finish_dir`].
fn start_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let side = dir.join(SIDECAR);
    match std::fs::remove_file(&side) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io_err(&side)(e)),
        _ => Ok(()),
    }
}

fn save(ps: &ParamStore, dir: &Path, file: &str, method: &str, role: &str) -> Result<()> {
    // One metadata key holding a JSON object (`ParamStore::save` writes metadata sorted,
    // so the bytes are deterministic whatever the number of keys).
    let meta = BTreeMap::from([(
        "vtlift".to_string(),
        json!({"format": FORMAT, "method": method, "role": role}).to_string(),
    )]);
    ps.save(dir.join(file), &meta)?;
    Ok(())
}

fn finish_dir(dir: &Path, sidecar: &Value) -> Result<()> {
    Ok(crate::sidecar::write_sidecar(&dir.join(SIDECAR), sidecar)?)
}

fn val_mse(bc: &BcLearner<crate::nets::ReactiveActor>, data: &ReactiveData) -> Result<f64> {
    let (mut sum, mut n) = (0.0, 0);
    let all: Vec<usize> = (0..data.val.len()).collect();
    for chunk in all.chunks(EVAL_CHUNK) {
        let at: Vec<(usize, usize)> = chunk
            .iter()
            .map(|&i| (data.val[i].episode, data.val[i].t))
            .collect();
        let obs = data.obs(&at)?;
        let (s, k) = bc.sq_error(&obs, &ReactiveData::actions(&data.val, chunk)?)?;
        sum += s;
        n += k;
    }
    Ok(sum / n.max(1) as f64)
}

fn window_means(rows: &[[f64; 5]]) -> Value {
    let k = rows.len().max(1) as f64;
    let m = |j: usize| rows.iter().map(|r| r[j]).sum::<f64>() / k;
    json!({
        "value_loss": m(0), "critic_loss": m(1), "actor_loss": m(2),
        "mean_advantage": m(3), "mean_weight": m(4),
    })
}

/// The BC of `bc_dir` if it is a finished BC of the run described by `common` (same data,
/// configuration, seed, threads): its actor, parameters and log.
fn finished_bc(
    bc_dir: &Path,
    bc_name: &str,
    common: &Value,
    seed: u64,
    modality: Modality,
    stats: &super::Stats,
) -> Option<(crate::nets::ReactiveActor, ParamStore, Value)> {
    let mut side = crate::sidecar::read_sidecar(&bc_dir.join(SIDECAR)).ok()?;
    let obj = side.as_object_mut()?;
    let bc_json = obj.remove("bc")?;
    let (method, algo) = (obj.remove("method")?, obj.remove("algo")?);
    obj.remove("wall_s");
    if method != json!(bc_name) || algo != json!("bc") || side != *common {
        return None;
    }
    let (actor, mut ps) = new_actor(seed, modality, stats).ok()?;
    ps.load(bc_dir.join("actor.safetensors")).ok()?;
    Some((actor, ps, bc_json))
}

/// Trains BC then IQL for `modality` and `seed` on `data` with `threads` worker threads
/// (0: all cores) and writes `out/bc-<m>-s<seed>/` and `out/iql-<m>-s<seed>/` (layout in the
/// [module docs](super)). Parameters are bit-identical for the same data, configuration,
/// seed and thread count. `progress` is called after every update.
pub fn train_reactive(
    data: &ReactiveData,
    modality: Modality,
    seed: u64,
    cfg: &ReactiveConfig,
    out: &Path,
    threads: usize,
    progress: &mut (dyn FnMut(&Progress) + Send),
) -> Result<RunSummary> {
    cfg.validate()?;
    crate::in_pool(threads, |threads| {
        run(data, modality, seed, cfg, out, threads, progress)
    })?
}

fn run(
    data: &ReactiveData,
    modality: Modality,
    seed: u64,
    cfg: &ReactiveConfig,
    out: &Path,
    threads: usize,
    progress: &mut (dyn FnMut(&Progress) + Send),
) -> Result<RunSummary> {
    let par = if threads > 1 {
        Par::rayon(threads)
    } else {
        Par::Seq
    };
    let t0 = Instant::now();
    let stats = &data.stats;
    let (train_eps, val_eps) = data.episode_counts();
    let common = json!({
        "format": FORMAT,
        "modality": modality,
        "seed": seed,
        "threads": threads,
        "config": cfg,
        "normalisation": {
            "tactile_mean": stats.tactile_mean, "tactile_std": stats.tactile_std,
            "proprio_mean": stats.proprio_mean, "proprio_std": stats.proprio_std,
        },
        "action_range": {"low": stats.action_low, "high": stats.action_high, "dims": [2, 6]},
        "data": {
            "source": data.source, "hash": data.data_hash,
            "train_episodes": train_eps, "val_episodes": val_eps,
            "train_transitions": data.train.len(), "val_transitions": data.val.len(),
        },
        "reward": "Eq. (5) on recorded obs[t+1].height and substep_normal_peak; \
                   mean(u^2) = (a2^2 + a6^2)/2",
        "terminal": "bootstrap 0 at t = 134 (end of the intervention window), 1 elsewhere",
    });

    // ---- BC ----
    // A finished BC of this same run (a run stopped in IQL) is what this run would train.
    let train: &[Transition] = &data.train;
    let bc_name = method_dir_name("bc", modality, seed);
    let bc_dir = out.join(&bc_name);
    let (bc_actor, best_ps, bc_json) = match finished_bc(
        &bc_dir, &bc_name, &common, seed, modality, stats,
    ) {
        Some(done) => {
            progress(&Progress {
                phase: "bc",
                step: cfg.bc_updates,
                total: cfg.bc_updates,
                log: Some(format!(
                    "bc: reused {}, a finished BC of this run",
                    bc_dir.display()
                )),
            });
            done
        }
        None => {
            let (actor, aps) = new_actor(seed, modality, stats)?;
            let mut bc = BcLearner::new(actor, aps, cfg, par);
            let mut rng = Rng::for_purpose(seed, "reactive/bc-batches");
            let (mut best, mut best_step, mut best_ps) = (f64::INFINITY, 0, bc.ps.clone());
            let mut curve = Vec::new();
            let mut nll_sum = 0.0f64;
            let mut nll_n = 0usize;
            for step in 1..=cfg.bc_updates {
                let idx = sample(&mut rng, train.len(), cfg.batch);
                let at: Vec<(usize, usize)> = idx
                    .iter()
                    .map(|&i| (train[i].episode, train[i].t))
                    .collect();
                let obs = data.obs(&at)?;
                nll_sum += bc.step(&obs, &ReactiveData::actions(train, &idx)?)? as f64;
                nll_n += 1;
                let mut log = None;
                if step % cfg.bc_val_every == 0 || step == cfg.bc_updates {
                    let mse = val_mse(&bc, data)?;
                    let nll = nll_sum / nll_n as f64;
                    (nll_sum, nll_n) = (0.0, 0);
                    curve.push(json!({"step": step, "train_nll": nll, "val_mse": mse}));
                    if mse < best {
                        (best, best_step, best_ps) = (mse, step, bc.ps.clone());
                    }
                    log = Some(format!(
                    "bc {step}: train nll {nll:.4}, val mse {mse:.5} (best {best:.5} at {best_step})"
                ));
                }
                progress(&Progress {
                    phase: "bc",
                    step,
                    total: cfg.bc_updates,
                    log,
                });
            }
            let bc_wall = t0.elapsed().as_secs_f64();
            let bc_json = json!({
                "updates": cfg.bc_updates, "best_step": best_step, "best_val_mse": best,
                "curve": curve, "wall_s": bc_wall,
            });
            start_dir(&bc_dir)?;
            save(&best_ps, &bc_dir, "actor.safetensors", &bc_name, "actor")?;
            let mut side = common.clone();
            side["method"] = json!(bc_name);
            side["algo"] = json!("bc");
            side["bc"] = bc_json.clone();
            side["wall_s"] = json!(bc_wall);
            finish_dir(&bc_dir, &side)?;
            (bc.actor.clone(), best_ps, bc_json)
        }
    };
    let num = |k: &str| bc_json[k].as_f64().unwrap_or(f64::NAN);
    let (best_step, best, bc_wall) = (
        num("best_step") as usize,
        num("best_val_mse"),
        num("wall_s"),
    );

    // ---- IQL ----
    let t1 = Instant::now();
    let iql_name = method_dir_name("iql", modality, seed);
    // A checkpoint is of this run only: same data, configuration, seed, threads, BC actor,
    // and kernel level (levels sum in different orders: a run resumed at another level would
    // match neither level's uninterrupted run).
    let ck_dir = super::resume::dir(out, &iql_name);
    let ck_key = json!({
        "run": common,
        "simd": vtlift_learning::kernels::simd::level().name(),
        "bc_actor_sha256": vtlift_files::sha256_hex(&best_ps.to_safetensors(&BTreeMap::new())),
    });
    let ck_every = super::resume::every(cfg.iql_updates);
    let actor = (bc_actor, best_ps);
    let mut iql = IqlLearner::new(
        actor,
        new_critic(seed, modality, stats)?,
        new_value(seed, modality, stats)?,
        cfg,
        par,
    );
    let mut rng = Rng::for_purpose(seed, "reactive/iql-batches");
    let mut state = super::resume::Loop::default();
    match super::resume::load(&ck_dir, &ck_key, &mut iql) {
        Ok(None) => {}
        Ok(Some(st)) => match Rng::from_state(st.rng) {
            Some(r) if st.step < cfg.iql_updates => {
                rng = r;
                state = st;
                progress(&Progress {
                    phase: "iql",
                    step: state.step,
                    total: cfg.iql_updates,
                    log: Some(format!(
                        "iql: resumed at update {} from {}",
                        state.step,
                        ck_dir.display()
                    )),
                });
            }
            _ => {
                return Err(ReactiveError::Checkpoint {
                    path: ck_dir.clone(),
                    reason: "a checkpoint past the run's end or with a dead batch stream".into(),
                })
            }
        },
        Err(why) => progress(&Progress {
            phase: "iql",
            step: 0,
            total: cfg.iql_updates,
            log: Some(format!(
                "iql: checkpoint in {} not used: {why}; starting over",
                ck_dir.display()
            )),
        }),
    }
    let (mut curve, mut window, mut last) = (
        std::mem::take(&mut state.curve),
        std::mem::take(&mut state.window),
        state.last.take(),
    );
    for step in state.step + 1..=cfg.iql_updates {
        let idx = sample(&mut rng, train.len(), cfg.batch);
        let o = iql.step(&data.iql_batch(train, &idx)?)?;
        let mean_w = o.weights.iter().map(|&w| w as f64).sum::<f64>() / o.weights.len() as f64;
        window.push([
            o.value_loss as f64,
            o.critic_loss as f64,
            o.actor_loss as f64,
            o.mean_advantage as f64,
            mean_w,
        ]);
        let mut log = None;
        if step % cfg.iql_log_every == 0 || step == cfg.iql_updates {
            let mut m = window_means(&window);
            window.clear();
            m["step"] = json!(step);
            let f = |k: &str| m[k].as_f64().unwrap_or(f64::NAN);
            log = Some(format!(
                "iql {step}: value {:.5}, critic {:.5}, actor {:.4}, mean adv {:+.4}, mean w {:.3}",
                f("value_loss"),
                f("critic_loss"),
                f("actor_loss"),
                f("mean_advantage"),
                f("mean_weight"),
            ));
            curve.push(m.clone());
            last = Some(m);
        }
        if step % ck_every == 0 && step < cfg.iql_updates {
            let now = super::resume::Loop {
                step,
                rng: rng.state(),
                window: window.clone(),
                curve: curve.clone(),
                last: last.clone(),
                elapsed_s: state.elapsed_s + t1.elapsed().as_secs_f64(),
            };
            super::resume::save(&ck_dir, &ck_key, &iql, &now)?;
        }
        progress(&Progress {
            phase: "iql",
            step,
            total: cfg.iql_updates,
            log,
        });
    }
    let iql_wall = state.elapsed_s + t1.elapsed().as_secs_f64();
    let iql_dir = out.join(&iql_name);
    start_dir(&iql_dir)?;
    save(&iql.aps, &iql_dir, "actor.safetensors", &iql_name, "actor")?;
    save(
        &iql.cps,
        &iql_dir,
        "critic.safetensors",
        &iql_name,
        "critic",
    )?;
    save(
        &iql.target,
        &iql_dir,
        "target_critic.safetensors",
        &iql_name,
        "target_critic",
    )?;
    save(&iql.vps, &iql_dir, "value.safetensors", &iql_name, "value")?;
    let mut side = common;
    side["method"] = json!(iql_name);
    side["algo"] = json!("iql");
    side["bc"] = bc_json;
    side["iql"] = json!({"updates": cfg.iql_updates, "curve": curve, "wall_s": iql_wall});
    side["param_counts"] = json!({
        "actor": iql.aps.num_params(), "twin_q": iql.cps.num_params(),
        "value": iql.vps.num_params(), "target_critic": iql.target.num_params(),
        "trainable": iql.aps.num_params() + iql.cps.num_params() + iql.vps.num_params(),
    });
    side["wall_s"] = json!(t0.elapsed().as_secs_f64() + state.elapsed_s);
    finish_dir(&iql_dir, &side)?;
    super::resume::clear(&ck_dir);
    Ok(RunSummary {
        bc_dir,
        iql_dir,
        bc_best_step: best_step,
        bc_best_val_mse: best,
        iql_last: last,
        wall_s: (bc_wall, iql_wall),
    })
}
