//! The protocol runner: methods × conditions, in parallel over cores, resumable.
//!
//! Every finished episode is written atomically to `OUT/records/<method>/<episode_id>.json`;
//! a rerun skips episodes whose record already exists, so a killed run loses at most the
//! episodes in flight and corrupts nothing. When all are done, `OUT/episodes.jsonl` is
//! (re)written atomically with one row per method × condition in protocol order.
use crate::methods::Method;
use crate::report::write_atomic;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use vtlift_sim::backend::BackendKind;
use vtlift_sim::condition::Condition;
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, EpisodeRecord, RunOptions, TactileFilter};

/// Errors of a protocol run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// An episode failed (simulation blow-up, invalid policy reply, …).
    #[error("episode {episode_id} of method `{method}` failed: {source}")]
    Episode {
        /// Method.
        method: String,
        /// Condition.
        episode_id: String,
        /// Cause.
        source: vtlift_sim::SimError,
    },
    /// The simulator could not be built.
    #[error("could not build the simulator: {0}")]
    Sim(String),
    /// A method's policy could not be built (e.g. its checkpoint failed to load).
    #[error("could not build the policy of `{method}`: {message}")]
    Policy {
        /// Method.
        method: String,
        /// Cause.
        message: String,
    },
    /// A file could not be written or read.
    #[error("{path}: {message}")]
    Io {
        /// File.
        path: PathBuf,
        /// Problem.
        message: String,
    },
    /// The output directory holds records of another configuration.
    #[error("{path} holds a record from backend `{found}`, but this run uses `{expected}`; use another --out")]
    Mixed {
        /// Offending record.
        path: PathBuf,
        /// Its backend.
        found: String,
        /// This run's backend.
        expected: String,
    },
}

/// How to run.
#[derive(Clone, Debug)]
pub struct RunConfig {
    /// Physics engine.
    pub backend: BackendKind,
    /// Output directory.
    pub out_dir: PathBuf,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Show a progress bar.
    pub progress: bool,
}

/// Path of one episode's record file.
pub fn record_path(out: &Path, method: &str, episode_id: &str) -> PathBuf {
    out.join("records")
        .join(method)
        .join(format!("{episode_id}.json"))
}

/// A record the resumable runner stores, one JSON file per execution.
pub trait StoredRecord: serde::Serialize + serde::de::DeserializeOwned + Send {
    /// The episode record inside it.
    fn episode(&self) -> &EpisodeRecord;
}

impl StoredRecord for EpisodeRecord {
    fn episode(&self) -> &EpisodeRecord {
        self
    }
}

fn load_record<R: StoredRecord>(path: &Path) -> Option<R> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

