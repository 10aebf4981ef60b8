//! `vtlift train reactive`: reactive BC then IQL for one modality and seed.
//!
//! Writes `OUT/bc-<m>-s<seed>/` and `OUT/iql-<m>-s<seed>/` (actor and critics as
//! safetensors, `reactive.json` sidecars); `OUT` is the models directory that `vtlift eval`
//! reads the methods `bc-<m>-s<seed>` and `iql-<m>-s<seed>` from.
use std::path::PathBuf;

use clap::Args;
use vtlift_eval::pipeline::learn;
use vtlift_models::reactive::ReactiveConfig;

#[derive(Args)]
pub struct ReactiveArgs {
    /// Input modality: v (vision only, tactile zeroed) or vt (visuotactile).
    #[arg(long, value_parser = crate::args::modality)]
    pub modality: vtlift_models::Modality,
    /// Seed of initialisation and batch sampling.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Directory of collection recordings (`<episode_id>.mcap`; train and val splits used).
    #[arg(long)]
    pub data: PathBuf,
    /// Models directory; the run writes `bc-<m>-s<seed>/` and `iql-<m>-s<seed>/` in it.
    #[arg(long)]
    pub out: PathBuf,
    /// study: 2,000 BC + 10,000 IQL updates at batch 256; quick: 100 + 100 at batch 32; smoke: seconds.
    #[arg(long, default_value = "study", value_parser = crate::args::preset)]
    pub preset: vtlift_models::Preset,
    /// Worker threads (0: all cores). Parameters are bit-identical for a seed; the smoke test
    /// also finds them identical for 1 and 2 threads.
    #[arg(long, default_value_t = 0, value_parser = crate::args::threads)]
    pub threads: usize,
    /// Development override of the preset's BC updates (recorded in the sidecar).
    #[arg(long)]
    pub bc_updates: Option<usize>,
    /// Development override of the preset's IQL updates (recorded in the sidecar).
    #[arg(long)]
    pub iql_updates: Option<usize>,
    /// Development override of the preset's batch size (recorded in the sidecar).
    #[arg(long)]
    pub batch: Option<usize>,
    /// No progress bar (log lines still go to stderr).
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(a: ReactiveArgs) -> anyhow::Result<()> {
    let mut cfg = ReactiveConfig::of(a.preset);
    cfg.bc_updates = a.bc_updates.unwrap_or(cfg.bc_updates);
    cfg.iql_updates = a.iql_updates.unwrap_or(cfg.iql_updates);
    cfg.batch = a.batch.unwrap_or(cfg.batch);
    if cfg != ReactiveConfig::of(a.preset) {
        eprintln!("note: preset `{}` overridden: {cfg:?}", a.preset);
    }
    let job = learn::ReactiveJob {
        modality: a.modality,
        seed: a.seed,
        data: a.data.clone(),
        out: a.out.clone(),
        config: cfg,
        threads: a.threads,
    };
    learn::reactive(&job, &crate::progress::bars(a.quiet))?;
    Ok(())
}
