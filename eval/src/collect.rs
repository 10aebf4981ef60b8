//! Data collection: the study's collection episodes (script on even, FFB on odd index) recorded
//! as MCAP files, in parallel, resumable.
//!
//! Each episode is written atomically to `OUT/<episode_id>.mcap`; a rerun validates existing
//! files and skips the complete ones, so a killed run never leaves a half-written file that
//! is taken as complete. `OUT/collection.jsonl` lists every episode's record at the end.
use crate::progress::Progress;
use crate::report::write_atomic;
use crate::runner::StaleSet;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use vtlift_sim::backend::Engine;
use vtlift_sim::condition::Condition;
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, EpisodeRecord, RunOptions};
use vtlift_sim::provenance::{PolicySource, Provenance};
use vtlift_sim::{policy, record};

/// Path of one episode's recording.
pub fn recording_path(out: &Path, c: &Condition) -> PathBuf {
    out.join(format!("{}.mcap", c.episode_id))
}

/// The collecting controller of a condition (`script` unless the table says force feedback).
pub fn controller(c: &Condition) -> &'static str {
    match c.controller.as_deref() {
        Some("force_feedback") => "ffb",
        _ => "script",
    }
}

/// The collection conditions of a preset: the study's 336 (240 train, 48 val, 48
/// calibration), or the first 24/6/6 (quick) or 4/2/2 (smoke) of each split.
pub fn collection_conditions(preset: vtlift_models::Preset) -> Vec<Condition> {
    let all = vtlift_sim::condition::study_collection_conditions();
    let per = match preset {
        vtlift_models::Preset::Study => return all,
        vtlift_models::Preset::Quick => [24, 6, 6],
        vtlift_models::Preset::Smoke => [4, 2, 2],
    };
    ["train", "val", "calibration"]
        .iter()
        .zip(per)
        .flat_map(|(s, n)| all.iter().filter(move |c| c.split == *s).take(n).cloned())
        .collect()
}

/// Records every condition, reusing an existing recording only when it is complete and its
/// provenance matches this run; a complete recording of another provenance is an error
/// before anything runs unless `replace`. Returns the records in condition order, re-derived
/// from the recordings for reused episodes.
pub fn collect(
    conditions: &[Condition],
    out: &Path,
    backend: impl Into<Engine>,
    threads: usize,
    progress: &Progress,
    replace: bool,
    shard: Option<crate::runner::Shard>,
) -> Result<Vec<EpisodeRecord>, crate::Error> {
    use crate::Error;
    vtlift_files::check_output_dir(out)?;
    let backend: Engine = backend.into();
    let physics = vtlift_sim::Sim::new(backend.clone())?.physics_sha256();
    // A recording is reused only when it is complete and was produced by what this run would
    // run now (same controller, condition, backend, physics and behaviour version).
    let mut stale = StaleSet::default();
    let mine: Vec<usize> = (0..conditions.len())
        .filter(|&i| crate::runner::owns(shard, i))
        .collect();
    let todo: Vec<usize> = mine
        .iter()
        .copied()
        .filter(|&i| {
            let c = &conditions[i];
            let p = recording_path(out, c);
            if !p.exists() {
                return true;
            }
            let want = Provenance::new(
                PolicySource::fixed(controller(c)),
                c,
                backend.name(),
                &physics,
            );
            let why = match record::validate(&p) {
                // Not a result anyone can use: re-record it without asking.
                Err(_) => return true,
                Ok(s) if s.episode_id() != c.episode_id => "another episode id",
                Ok(s) => match want.mismatch_stored(s.provenance.as_ref()) {
                    None => return false,
                    Some(why) => why,
                },
            };
            stale.add(&p, why);
            true
        })
        .collect();
    if let (false, Some(e)) = (replace, stale.error(out)) {
        return Err(e.into());
    }
    let reused = mine.len() - todo.len();
    progress.line(&format!(
        "collect: {reused} recordings reused, {} to record",
        todo.len()
    ));
    for (why, n) in stale.reasons() {
        progress.line(&format!("  {n} re-recorded: {why}"));
    }
    progress.start("collecting", "episodes", todo.len());
    let pool = vtlift_models::pool(threads)?;
    let results: Vec<Result<(), Error>> = pool.install(|| {
        todo.par_iter()
            .map_init(
                || LiftEnv::new(backend.clone(), true).map_err(|e| e.to_string()),
                |env, &i| {
                    let c = &conditions[i];
                    let failed = |reason: String| Error::Episode {
                        episode: c.episode_id.clone(),
                        reason,
                    };
                    let env = env.as_mut().map_err(|e| failed(e.clone()))?;
                    let mut p = policy::fixed(controller(c)).expect("fixed controller");
                    let ep = run_episode(
                        env,
                        p.as_mut(),
                        c,
                        RunOptions {
                            trajectory: true,
                            ..Default::default()
                        },
                    )
                    .map_err(|e| failed(e.to_string()))?;
                    let path = recording_path(out, c);
                    record::write_mcap(
                        ep.trajectory.as_ref().expect("trajectory requested"),
                        &path,
                    )?;
                    progress.inc();
                    Ok(())
                },
            )
            .collect()
    });
    progress.finish();
    for r in results {
        r?;
    }
    // The record list, from the recordings (cheap relative to simulation).
    let mut records = Vec::with_capacity(mine.len());
    for &i in &mine {
        let t = record::read_mcap(&recording_path(out, &conditions[i]))?;
        records.push(record_of(&t));
    }
    if shard.is_some() {
        // The unsharded run lists every episode.
        return Ok(records);
    }
    let mut jsonl = String::new();
    for r in &records {
        jsonl.push_str(&serde_json::to_string(r).expect("a record serialises"));
        jsonl.push('\n');
    }
    write_atomic(out.join("collection.jsonl"), jsonl.as_bytes())?;
    Ok(records)
}

/// The per-episode record of a recorded trajectory.
pub fn record_of(t: &vtlift_sim::episode::Trajectory) -> EpisodeRecord {
    let c = &t.condition;
    EpisodeRecord {
        method: t.method.clone(),
        group: t.method.clone(),
        domain: c.domain,
        index: c.index,
        seed: c.seed,
        episode_id: c.episode_id.clone(),
        geometry: c.geometry.clone(),
        backend: t.backend.clone(),
        outcome: vtlift_sim::protocol::outcome::Outcome::of(&t.observations, c.force_budget),
        guard_interventions: 0,
        model_fallbacks: 0,
        params: c.clone(),
        trajectory_hash: vtlift_sim::episode::hash_trajectory(&t.observations, &t.actions),
        provenance: t.provenance.clone(),
    }
}
