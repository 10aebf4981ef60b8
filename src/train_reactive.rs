//! `vtlift train reactive`: reactive BC then IQL for one modality and seed.
//!
//! Writes `OUT/bc-<m>-s<seed>/` and `OUT/iql-<m>-s<seed>/` (actor and critics as
//! safetensors, `reactive.json` sidecars); `OUT` is the models directory that `vtlift eval`
//! reads the methods `bc-<m>-s<seed>` and `iql-<m>-s<seed>` from.
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use vtlift_models::reactive::{self, Modality, ReactiveConfig, ReactiveData};

#[derive(Args)]
pub struct ReactiveArgs {
    /// Input modality: v (vision only, tactile zeroed) or vt (visuotactile).
    #[arg(long)]
    pub modality: String,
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
    vtlift_files::check_output_dir(&a.out)?;
    let modality = Modality::parse(&a.modality)
        .with_context(|| format!("unknown modality `{}` (v, vt)", a.modality))?;
    let mut cfg = ReactiveConfig::of(a.preset);
    cfg.bc_updates = a.bc_updates.unwrap_or(cfg.bc_updates);
    cfg.iql_updates = a.iql_updates.unwrap_or(cfg.iql_updates);
    cfg.batch = a.batch.unwrap_or(cfg.batch);
    if cfg != ReactiveConfig::of(a.preset) {
        eprintln!("note: preset `{}` overridden: {cfg:?}", a.preset);
    }
    let t0 = std::time::Instant::now();
    let data = ReactiveData::load(&a.data)?;
    let (tr, va) = data.episode_counts();
    eprintln!(
        "data {}: {tr} train / {va} val episodes, {} / {} transitions, hash {}, loaded in {:.1} s",
        a.data.display(),
        data.train.len(),
        data.val.len(),
        data.data_hash,
        t0.elapsed().as_secs_f64()
    );
    let mut bar = crate::progress::PhaseBar::new(a.quiet);
    let mut on_progress =
        |p: &reactive::Progress| bar.update(p.phase, p.step, p.total, p.log.as_deref());
    let s = reactive::train_reactive(
        &data,
        modality,
        a.seed,
        &cfg,
        &a.out,
        a.threads,
        &mut on_progress,
    )?;
    bar.finish();
    eprintln!(
        "BC best val mse {:.5} at update {} ({:.1} s) -> {}",
        s.bc_best_val_mse,
        s.bc_best_step,
        s.wall_s.0,
        s.bc_dir.display()
    );
    eprintln!("IQL {:.1} s -> {}", s.wall_s.1, s.iql_dir.display());
    if let Some(last) = s.iql_last {
        eprintln!("IQL last window: {last}");
    }
    Ok(())
}