fn io_error(path: &Path, e: impl std::fmt::Display) -> RunError {
    RunError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// The resumable parallel loop behind [`run_protocol`] and the stress runner. For every
/// method × condition it reuses the record at [`record_path`] if it is this condition's and
/// method's (a record from another backend is an error, `check` may refuse others), runs
/// `exec(env, method, condition index)` for the rest in parallel, writes each new record
/// atomically as it finishes and, when all are done, `episodes.jsonl` in protocol order
/// (methods outer, conditions inner). `label` names the run on the progress bar.
pub fn run_resumable<R, E>(
    methods: &[Method],
    conditions: &[Condition],
    cfg: &RunConfig,
    label: &str,
    check: impl Fn(&Path, &R) -> Result<(), E>,
    exec: impl Fn(&mut LiftEnv, &Method, usize) -> Result<R, E> + Sync,
) -> Result<Vec<R>, E>
where
    R: StoredRecord,
    E: From<RunError> + Send,
{
    let mut jobs = Vec::new();
    let mut done: Vec<Option<R>> = Vec::new();
    for (mi, m) in methods.iter().enumerate() {
        for (ci, c) in conditions.iter().enumerate() {
            let path = record_path(&cfg.out_dir, &m.name, &c.episode_id);
            let existing = load_record::<R>(&path).filter(|r| {
                let e = r.episode();
                e.seed == c.seed && e.method == m.name
            });
            if let Some(r) = &existing {
                let found = &r.episode().backend;
                if found != cfg.backend.name() {
                    return Err(RunError::Mixed {
                        path,
                        found: found.clone(),
                        expected: cfg.backend.name().into(),
                    }
                    .into());
                }
                check(&path, r)?;
            } else {
                jobs.push((mi, ci));
            }
            done.push(existing);
        }
    }
    let bar = if cfg.progress {
        ProgressBar::new(jobs.len() as u64)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:30}] {pos}/{len} episodes, {elapsed} elapsed, ETA {eta}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_prefix(format!(
        "{} on {}",
        if jobs.is_empty() {
            "nothing to run"
        } else {
            label
        },
        cfg.backend.name()
    ));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(cfg.threads)
        .build()
        .map_err(|e| io_error(&cfg.out_dir, format!("thread pool: {e}")))?;
    let results: Vec<Result<(usize, R), E>> = pool.install(|| {
        jobs.par_iter()
            .map_init(
                || LiftEnv::new(cfg.backend, false).map_err(|e| e.to_string()),
                |env, &(mi, ci)| {
                    let env = env.as_mut().map_err(|e| RunError::Sim(e.clone()))?;
                    let (m, c) = (&methods[mi], &conditions[ci]);
                    let rec = exec(env, m, ci)?;
                    let path = record_path(&cfg.out_dir, &m.name, &c.episode_id);
                    let text = serde_json::to_string_pretty(&rec).expect("records serialise");
                    write_atomic(&path, text.as_bytes()).map_err(|e| io_error(&path, e))?;
                    bar.inc(1);
                    Ok((mi * conditions.len() + ci, rec))
                },
            )
            .collect()
    });
    bar.finish();
    for r in results {
        let (slot, rec) = r?;
        done[slot] = Some(rec);
    }
    let records: Vec<R> = done
        .into_iter()
        .map(|r| r.expect("every slot filled"))
        .collect();
    let mut jsonl = String::new();
    for r in &records {
        jsonl.push_str(&serde_json::to_string(r).expect("records serialise"));
        jsonl.push('\n');
    }
    let path = cfg.out_dir.join("episodes.jsonl");
    write_atomic(&path, jsonl.as_bytes()).map_err(|e| io_error(&path, e))?;
    Ok(records)
}

/// Runs every method on every condition (skipping finished episodes) and writes
/// `episodes.jsonl`. Returns the records in protocol order (methods outer, conditions inner).
pub fn run_protocol(
    methods: &[Method],
    conditions: &[Condition],
    cfg: &RunConfig,
) -> Result<Vec<EpisodeRecord>, RunError> {
    run_resumable(
        methods,
        conditions,
        cfg,
        "running",
        |_, _| Ok(()),
        |env, m, ci| run_method(env, m, &conditions[ci], None),
    )
}

/// One execution of method `m` on condition `c`: builds its policy and runs the episode,
/// with `tactile_filter` (if any) between the physics and everything that reads touch.
pub fn run_method(
    env: &mut LiftEnv,
    m: &Method,
    c: &Condition,
    tactile_filter: Option<&mut dyn TactileFilter>,
) -> Result<EpisodeRecord, RunError> {
    let mut policy = m.policy().map_err(|message| RunError::Policy {
        method: m.name.clone(),
        message,
    })?;
    let ep = run_episode(
        env,
        policy.as_mut(),
        c,
        RunOptions {
            group: Some(m.group.clone()),
            tactile_filter,
            ..Default::default()
        },
    )
    .map_err(|source| RunError::Episode {
        method: m.name.clone(),
        episode_id: c.episode_id.clone(),
        source,
    })?;
    Ok(ep.record)
}

/// Reads an `episodes.jsonl` file, naming the line of any malformed row.
pub fn read_episodes(path: &Path) -> Result<Vec<EpisodeRecord>, RunError> {
    let text = std::fs::read_to_string(path).map_err(|e| RunError::Io {
        path: path.into(),
        message: e.to_string(),
    })?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|e| RunError::Io {
                path: path.into(),
                message: format!("line {}: {e}", i + 1),
            })
        })
        .collect()
}
