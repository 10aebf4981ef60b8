//! `vtlift train wm`: the visuotactile (or vision) world model for one seed.
//!
//! Writes `OUT/model.safetensors` (parameters and normalisation buffers) and then
//! `OUT/model.json` (config, statistics, data hash, seed, validation curve, wall time).
//! `--profile-updates N` makes N study-sized updates, reports the step time and the
//! projected wall time of the full run, and writes nothing.
use std::path::PathBuf;

use clap::Args;
use vtlift_eval::pipeline::learn;
use vtlift_models::world_model::WmConfig;

#[derive(Args)]
pub struct WmArgs {
    /// Input modality: vt (visuotactile) or v (vision only, normalised touch zeroed).
    #[arg(long, default_value = "vt", value_parser = crate::args::modality)]
    pub modality: vtlift_models::Modality,
    /// Seed of initialisation, shuffling and ShiftAug (the study uses 0, 1, 2).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Directory of collection recordings (`<episode_id>.mcap`; train and val splits used).
    #[arg(long)]
    pub data: PathBuf,
    /// Output directory for model.safetensors and model.json.
    #[arg(long)]
    pub out: PathBuf,
    /// study: 25 epochs at batch 64; quick: 5 epochs at batch 32 on 24 episodes; smoke: seconds.
    #[arg(long, default_value = "study", value_parser = crate::args::preset)]
    pub preset: vtlift_models::Preset,
    /// Worker threads (0: all cores). Results are deterministic for a seed and thread count.
    #[arg(long, default_value_t = 0, value_parser = crate::args::threads)]
    pub threads: usize,
    /// Make this many updates, print the step time and projected wall time, save nothing.
    #[arg(long)]
    pub profile_updates: Option<usize>,
    /// No progress bar (epoch lines still go to stderr).
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(a: WmArgs) -> anyhow::Result<()> {
    let job = learn::WmJob {
        data: a.data.clone(),
        out: a.out.clone(),
        modality: a.modality,
        seed: a.seed,
        preset: a.preset,
        threads: a.threads,
        profile_updates: a.profile_updates,
    };
    let run = learn::world_model(&job, &crate::progress::bars(a.quiet))?;
    let (trained, per_epoch, planned, threads) =
        (&run.trained, run.windows, run.planned_updates, run.threads);
    let s = &trained.sidecar;
    if a.profile_updates.is_some() {
        let study = WmConfig::study();
        // The study's collection: 240 training and 48 validation episodes of 150 actions.
        let starts = |stride| (0..=150 - study.horizon).step_by(stride).count();
        let study_windows = (
            240 * starts(study.train_stride),
            48 * starts(study.val_stride),
        );
        let project = |train_windows: usize, val_windows: usize| {
            let updates = study.epochs * train_windows.div_ceil(study.batch);
            // Validation is forward-only: about a third of an update per batch of 64.
            let val_batches = study.epochs * val_windows.div_ceil(64);
            (
                updates,
                s.mean_update_s * (updates as f64 + val_batches as f64 / 3.0),
            )
        };
        let (data_updates, data_s) = project(per_epoch.0, per_epoch.1);
        let (study_updates, study_s) = project(study_windows.0, study_windows.1);
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "preset": s.config.preset,
                "threads": threads,
                "updates_timed": s.updates,
                "planned_updates": planned,
                "mean_update_s": s.mean_update_s,
                "this_data": {
                    "train_windows_per_epoch": per_epoch.0,
                    "val_windows": per_epoch.1,
                    "updates": data_updates,
                    "projected_wall_s": data_s,
                },
                "study_data": {
                    "train_windows_per_epoch": study_windows.0,
                    "val_windows": study_windows.1,
                    "updates": study_updates,
                    "projected_wall_s": study_s,
                    "projected_wall_h": study_s / 3600.0,
                },
            }))?
        );
    }
    Ok(())
}
