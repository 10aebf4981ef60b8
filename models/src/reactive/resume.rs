//! A resumable IQL phase: every few hundred updates the learner's four parameter stores, its
//! optimisers, the batch stream and the logged windows go to `OUT/.partial/iql-<m>-s<seed>/`,
//! so a stopped run continues where it stopped and ends with the same bytes as one that never
//! stopped. The checkpoint is keyed by everything the run depends on (the sidecar's data,
//! configuration, seed and thread count, the BC actor it starts from and the SIMD level of
//! the kernels); another key or a damaged checkpoint means starting over. It is removed
//! when the run finishes.
use std::path::{Path, PathBuf};

use serde_json::{json, Value};
use vtlift_learning::ParamStore;

use super::learner::IqlLearner;
use super::{ActorModel, CriticModel, ReactiveError, Result, ValueModel};

/// Where the IQL run of `method` keeps its checkpoint.
pub(super) fn dir(out: &Path, method: &str) -> PathBuf {
    out.join(".partial").join(method)
}

/// Updates between checkpoints: a quarter of the run, at most 250 (about two minutes at the
/// study's batch on two cores).
pub(super) fn every(iql_updates: usize) -> usize {
    (iql_updates / 4).clamp(1, 250)
}

/// The loop state beside the learner's.
#[derive(Debug, Default)]
pub(super) struct Loop {
    /// Updates done.
    pub step: usize,
    /// The batch stream's state.
    pub rng: [u64; 4],
    /// Per-update losses since the last logged window.
    pub window: Vec<[f64; 5]>,
    /// Logged windows.
    pub curve: Vec<Value>,
    /// The last logged window.
    pub last: Option<Value>,
    /// Wall time of the phase so far, over every run (s).
    pub elapsed_s: f64,
}

const STORES: [&str; 4] = ["actor", "critic", "target_critic", "value"];

fn stores<A, Q, V>(iql: &IqlLearner<A, Q, V>) -> [&ParamStore; 4]
where
    A: ActorModel,
    Q: CriticModel<Obs = A::Obs>,
    V: ValueModel<Obs = A::Obs>,
{
    [&iql.aps, &iql.cps, &iql.target, &iql.vps]
}

/// Writes a checkpoint of generation `state.step`: its files first, then `state.json` naming
/// them (atomic), then the older generation's files go.
pub(super) fn save<A, Q, V>(
    dir: &Path,
    key: &Value,
    iql: &IqlLearner<A, Q, V>,
    state: &Loop,
) -> Result<()>
where
    A: ActorModel,
    Q: CriticModel<Obs = A::Obs>,
    V: ValueModel<Obs = A::Obs>,
{
    std::fs::create_dir_all(dir).map_err(super::io_err(dir))?;
    let g = state.step;
    for (name, ps) in STORES.iter().zip(stores(iql)) {
        ps.save(
            dir.join(format!("{name}.{g}.safetensors")),
            &Default::default(),
        )?;
    }
    for (k, bytes) in iql.optimiser_states().iter().enumerate() {
        vtlift_files::write_atomic(dir.join(format!("adam{k}.{g}.bin")), bytes)?;
    }
    let doc = json!({
        "key": key, "step": g, "rng": state.rng, "window": state.window,
        "curve": state.curve, "last": state.last, "elapsed_s": state.elapsed_s,
    });
    vtlift_files::write_atomic(dir.join("state.json"), doc.to_string().as_bytes())?;
    let current = format!(".{g}.");
    for e in std::fs::read_dir(dir)
        .map_err(super::io_err(dir))?
        .flatten()
    {
        let name = e.file_name().to_string_lossy().into_owned();
        if name != "state.json" && !name.contains(&current) {
            let _ = std::fs::remove_file(e.path());
        }
    }
    Ok(())
}

/// The checkpoint in `dir` restored into `iql` if it is of this run (`key`): `Ok(None)`
/// when there is none, `Err(why)` when there is one that cannot be used (the learner is
/// then untouched).
pub(super) fn load<A, Q, V>(
    dir: &Path,
    key: &Value,
    iql: &mut IqlLearner<A, Q, V>,
) -> std::result::Result<Option<Loop>, String>
where
    A: ActorModel,
    Q: CriticModel<Obs = A::Obs>,
    V: ValueModel<Obs = A::Obs>,
{
    let Ok(text) = std::fs::read_to_string(dir.join("state.json")) else {
        return Ok(None);
    };
    let doc: Value = serde_json::from_str(&text).map_err(|e| format!("state.json: {e}"))?;
    if &doc["key"] != key {
        return Err("it is of another run (data, configuration, seed, threads or BC actor)".into());
    }
    fn field<T: serde::de::DeserializeOwned>(
        doc: &Value,
        k: &str,
    ) -> std::result::Result<T, String> {
        serde_json::from_value(doc[k].clone()).map_err(|e| format!("state.json `{k}`: {e}"))
    }
    let state = Loop {
        step: field(&doc, "step")?,
        rng: field(&doc, "rng")?,
        window: field(&doc, "window")?,
        curve: field(&doc, "curve")?,
        last: field(&doc, "last")?,
        elapsed_s: field(&doc, "elapsed_s")?,
    };
    let g = state.step;
    let mut loaded = stores(iql).map(ParamStore::clone);
    for (name, ps) in STORES.iter().zip(&mut loaded) {
        ps.load(dir.join(format!("{name}.{g}.safetensors")))
            .map_err(|e| e.to_string())?;
    }
    let opts = [0, 1, 2].map(|k| std::fs::read(dir.join(format!("adam{k}.{g}.bin"))));
    let opts: Vec<Vec<u8>> = opts
        .into_iter()
        .collect::<std::io::Result<_>>()
        .map_err(|e| format!("optimiser state: {e}"))?;
    let opts: [Vec<u8>; 3] = opts.try_into().expect("three optimisers");
    let backup = iql.optimiser_states();
    iql.restore(&opts, g).map_err(|e: ReactiveError| {
        let _ = iql.restore(&backup, 0);
        e.to_string()
    })?;
    let [a, c, t, v] = loaded;
    (iql.aps, iql.cps, iql.target, iql.vps) = (a, c, t, v);
    Ok(Some(state))
}

/// Removes a finished run's checkpoint.
pub(super) fn clear(dir: &Path) {
    let _ = std::fs::remove_dir_all(dir);
    if let Some(parent) = dir.parent() {
        // `.partial/` goes with its last run.
        let _ = std::fs::remove_dir(parent);
    }
}
