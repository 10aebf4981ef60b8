//! The protocol runner: methods × conditions, in parallel over cores, resumable.
//!
//! Every finished episode is written atomically to `OUT/records/<method>/<episode_id>.json`
//! with its provenance; a rerun reuses a record only when its provenance matches this run's
//! (behaviour version, checkpoints, condition, backend, physics, seed), so a killed run loses
//! at most the episodes in flight, corrupts nothing, and never reports another model's or
//! another physics' results. When all are done, `OUT/episodes.jsonl` is
//! (re)written atomically with one row per method × condition in protocol order.
use crate::methods::Method;
use crate::progress::Progress;
use crate::report::write_atomic;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use vtlift_sim::backend::Engine;
use vtlift_sim::condition::Condition;
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, EpisodeRecord, RunOptions, TactileFilter};
use vtlift_sim::provenance::Provenance;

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
    #[error("could not build the policy: {0}")]
    Policy(#[from] crate::methods::MethodError),
    /// A file could not be written or read.
    #[error("{path}: {message}")]
    Io {
        /// File.
        path: PathBuf,
        /// Problem.
        message: String,
    },
    /// The output directory holds records this run would not reproduce.
    #[error("{}", stale_message(.dir, *.total, .reasons, .example))]
    Stale {
        /// Output directory.
        dir: PathBuf,
        /// Stale records.
        total: usize,
        /// (why, how many), most common first.
        reasons: Vec<(String, usize)>,
        /// One of them.
        example: PathBuf,
    },
}

fn stale_message(dir: &Path, total: usize, reasons: &[(String, usize)], example: &Path) -> String {
    let why: Vec<String> = reasons.iter().map(|(w, n)| format!("{n}: {w}")).collect();
    format!(
        "{} holds {total} record(s) that this run would not reproduce ({}), e.g. {}; \
         nothing was run. Pass --replace to recompute and overwrite them, or use another --out",
        dir.display(),
        why.join("; "),
        example.display()
    )
}

/// The stored results a run would not reproduce: how many per reason, and one of them.
#[derive(Debug, Default)]
pub(crate) struct StaleSet {
    reasons: BTreeMap<String, usize>,
    example: Option<PathBuf>,
}

impl StaleSet {
    pub(crate) fn add(&mut self, path: &Path, why: &str) {
        *self.reasons.entry(why.to_string()).or_default() += 1;
        self.example.get_or_insert_with(|| path.to_path_buf());
    }

    pub(crate) fn total(&self) -> usize {
        self.reasons.values().sum()
    }

    pub(crate) fn reasons(&self) -> &BTreeMap<String, usize> {
        &self.reasons
    }

    /// The [`RunError::Stale`] of this set in `dir` (reasons most common first); `None` when
    /// nothing is stale.
    pub(crate) fn error(&self, dir: &Path) -> Option<RunError> {
        let example = self.example.clone()?;
        let mut reasons: Vec<(String, usize)> =
            self.reasons.iter().map(|(w, n)| (w.clone(), *n)).collect();
        reasons.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
        Some(RunError::Stale {
            dir: dir.to_path_buf(),
            total: self.total(),
            reasons,
            example,
        })
    }
}

/// Why a shard is not one.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ShardError {
    /// Not of the form `I/N`.
    #[error("`{0}`: expected I/N, e.g. 0/4")]
    Format(String),
    /// `I` or `N` is not a whole number.
    #[error("`{text}`: `{part}` is not a whole number")]
    Number {
        /// The whole text.
        text: String,
        /// The part that is not a number.
        part: String,
    },
    /// Not `0 <= I < N <= MAX_COUNT`.
    #[error("shard {index}/{count}: need 0 <= I < N <= {max}", max = Shard::MAX_COUNT)]
    Range {
        /// I.
        index: usize,
        /// N.
        count: usize,
    },
}

