//! Running the stress experiment: clean and stressed record trees, resumable.
//!
//! Layout of `OUT/`:
//! * `bank.json`: the bank's [`BankStats`] (sizes, scale, synthetic flag, provenance,
//!   fingerprint); `blocks.json`: every condition's two [`BlockRef`]s.
//! * `clean/`: [`run_protocol`]'s output (`records/<method>/<episode_id>.json`,
//!   `episodes.jsonl`), exactly as `vtlift eval` writes it.
//! * `stress/`: the same layout with [`StressRecord`]s (the episode record plus the bank
//!   fingerprint, blocks and [`InjectionCounts`]); `episodes.jsonl` rows read as plain
//!   episode records too (`crate::runner::read_episodes`).
//! * the tables and `summary.json` ([`super::tables`]).
//!
//! A rerun skips finished episodes of both trees. A stressed record from another bank or
//! backend is an error (use another `--out`), never silently mixed.
use super::bank::{BankStats, ResidualBank};
use super::inject::{InjectionCounts, ResidualInjector};
use super::sample::{sample_blocks, Block, BlockRef, ConditionBlocks};
use crate::methods::{self, Method};
use crate::report::write_atomic;
use crate::runner::{run_method, run_protocol, run_resumable, RunConfig, RunError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use vtlift_sim::backend::Engine;
use vtlift_sim::condition::Condition;
use vtlift_sim::episode::EpisodeRecord;

/// Errors of the stress experiment.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StressError {
    /// Some requested methods cannot be run (yet).
    #[error("requested methods not available: {}\n{}\nrun the available subset with --methods {}", missing.join(", "), details.join("\n"), if available.is_empty() { "<list>".to_string() } else { available.join(",") })]
    Methods {
        /// The unavailable names.
        missing: Vec<String>,
        /// Why, one line each.
        details: Vec<String>,
        /// The requested names that resolved.
        available: Vec<String>,
    },
    /// The clean run failed.
    #[error("clean run: {0}")]
    Clean(#[source] RunError),
    /// The stressed run failed (an episode, the simulator, a policy, or records this run
    /// would not reproduce: [`RunError::Stale`]).
    #[error("stressed run: {0}")]
    Stressed(#[from] RunError),
    /// A file could not be read or written.
    #[error("{}: {message}", path.display())]
    Io {
        /// File.
        path: PathBuf,
        /// Problem.
        message: String,
    },
    /// The output directory holds stressed records of another bank or backend.
    #[error("{}: {message}; pass --replace to recompute, or use another --out", path.display())]
    Mixed {
        /// Offending record.
        path: PathBuf,
        /// What differs.
        message: String,
    },
    /// Clean and stressed records do not pair up, or the input is empty.
    #[error("{0}")]
    Pairing(String),
}

/// How to run the experiment.
#[derive(Clone, Debug)]
pub struct StressConfig {
    /// Physics engine and its settings.
    pub backend: Engine,
    /// Output directory (`clean/`, `stress/`, tables, summary).
    pub out_dir: PathBuf,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Where the runs' progress goes.
    pub progress: crate::progress::Progress,
    /// Bootstrap resamples (study: 2,000).
    pub resamples: usize,
    /// Bootstrap seed (study: 20401010).
    pub bootstrap_seed: u64,
    /// Recompute stored records of another provenance instead of refusing them.
    pub replace: bool,
    /// Run only this shard's clean and stressed executions ([`run_shard`]).
    pub shard: Option<crate::runner::Shard>,
}

impl StressConfig {
    /// The study's bootstrap settings on `backend`, writing to `out_dir`.
    pub fn study(backend: impl Into<Engine>, out_dir: impl Into<PathBuf>) -> Self {
        StressConfig {
            backend: backend.into(),
            out_dir: out_dir.into(),
            threads: 0,
            progress: Default::default(),
            resamples: crate::stats::STUDY_RESAMPLES,
            bootstrap_seed: crate::stats::STUDY_BOOTSTRAP_SEED,
            replace: false,
            shard: None,
        }
    }

    fn run_config(&self, sub: &str) -> RunConfig {
        RunConfig {
            threads: self.threads,
            progress: self.progress.clone(),
            replace: self.replace,
            shard: self.shard,
            ..RunConfig::new(self.backend.clone(), self.out_dir.join(sub))
        }
    }
}

/// The stress part of a stressed record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StressInfo {
    /// [`ResidualBank::fingerprint`] of the bank used.
    pub bank: String,
    /// Finger 1 and finger 2 blocks.
    pub blocks: [BlockRef; 2],
    /// What the injection did.
    pub counts: InjectionCounts,
}

/// One stressed execution: the usual record (outcomes from the true physics) and the
/// injection.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StressRecord {
    /// The episode record.
    #[serde(flatten)]
    pub record: EpisodeRecord,
    /// The injection.
    pub stress: StressInfo,
}

/// Resolves method names one by one through [`methods::resolve_with`] (learned methods
/// load from `models`), reporting *every* unavailable name at once. A group name expands to
/// its seed policies, as in `vtlift eval`.
pub fn resolve_methods(
    names: &[String],
    models: Option<&Path>,
) -> Result<Vec<Method>, StressError> {
    let (mut ok, mut missing, mut details) = (Vec::<Method>::new(), Vec::new(), Vec::new());
    for n in names {
        match methods::resolve_with(n, models) {
            Ok(ms) => {
                for m in ms {
                    if ok.iter().any(|o| o.name == m.name) {
                        return Err(StressError::Pairing(format!(
                            "method `{}` is listed twice",
                            m.name
                        )));
                    }
                    ok.push(m);
                }
            }
            Err(e) => {
                missing.push(n.clone());
                details.push(format!("  {n}: {e}"));
            }
        }
    }
    if ok.is_empty() && missing.is_empty() {
        return Err(StressError::Pairing("no methods given".into()));
    }
    if !missing.is_empty() {
        return Err(StressError::Methods {
            missing,
            details,
            available: ok.iter().map(|m| m.name.clone()).collect(),
        });
    }
    Ok(ok)
}

