//! Times reactive BC and IQL updates at the study's batch (256) on real recordings and
//! extrapolates one study-preset run (2,000 BC + 10,000 IQL updates, validation every 50 BC
//! updates).
//!
//! ```text
//! cargo run --release -p vtlift-models --example reactive_speed -- DATA_DIR [BC_UPDATES] [IQL_UPDATES] [THREADS] [VAL_TRANSITIONS]
//! ```
//!
//! Prints wall and process CPU seconds per update (CPU time from /proc/self/stat, so a
//! loaded machine can be told apart from a slow update) and the machine's load average.
//! `VAL_TRANSITIONS` (default 4,368 = 48 study validation episodes × 91) sizes the
//! validation extrapolation.

use std::time::Instant;

use vtlift_learning::Par;
use vtlift_models::reactive::{
    new_actor, new_critic, new_value, BcLearner, IqlLearner, Modality, ReactiveConfig, ReactiveData,
};
use vtlift_rng::Rng;

fn cpu_s() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = s.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = after
        .split_whitespace()
        .map(|x| x.parse().unwrap_or(0.0))
        .collect();
    // Fields 14 and 15 (utime, stime) are at 11 and 12 after the command name.
    (f.get(11).unwrap_or(&0.0) + f.get(12).unwrap_or(&0.0)) / 100.0
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg").unwrap_or_default()
}

fn main() -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    // As the `vtlift` binary does, so that the times are those of `vtlift train reactive`.
    vtlift_learning::memory::retain_freed_memory();
    let args: Vec<String> = std::env::args().collect();
    let dir = args
        .get(1)
        .ok_or("usage: reactive_speed DATA_DIR [BC] [IQL] [THREADS] [VAL]")?;
    let arg = |i: usize, d: usize| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let (n_bc, n_iql, threads, n_val) = (arg(2, 20), arg(3, 20), arg(4, 2), arg(5, 4368));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    pool.install(|| -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        let par = if threads > 1 {
            Par::rayon(threads)
        } else {
            Par::Seq
        };
        let data = ReactiveData::load(dir.as_ref())?;
        let cfg = ReactiveConfig::study();
        let s = &data.stats;
        let mut rng = Rng::for_purpose(0, "speed");
        let mut idx = || -> Vec<usize> {
            (0..cfg.batch)
                .map(|_| rng.index(data.train.len()))
                .collect()
        };
        println!("load before: {}", load().trim());

        let (a, aps) = new_actor(0, Modality::Vt, s)?;
        let mut bc = BcLearner::new(a, aps, &cfg, par);
        let (mut w_batch, mut w_step, mut c_step) = (0.0, 0.0, 0.0);
        for k in 0..n_bc + 1 {
            let t = Instant::now();
            let i = idx();
            let at: Vec<_> = i
                .iter()
                .map(|&j| (data.train[j].episode, data.train[j].t))
                .collect();
            let obs = data.obs(&at)?;
            let act = ReactiveData::actions(&data.train, &i)?;
            let tb = t.elapsed().as_secs_f64();
            let (t, c) = (Instant::now(), cpu_s());
            bc.step(&obs, &act)?;
            if k > 0 {
                // the first update warms caches and is not timed
                w_batch += tb;
                w_step += t.elapsed().as_secs_f64();
                c_step += cpu_s() - c;
            }
        }
        let bc_w = w_step / n_bc as f64;
        let bc_c = c_step / n_bc as f64;
        let bc_b = w_batch / n_bc as f64;
        println!("BC  update: {bc_w:.3} s wall, {bc_c:.3} s CPU; batch assembly {bc_b:.4} s");

        // Validation: forward of the actor over chunks of 256.
        let chunk: Vec<usize> = (0..256.min(data.val.len())).collect();
        let at: Vec<_> = chunk
            .iter()
            .map(|&j| (data.val[j].episode, data.val[j].t))
            .collect();
        let obs = data.obs(&at)?;
        let act = ReactiveData::actions(&data.val, &chunk)?;
        bc.sq_error(&obs, &act)?;
        let (t, c) = (Instant::now(), cpu_s());
        let reps = 3;
        for _ in 0..reps {
            bc.sq_error(&obs, &act)?;
        }
        let per_tr_w = t.elapsed().as_secs_f64() / (reps * chunk.len()) as f64;
        let per_tr_c = (cpu_s() - c) / (reps * chunk.len()) as f64;
        println!(
            "validation forward: {:.2} ms wall, {:.2} ms CPU per transition",
            per_tr_w * 1e3,
            per_tr_c * 1e3
        );

        let actor = (bc.actor.clone(), bc.ps.clone());
        drop(bc);
        let mut iql = IqlLearner::new(
            actor,
            new_critic(0, Modality::Vt, s)?,
            new_value(0, Modality::Vt, s)?,
            &cfg,
            par,
        );
        let (mut w_batch, mut w_step, mut c_step) = (0.0, 0.0, 0.0);
        for k in 0..n_iql + 1 {
            let t = Instant::now();
            let b = data.iql_batch(&data.train, &idx())?;
            let tb = t.elapsed().as_secs_f64();
            let (t, c) = (Instant::now(), cpu_s());
            iql.step(&b)?;
            if k > 0 {
                w_batch += tb;
                w_step += t.elapsed().as_secs_f64();
                c_step += cpu_s() - c;
            }
        }
        let iql_w = w_step / n_iql as f64;
        let iql_c = c_step / n_iql as f64;
        let iql_b = w_batch / n_iql as f64;
        println!("IQL update: {iql_w:.3} s wall, {iql_c:.3} s CPU; batch assembly {iql_b:.4} s");
        println!("load after: {}", load().trim());

        let evals = cfg.bc_updates.div_ceil(cfg.bc_val_every);
        let proj = |bc: f64, iql: f64, val: f64, bb: f64, ib: f64| {
            cfg.bc_updates as f64 * (bc + bb)
                + evals as f64 * n_val as f64 * val
                + cfg.iql_updates as f64 * (iql + ib)
        };
        let wall = proj(bc_w, iql_w, per_tr_w, bc_b, iql_b);
        // With the CPU time spread over `threads` cores (what an unloaded machine gives at
        // full parallel efficiency).
        let quiet = proj(
            bc_c / threads as f64,
            iql_c / threads as f64,
            per_tr_c / threads as f64,
            bc_b,
            iql_b,
        );
        println!(
            "study preset ({} BC + {} IQL updates, {evals} validations of {n_val}): \
             {:.0} s at the measured wall rates, {:.0} s from CPU time / {threads} threads",
            cfg.bc_updates, cfg.iql_updates, wall, quiet
        );
        Ok(())
    })
}