/// One of `count` disjoint parts of a stage's units (`--shard I/N`): unit `k` (in the stage's
/// fixed unit order) belongs to shard `k mod count`. Shards of one stage can run at once into
/// the same output folder: each writes its own units' files only, and an unsharded run of the
/// stage afterwards finds every unit done and writes the merged files.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl Shard {
    /// Most shards a stage may be cut into.
    pub const MAX_COUNT: usize = 100_000;

    /// A checked shard.
    pub fn new(index: usize, count: usize) -> Result<Shard, ShardError> {
        if count == 0 || count > Self::MAX_COUNT || index >= count {
            return Err(ShardError::Range { index, count });
        }
        Ok(Shard { index, count })
    }

    /// Parses `I/N`.
    pub fn parse(s: &str) -> Result<Shard, ShardError> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| ShardError::Format(s.to_string()))?;
        let num = |x: &str| {
            x.trim().parse::<usize>().map_err(|_| ShardError::Number {
                text: s.to_string(),
                part: x.to_string(),
            })
        };
        Shard::new(num(i)?, num(n)?)
    }

    /// Whether unit `k` is this shard's.
    pub fn owns(self, k: usize) -> bool {
        k % self.count == self.index
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Whether unit `k` is to be run under an optional shard (no shard: every unit).
pub fn owns(shard: Option<Shard>, k: usize) -> bool {
    shard.is_none_or(|s| s.owns(k))
}

/// How to run.
#[derive(Clone, Debug)]
pub struct RunConfig {
    /// Physics engine and its settings.
    pub backend: Engine,
    /// Output directory.
    pub out_dir: PathBuf,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Where the reuse summary and the count of executions go.
    pub progress: Progress,
    /// Recompute and overwrite stored records whose provenance differs from this run's
    /// (otherwise they are an error before anything runs).
    pub replace: bool,
    /// Further inputs every record of this run depends on ([`Provenance::extra`]).
    pub extra: BTreeMap<String, String>,
    /// Run only this shard's executions (slot `method × conditions + condition`), write
    /// their records and not `episodes.jsonl`; returns only their records.
    pub shard: Option<Shard>,
}

impl RunConfig {
    /// `backend` into `out_dir`, on all cores, quietly, refusing stale records.
    pub fn new(backend: impl Into<Engine>, out_dir: impl Into<PathBuf>) -> Self {
        RunConfig {
            backend: backend.into(),
            out_dir: out_dir.into(),
            threads: 0,
            progress: Progress::none(),
            replace: false,
            extra: BTreeMap::new(),
            shard: None,
        }
    }
}

/// How a run used what its output directory already held.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Reuse {
    /// Records reused (provenance matched).
    pub reused: usize,
    /// Records computed for the first time.
    pub new: usize,
    /// Records recomputed, by reason.
    pub replaced: BTreeMap<String, usize>,
}

impl std::fmt::Display for Reuse {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let replaced: usize = self.replaced.values().sum();
        write!(
            f,
            "{} reused, {} new, {replaced} recomputed",
            self.reused, self.new
        )?;
        for (why, n) in &self.replaced {
            write!(f, "\n  {n} recomputed: {why}")?;
        }
        Ok(())
    }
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