fn io_err(path: &Path) -> impl FnOnce(String) -> StressError + '_ {
    move |message| StressError::Io {
        path: path.to_path_buf(),
        message,
    }
}

impl crate::runner::StoredRecord for StressRecord {
    fn episode(&self) -> &EpisodeRecord {
        &self.record
    }
}

/// Runs every method on every condition with the bank's residuals injected, writing
/// stressed records under `out_dir` (skipping finished ones) and `out_dir/episodes.jsonl`.
/// Returns the records in protocol order (methods outer, conditions inner).
pub fn run_stressed(
    methods: &[Method],
    conditions: &[Condition],
    bank: &ResidualBank,
    cfg: &RunConfig,
) -> Result<Vec<StressRecord>, StressError> {
    let fingerprint = bank.fingerprint();
    let blocks: Vec<[Block; 2]> = conditions
        .iter()
        .map(|c| sample_blocks(bank, c.seed))
        .collect();
    // The bank is an input of every stressed record: a record of another bank is stale.
    let mut cfg = cfg.clone();
    cfg.extra
        .insert("stress_bank".to_string(), fingerprint.clone());
    let cfg = &cfg;
    run_resumable(methods, conditions, cfg, "stressed", |env, m, ci| {
        let mut injector = ResidualInjector::new(&blocks[ci]);
        let record = run_method(env, m, &conditions[ci], &cfg.extra, Some(&mut injector))?;
        Ok(StressRecord {
            record,
            stress: StressInfo {
                bank: fingerprint.clone(),
                blocks: blocks[ci].clone().map(|b| b.source),
                counts: injector.counts(),
            },
        })
    })
    .map(|(records, _)| records)
}

/// Every condition's blocks, in condition order.
pub fn condition_blocks(bank: &ResidualBank, conditions: &[Condition]) -> Vec<ConditionBlocks> {
    conditions
        .iter()
        .map(|c| ConditionBlocks {
            episode_id: c.episode_id.clone(),
            seed: c.seed,
            fingers: sample_blocks(bank, c.seed).map(|b| b.source),
        })
        .collect()
}

fn write_json<T: Serialize>(path: &Path, v: &T) -> Result<(), StressError> {
    let text = serde_json::to_string_pretty(v).expect("serialises");
    write_atomic(path, text.as_bytes()).map_err(|e| io_err(path)(e.to_string()))
}

/// The whole experiment: bank and block manifests, the clean and stressed runs, the paired
/// analysis, and the tables and `summary.json` (see the module docs for the layout).
pub fn run_experiment(
    methods: &[Method],
    conditions: &[Condition],
    bank: &ResidualBank,
    cfg: &StressConfig,
) -> Result<super::StressSummary, StressError> {
    let (clean, stress, stats) = run_records(methods, conditions, bank, &cfg.clone_unsharded())?;
    let summary = super::analyze(
        &clean,
        &stress,
        stats,
        cfg.backend.name(),
        cfg.resamples,
        cfg.bootstrap_seed,
    )?;
    super::tables::write_all(&summary, cfg.out_dir.as_path())?;
    Ok(summary)
}

/// Only `cfg.shard`'s clean and stressed executions, their records written (no tables):
/// shards run at once into one folder, then [`run_experiment`] merges. Returns how many
/// executions of each kind this shard holds.
pub fn run_shard(
    methods: &[Method],
    conditions: &[Condition],
    bank: &ResidualBank,
    cfg: &StressConfig,
) -> Result<usize, StressError> {
    let (clean, _, _) = run_records(methods, conditions, bank, cfg)?;
    Ok(clean.len())
}

impl StressConfig {
    fn clone_unsharded(&self) -> StressConfig {
        StressConfig {
            shard: None,
            ..self.clone()
        }
    }
}

type Records = (Vec<EpisodeRecord>, Vec<StressRecord>, BankStats);

fn run_records(
    methods: &[Method],
    conditions: &[Condition],
    bank: &ResidualBank,
    cfg: &StressConfig,
) -> Result<Records, StressError> {
    if methods.is_empty() || conditions.is_empty() {
        return Err(StressError::Pairing(
            "the experiment needs at least one method and one condition".into(),
        ));
    }
    let out = &cfg.out_dir;
    let stats: BankStats = bank.stats();
    let manifest = out.join("bank.json");
    if let Ok(text) = std::fs::read_to_string(&manifest) {
        let old: Option<BankStats> = serde_json::from_str(&text).ok();
        if let Some(old) = old.filter(|o| o.fingerprint != stats.fingerprint && !cfg.replace) {
            return Err(StressError::Mixed {
                path: manifest,
                message: format!(
                    "was written for bank {}, this run's bank is {}",
                    old.fingerprint, stats.fingerprint
                ),
            });
        }
    }
    write_json(&manifest, &stats)?;
    write_json(
        &out.join("blocks.json"),
        &condition_blocks(bank, conditions),
    )?;
    let clean =
        run_protocol(methods, conditions, &cfg.run_config("clean")).map_err(StressError::Clean)?;
    let stress = run_stressed(methods, conditions, bank, &cfg.run_config("stress"))?;
    Ok((clean, stress, stats))
}
