//! `vtlift train wm`: the visuotactile (or vision) world model for one seed.
//!
//! Writes `OUT/model.safetensors` (parameters and normalisation buffers) and then
//! `OUT/model.json` (config, statistics, data hash, seed, validation curve, wall time).
//! `--profile-updates N` makes N study-sized updates, reports the step time and the
//! projected wall time of the full run, and writes nothing.
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use vtlift_models::data::{Dataset, LoadOptions, Split};
use vtlift_models::world_model::{
    save_world_model, train_world_model, Modality, Progress, TrainOptions, WmConfig,
};

#[derive(Args)]
pub struct WmArgs {
    /// Input modality: vt (visuotactile) or v (vision only, normalised touch zeroed).
    #[arg(long, default_value = "vt")]
    pub modality: String,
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

fn fmt_terms(t: &vtlift_models::world_model::LossTerms) -> String {
    format!(
        "F {:.3} p {:.3} h {:.3} S {:.3} C {:.3} r {:.3} I {:.4} z {:.5}",
        t.force, t.peak, t.height, t.support, t.contact, t.reward, t.image, t.latent
    )
}

pub fn run(a: WmArgs) -> anyhow::Result<()> {
    vtlift_files::check_output_dir(&a.out)?;
    let modality = Modality::parse(&a.modality)
        .with_context(|| format!("unknown modality `{}` (vt, v)", a.modality))?;
    let config = WmConfig::of(a.preset);
    let threads = if a.threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        a.threads
    };
    let t0 = std::time::Instant::now();
    let ds = Dataset::load_dir(
        &a.data,
        &LoadOptions {
            splits: vec![Split::Train, Split::Val],
            max_per_split: config.max_episodes_per_split,
            threads,
            ..Default::default()
        },
    )
    .with_context(|| format!("loading recordings from {}", a.data.display()))?;
    eprintln!(
        "data {}: {} train / {} val episodes, loaded in {:.1} s",
        a.data.display(),
        ds.indices(Split::Train).len(),
        ds.indices(Split::Val).len(),
        t0.elapsed().as_secs_f64()
    );
    let opts = TrainOptions {
        modality,
        seed: a.seed,
        config,
        threads,
        profile_updates: a.profile_updates,
    };
    let bar = if a.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(0)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "wm-{prefix} [{bar:25}] {pos}/{len} updates, {elapsed} elapsed, ETA {eta} {msg}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_prefix(format!("{}-s{}", modality.name(), a.seed));
    let mut planned = 0usize;
    let mut per_epoch = (0usize, 0usize);
    let trained = train_world_model(&ds, &opts, &mut |p| match p {
        Progress::Start {
            total_updates,
            train_windows,
            val_windows,
        } => {
            planned = total_updates;
            per_epoch = (train_windows, val_windows);
            bar.set_length(total_updates as u64);
            bar.println(format!(
                "{train_windows} training windows per epoch, {val_windows} validation windows, {total_updates} updates on {threads} threads"
            ));
        }
        Progress::Update {
            epoch,
            update,
            terms,
            loss,
        } => {
            bar.set_position(update as u64);
            bar.set_message(format!("ep {epoch} L {loss:.3} | {}", fmt_terms(terms)));
        }
        Progress::Epoch(r) => {
            let line = format!(
                "epoch {:>2}: train L {:.4}, val L {:.4}, val L w/o latent {:.4} | val {} ({:.0} s)",
                r.epoch,
                r.train.total(&opts.config.weights),
                r.val_total,
                r.val_selection,
                fmt_terms(&r.val),
                r.elapsed_s
            );
            if a.quiet {
                eprintln!("{line}");
            } else {
                bar.println(line);
            }
        }
    })?;
    bar.finish_and_clear();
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
        return Ok(());
    }
    save_world_model(&a.out, &trained)
        .with_context(|| format!("writing the model to {}", a.out.display()))?;
    eprintln!(
        "{} seed {}: {} updates in {:.1} s ({:.3} s/update); best epoch {} (val loss w/o latent {:.4}); wrote {}",
        modality.name(),
        a.seed,
        s.updates,
        s.wall_time_s,
        s.mean_update_s,
        s.best_epoch,
        s.best_val_selection,
        a.out.display()
    );
    Ok(())
}