fn io_error(path: &Path, e: impl std::fmt::Display) -> RunError {
    RunError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// The stored record at `path` if it is the one this run would produce, else why not (the
/// file must exist).
fn stored<R: StoredRecord>(path: &Path, want: &Provenance, method: &str) -> Result<R, String> {
    let text = std::fs::read_to_string(path).map_err(|_| "unreadable".to_string())?;
    let r: R = serde_json::from_str(&text).map_err(|_| "not a record of this version")?;
    let e = r.episode();
    if e.method != method {
        return Err("another method".into());
    }
    match want.mismatch_stored(e.provenance.as_ref()) {
        None => Ok(r),
        Some(why) => Err(why.into()),
    }
}

/// The provenance every record of `m` on `c` has in this run.
pub fn expected_provenance(
    m: &Method,
    c: &Condition,
    cfg: &RunConfig,
    physics: &str,
) -> Provenance {
    let mut p = Provenance::new(m.source.clone(), c, cfg.backend.name(), physics);
    p.extra = cfg.extra.clone();
    p
}

/// The resumable parallel loop behind [`run_protocol`] and the stress runner. For every
/// method × condition it reuses the record at [`record_path`] only when its provenance
/// ([`Provenance::key`]) is what this run would produce; other stored records are an error
/// listing them before anything runs, or, with [`RunConfig::replace`], recomputed. It runs
/// `exec(env, method, condition index)` for the rest in parallel, writes each new record
/// atomically as it finishes and, when all are done, `episodes.jsonl` in protocol order
/// (methods outer, conditions inner). `label` names the run on the progress bar.
pub fn run_resumable<R, E>(
    methods: &[Method],
    conditions: &[Condition],
    cfg: &RunConfig,
    label: &str,
    exec: impl Fn(&mut LiftEnv, &Method, usize) -> Result<R, E> + Sync,
) -> Result<(Vec<R>, Reuse), E>
where
    R: StoredRecord,
    E: From<RunError> + Send,
{
    vtlift_files::check_output_dir(&cfg.out_dir).map_err(|e| io_error(&cfg.out_dir, e))?;
    let mut seen = std::collections::HashSet::new();
    for c in conditions {
        if !seen.insert(c.episode_id.as_str()) {
            return Err(RunError::Io {
                path: cfg.out_dir.clone(),
                message: format!(
                    "episode id `{}` appears twice in the condition set; ids must be unique",
                    c.episode_id
                ),
            }
            .into());
        }
    }
    let physics = vtlift_sim::Sim::new(cfg.backend.clone())
        .map_err(|e| RunError::Sim(e.to_string()))?
        .physics_sha256();
    let mut jobs = Vec::new();
    let mut done: Vec<Option<R>> = Vec::new();
    let mut reuse = Reuse::default();
    let mut stale = StaleSet::default();
    for (mi, m) in methods.iter().enumerate() {
        for (ci, c) in conditions.iter().enumerate() {
            if !owns(cfg.shard, mi * conditions.len() + ci) {
                done.push(None);
                continue;
            }
            let path = record_path(&cfg.out_dir, &m.name, &c.episode_id);
            let want = expected_provenance(m, c, cfg, &physics);
            let existing = if path.exists() {
                match stored::<R>(&path, &want, &m.name) {
                    Ok(r) => Some(r),
                    Err(why) => {
                        stale.add(&path, &why);
                        None
                    }
                }
            } else {
                None
            };
            if existing.is_some() {
                reuse.reused += 1;
            } else {
                jobs.push((mi, ci));
            }
            done.push(existing);
        }
    }
    if let (false, Some(e)) = (cfg.replace, stale.error(&cfg.out_dir)) {
        return Err(e.into());
    }
    reuse.new = jobs.len() - stale.total();
    reuse.replaced = stale.reasons().clone();
    let bar = &cfg.progress;
    bar.line(&format!("{label}: {reuse}"));
    bar.start(
        &format!(
            "{} on {}",
            if jobs.is_empty() {
                "nothing to run"
            } else {
                label
            },
            cfg.backend.name()
        ),
        "episodes",
        jobs.len(),
    );
    let pool = vtlift_models::pool(cfg.threads).map_err(|e| io_error(&cfg.out_dir, e))?;
    let results: Vec<Result<(usize, R), E>> = pool.install(|| {
        jobs.par_iter()
            .map_init(
                || LiftEnv::new(cfg.backend.clone(), false).map_err(|e| e.to_string()),
                |env, &(mi, ci)| {
                    let env = env.as_mut().map_err(|e| RunError::Sim(e.clone()))?;
                    let (m, c) = (&methods[mi], &conditions[ci]);
                    let rec = exec(env, m, ci)?;
                    let path = record_path(&cfg.out_dir, &m.name, &c.episode_id);
                    let text = serde_json::to_string_pretty(&rec).expect("records serialise");
                    write_atomic(&path, text.as_bytes()).map_err(|e| io_error(&path, e))?;
                    bar.inc();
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
    if cfg.shard.is_some() {
        // A shard's records only; the unsharded run writes the merged file.
        return Ok((done.into_iter().flatten().collect(), reuse));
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
    Ok((records, reuse))
}

/// Runs every method on every condition (reusing matching stored records) and writes
/// `episodes.jsonl`. Returns the records in protocol order (methods outer, conditions inner).
pub fn run_protocol(
    methods: &[Method],
    conditions: &[Condition],
    cfg: &RunConfig,
) -> Result<Vec<EpisodeRecord>, RunError> {
    run_protocol_counted(methods, conditions, cfg).map(|(records, _)| records)
}

/// [`run_protocol`], also saying how many records were reused, new and recomputed.
pub fn run_protocol_counted(
    methods: &[Method],
    conditions: &[Condition],
    cfg: &RunConfig,
) -> Result<(Vec<EpisodeRecord>, Reuse), RunError> {
    run_resumable(methods, conditions, cfg, "running", |env, m, ci| {
        run_method(env, m, &conditions[ci], &cfg.extra, None)
    })
}

/// One execution of method `m` on condition `c`: builds its policy and runs the episode
/// (`extra` goes into its provenance), with `tactile_filter` (if any) between the physics and everything that reads touch.
pub fn run_method(
    env: &mut LiftEnv,
    m: &Method,
    c: &Condition,
    extra: &BTreeMap<String, String>,
    tactile_filter: Option<&mut dyn TactileFilter>,
) -> Result<EpisodeRecord, RunError> {
    let mut policy = m.policy()?;
    let ep = run_episode(
        env,
        policy.as_mut(),
        c,
        RunOptions {
            group: Some(m.group.clone()),
            tactile_filter,
            extra_provenance: extra.clone(),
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
