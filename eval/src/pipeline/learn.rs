//! The learners as jobs: load the recordings, train with progress as [`Event`]s, save into a
//! model directory. `vtlift train …` and the pipeline run these same functions.
use std::path::{Path, PathBuf};
use std::time::Instant;

use vtlift_models::data::{Dataset, LoadOptions, Split};
use vtlift_models::imagination::{self, ImaginationConfig, Stage};
use vtlift_models::reactive::{self, ReactiveConfig, ReactiveData};
use vtlift_models::world_model::{
    save_world_model, train_world_model, LossTerms, Progress as WmProgress, TrainOptions, Trained,
    WmConfig,
};
use vtlift_models::{Modality, Preset};

use crate::progress::{Event, Progress};

/// Why a learner job failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LearnError {
    /// The recordings could not be loaded.
    #[error("loading recordings from {}: {source}", dir.display())]
    Data {
        /// The recordings folder.
        dir: PathBuf,
        /// What went wrong.
        #[source]
        source: Box<vtlift_models::data::DataError>,
    },
    /// The output folder is not writable.
    #[error(transparent)]
    File(#[from] vtlift_files::FileError),
    /// World-model training or saving failed.
    #[error(transparent)]
    WorldModel(#[from] vtlift_models::world_model::WmError),
    /// Imagined-actor training failed.
    #[error(transparent)]
    Imagination(#[from] vtlift_models::imagination::ImaginationError),
    /// Reactive BC + IQL failed.
    #[error(transparent)]
    Reactive(#[from] vtlift_models::reactive::ReactiveError),
}

fn data_error(dir: &Path) -> impl FnOnce(vtlift_models::data::DataError) -> LearnError + '_ {
    move |source| LearnError::Data {
        dir: dir.to_path_buf(),
        source: Box::new(source),
    }
}

/// One world model to train.
#[derive(Clone, Debug)]
pub struct WmJob {
    /// Collection recordings (train and val splits used).
    pub data: PathBuf,
    /// The model directory written (`model.safetensors`, `model.json`).
    pub out: PathBuf,
    /// Inputs.
    pub modality: Modality,
    /// Seed of initialisation, shuffling and ShiftAug.
    pub seed: u64,
    /// Training budget.
    pub preset: Preset,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Make only this many updates and save nothing (timing).
    pub profile_updates: Option<usize>,
}

/// What a world-model job did.
pub struct WmRun {
    /// The network, its parameters and its sidecar.
    pub trained: Trained,
    /// Training and validation windows per epoch.
    pub windows: (usize, usize),
    /// Updates the full run would make.
    pub planned_updates: usize,
    /// Worker threads used.
    pub threads: usize,
}

/// The loss terms in one line (`F … p … h …`).
pub fn fmt_terms(t: &LossTerms) -> String {
    format!(
        "F {:.3} p {:.3} h {:.3} S {:.3} C {:.3} r {:.3} I {:.4} z {:.5}",
        t.force, t.peak, t.height, t.support, t.contact, t.reward, t.image, t.latent
    )
}

/// Trains (and, unless profiling, saves) one world model.
pub fn world_model(job: &WmJob, progress: &Progress) -> Result<WmRun, LearnError> {
    vtlift_files::check_output_dir(&job.out)?;
    let config = WmConfig::of(job.preset);
    let threads = vtlift_models::threads(job.threads);
    let t0 = Instant::now();
    let ds = Dataset::load_dir(
        &job.data,
        &LoadOptions {
            splits: vec![Split::Train, Split::Val],
            max_per_split: config.max_episodes_per_split,
            threads,
            ..Default::default()
        },
    )
    .map_err(data_error(&job.data))?;
    progress.line(&format!(
        "data {}: {} train / {} val episodes, loaded in {:.1} s",
        job.data.display(),
        ds.indices(Split::Train).len(),
        ds.indices(Split::Val).len(),
        t0.elapsed().as_secs_f64()
    ));
    let opts = TrainOptions {
        modality: job.modality,
        seed: job.seed,
        config,
        threads,
        profile_updates: job.profile_updates,
    };
    let label = format!("wm-{}-s{}", job.modality, job.seed);
    let (mut planned, mut windows, mut done) = (0, (0, 0), 0);
    let trained = train_world_model(&ds, &opts, &mut |p| match p {
        WmProgress::Start {
            total_updates,
            train_windows,
            val_windows,
        } => {
            (planned, windows) = (total_updates, (train_windows, val_windows));
            progress.start(&label, "updates", total_updates);
            progress.line(&format!(
                "{train_windows} training windows per epoch, {val_windows} validation windows, {total_updates} updates on {threads} threads"
            ));
        }
        WmProgress::Update {
            epoch,
            update,
            terms,
            loss,
        } => {
            progress.send(Event::Advance(update.saturating_sub(done)));
            done = update;
            progress.status(&format!("ep {epoch} L {loss:.3} | {}", fmt_terms(terms)));
        }
        WmProgress::Epoch(r) => progress.line(&format!(
            "epoch {:>2}: train L {:.4}, val L {:.4}, val L w/o latent {:.4} | val {} ({:.0} s)",
            r.epoch,
            r.train.total(&opts.config.weights),
            r.val_total,
            r.val_selection,
            fmt_terms(&r.val),
            r.elapsed_s
        )),
    })?;
    progress.finish();
    if job.profile_updates.is_none() {
        save_world_model(&job.out, &trained)?;
        let s = &trained.sidecar;
        progress.line(&format!(
            "{} seed {}: {} updates in {:.1} s ({:.3} s/update); best epoch {} (val loss w/o latent {:.4}); wrote {}",
            job.modality, job.seed, s.updates, s.wall_time_s, s.mean_update_s, s.best_epoch,
            s.best_val_selection, job.out.display()
        ));
    }
    Ok(WmRun {
        trained,
        windows,
        planned_updates: planned,
        threads,
    })
}

/// The imagined actors of one world model to train.
#[derive(Clone, Debug)]
pub struct ActorJob {
    /// The world-model directory.
    pub wm: PathBuf,
    /// WM-BC, WM-RL, or both in that order.
    pub stages: Vec<Stage>,
    /// Seed of the actor (and value) initialisation and batch sampling.
    pub seed: u64,
    /// Collection recordings (training split).
    pub data: PathBuf,
    /// The models directory (`wm-<stage>-<m>-s<seed>/` is written in it).
    pub out: PathBuf,
    /// For RL: the WM-BC directory (default `out/wm-bc-<m>-s<seed>/`).
    pub bc: Option<PathBuf>,
    /// Training budget.
    pub preset: Preset,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Make only this many updates of each stage and save nothing (timing; one summary).
    pub profile_updates: Option<usize>,
}

/// Trains the stages of `job` in order; one summary per stage run.
pub fn actors(
    job: &ActorJob,
    progress: &Progress,
) -> Result<Vec<imagination::RunSummary>, LearnError> {
    vtlift_files::check_output_dir(&job.out)?;
    let config = ImaginationConfig::of(job.preset);
    let t0 = Instant::now();
    let ds = Dataset::load_dir(
        &job.data,
        &LoadOptions {
            name_prefixes: vec!["train".into()],
            splits: vec![Split::Train],
            max_per_split: config.max_episodes,
            threads: job.threads,
        },
    )
    .map_err(data_error(&job.data))?;
    progress.line(&format!(
        "data {}: {} train episodes, loaded in {:.1} s",
        job.data.display(),
        ds.indices(Split::Train).len(),
        t0.elapsed().as_secs_f64()
    ));
    let mut runs = Vec::new();
    for &stage in &job.stages {
        let mut phases = Phases::new(progress);
        let opts = imagination::RunOptions {
            wm_dir: job.wm.clone(),
            out: job.out.clone(),
            stage,
            seed: job.seed,
            config: config.clone(),
            bc_dir: job.bc.clone(),
            threads: job.threads,
            profile_updates: job.profile_updates,
        };
        let s = imagination::run_stage(&ds, &opts, &mut |p| {
            phases.update(p.phase, p.step, p.total, p.log.as_deref())
        })?;
        progress.finish();
        if let Some(side) = &s.sidecar {
            progress.line(&format!(
                "{}: {} starts, encoded in {:.1} s, {:.1} ms/update, wall {:.1} s -> {}",
                side.method,
                s.starts,
                s.timings.encode_s,
                1e3 * side.mean_update_s,
                side.wall_s,
                s.dir
                    .as_ref()
                    .map_or(String::new(), |d| d.display().to_string())
            ));
            for (name, e) in [("BC", &side.eval_bc), ("RL", &side.eval_rl)] {
                if let Some(e) = e {
                    progress.line(&format!(
                        "  imagined (no bootstrap) {name}: return {:+.4}, height {:.3}, force {:.4}",
                        e.discounted_return, e.height, e.force
                    ));
                }
            }
        }
        let profiling = job.profile_updates.is_some();
        runs.push(s);
        if profiling {
            // Profiling covers both stages at once.
            break;
        }
    }
    Ok(runs)
}

/// Reactive BC then IQL for one modality and seed.
#[derive(Clone, Debug)]
pub struct ReactiveJob {
    /// Inputs.
    pub modality: Modality,
    /// Seed of initialisation and batch sampling.
    pub seed: u64,
    /// Collection recordings (train and val splits).
    pub data: PathBuf,
    /// The models directory (`bc-<m>-s<seed>/`, `iql-<m>-s<seed>/` are written in it).
    pub out: PathBuf,
    /// The budget (a preset's, possibly overridden for development).
    pub config: ReactiveConfig,
    /// Worker threads (0: all cores).
    pub threads: usize,
}

/// Trains and saves reactive BC and IQL.
pub fn reactive(
    job: &ReactiveJob,
    progress: &Progress,
) -> Result<reactive::RunSummary, LearnError> {
    vtlift_files::check_output_dir(&job.out)?;
    let t0 = Instant::now();
    let data = ReactiveData::load(&job.data)?;
    let (tr, va) = data.episode_counts();
    progress.line(&format!(
        "data {}: {tr} train / {va} val episodes, {} / {} transitions, hash {}, loaded in {:.1} s",
        job.data.display(),
        data.train.len(),
        data.val.len(),
        data.data_hash,
        t0.elapsed().as_secs_f64()
    ));
    let mut phases = Phases::new(progress);
    let s = reactive::train_reactive(
        &data,
        job.modality,
        job.seed,
        &job.config,
        &job.out,
        job.threads,
        &mut |p| phases.update(p.phase, p.step, p.total, p.log.as_deref()),
    )?;
    progress.finish();
    progress.line(&format!(
        "BC best val mse {:.5} at update {} ({:.1} s) -> {}",
        s.bc_best_val_mse,
        s.bc_best_step,
        s.wall_s.0,
        s.bc_dir.display()
    ));
    progress.line(&format!(
        "IQL {:.1} s -> {}",
        s.wall_s.1,
        s.iql_dir.display()
    ));
    if let Some(last) = &s.iql_last {
        progress.line(&format!("IQL last window: {last}"));
    }
    Ok(s)
}

/// A learner's (phase, step, total, log line) reports as events: a new count whenever the
/// phase changes.
struct Phases<'a> {
    out: &'a Progress,
    phase: &'static str,
    step: usize,
}

impl<'a> Phases<'a> {
    fn new(out: &'a Progress) -> Self {
        Phases {
            out,
            phase: "",
            step: 0,
        }
    }

    fn update(&mut self, phase: &'static str, step: usize, total: usize, log: Option<&str>) {
        if phase != self.phase {
            (self.phase, self.step) = (phase, 0);
            self.out.start(phase, "updates", total);
        }
        if step > self.step {
            self.out.send(Event::Advance(step - self.step));
            self.step = step;
        }
        if let Some(line) = log {
            self.out.line(line);
        }
    }
}

/// The world-model directory of a modality and seed in a models directory.
pub fn wm_dir(models: &Path, m: Modality, seed: u64) -> PathBuf {
    models.join(format!("wm-{m}-s{seed}"))
}
