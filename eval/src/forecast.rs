//! Forecasts on a common recorded-action distribution (study §V-B, Table 2).
//!
//! Every world model forecasts the same script-policy trajectories of the test conditions
//! (the study's 120): windows of history 3 at t = 0, 5, …, 145 (stride 5), each rolled
//! K = 5 steps open loop with the recorded actions. Per test episode and model:
//!
//! * **endpoint-force MAE**: |F̂ − F| over the 5 future steps, the windows and the 6
//!   tactile components (N);
//! * **interval-peak MAE**: |p̂ − p| of the per-finger substep peaks over steps, windows and
//!   both fingers (N);
//! * **height MAE**: |ĥ − h| of the relative object height (m).
//!
//! Reference predictors: **persistence** holds the measured endpoint forces of the
//! window's current observation, and the VT model's *decoded* current peak and height (not
//! measured interval peaks, which a policy never sees); **shuffled touch** runs the VT
//! model with the tactile history of the next episode of the same domain (protocol order,
//! wrapping) at the same t. Learned methods are averaged over their seeds within an
//! environment, then over environments; intervals are paired environment-bootstrap 95 %
//! percentile intervals (2,000 resamples, seed 20,401,010) within each domain.
//!
//! **Conformal radii** come from the calibration episodes (48 in the study; script and
//! force feedback mixed): per episode, the maximum over windows, steps and fingers of the
//! positive peak under-prediction `[p − p̂]₊` (force) and the maximum absolute height error
//! (height); each quantity gets miscoverage α/2 with the corrected rank ⌈(n+1)(1−α/2)⌉,
//! α = 0.1. Joint coverage of a test episode: both of its episode maxima within the radii;
//! averaged over the VT seeds. It is empirical only (policy and domain shift).
//!
//! [`run_forecast`] does all of it: loads `MODELS/*/model.json`, records the missing test
//! trajectories under the cache directory (the script policy on each test condition, as
//! MCAP recordings), scores, and writes `table2.md`, `table2.csv` and `forecast.json`.

mod score;
mod table;

pub use score::{score_episode, EpisodeScore};
pub use table::{write_outputs, CsvRow, DomainSummary, ForecastReport, ModelInfo, STUDY_TABLE2};

use std::path::{Path, PathBuf};

use crate::progress::Progress;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use vtlift_models::data::{Dataset, LoadOptions, Split, WindowBatch, WindowSpec};
use vtlift_models::world_model::{load_world_model, LoadedWorldModel, Modality, SIDECAR};
use vtlift_sim::backend::BackendKind;
use vtlift_sim::condition::{Condition, Domain};

/// Errors of the forecast evaluation.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ForecastError {
    /// A model could not be loaded or run.
    #[error(transparent)]
    Model(#[from] vtlift_models::world_model::WmError),
    /// Recordings could not be read.
    #[error(transparent)]
    Data(#[from] vtlift_models::data::DataError),
    /// Recording the test trajectories failed.
    #[error("recording test trajectories: {0}")]
    Collect(#[source] Box<crate::Error>),
    /// Writing the outputs failed.
    #[error(transparent)]
    Report(#[from] crate::report::ReportError),
    /// Nothing to evaluate or an inconsistent input.
    #[error("{0}")]
    Input(String),
}

/// Result alias of the forecast evaluation.
pub type Result<T> = std::result::Result<T, ForecastError>;

/// Settings of the forecast evaluation (defaults: [`ForecastConfig::study`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForecastConfig {
    /// Preset name.
    pub preset: String,
    /// Forecast steps K (5).
    pub horizon: usize,
    /// Window stride (5).
    pub stride: usize,
    /// Nominal joint miscoverage α (0.1); each quantity gets α/2.
    pub alpha: f64,
    /// Bootstrap resamples (2,000).
    pub resamples: usize,
    /// Bootstrap seed (20,401,010).
    pub bootstrap_seed: u64,
    /// Test conditions per domain, the first in protocol order (`None`: all 30).
    pub per_domain: Option<usize>,
    /// Calibration episodes, the first in name order (`None`: all 48).
    pub max_calibration: Option<usize>,
    /// Worker threads (0: the current rayon pool).
    pub threads: usize,
}

impl ForecastConfig {
    /// The study's evaluation.
    pub fn study() -> Self {
        Self {
            preset: "study".into(),
            horizon: 5,
            stride: 5,
            alpha: 0.1,
            resamples: crate::stats::bootstrap::STUDY_RESAMPLES,
            bootstrap_seed: crate::stats::bootstrap::STUDY_BOOTSTRAP_SEED,
            per_domain: None,
            max_calibration: None,
            threads: 0,
        }
    }

    /// Two test conditions per domain and at most 4 calibration episodes.
    pub fn smoke() -> Self {
        Self {
            preset: "smoke".into(),
            per_domain: Some(2),
            max_calibration: Some(4),
            ..Self::study()
        }
    }

    /// Four test conditions per domain and at most 6 calibration episodes (the `quick`
    /// collection's).
    pub fn quick() -> Self {
        Self {
            preset: "quick".into(),
            per_domain: Some(4),
            max_calibration: Some(6),
            ..Self::study()
        }
    }

    /// The configuration of preset `p`.
    pub fn of(p: vtlift_models::Preset) -> Self {
        p.pick([Self::study, Self::quick, Self::smoke])
    }

    /// The test conditions of this configuration, in protocol order.
    pub fn test_conditions(&self) -> Vec<Condition> {
        let all = vtlift_sim::condition::study_test_conditions();
        Domain::ALL
            .iter()
            .flat_map(|d| {
                all.iter()
                    .filter(move |c| c.domain == *d)
                    .take(self.per_domain.unwrap_or(usize::MAX))
                    .cloned()
            })
            .collect()
    }
}

/// The trained models of a directory, VT and V, each sorted by seed.
pub struct ModelSet {
    /// Visuotactile models.
    pub vt: Vec<LoadedWorldModel>,
    /// Vision-only models.
    pub v: Vec<LoadedWorldModel>,
}

/// Loads every world model under `dir`: `dir/model.json` and `dir/*/model.json`.
pub fn load_models(dir: &Path) -> Result<ModelSet> {
    let mut paths = Vec::new();
    if dir.join(SIDECAR).is_file() {
        paths.push(dir.to_path_buf());
    }
    let entries = std::fs::read_dir(dir)
        .map_err(|e| ForecastError::Input(format!("{}: {e}", dir.display())))?;
    for entry in entries.flatten() {
        let p = entry.path();
        if p.join(SIDECAR).is_file() {
            paths.push(p);
        }
    }
    paths.sort();
    let (mut vt, mut v) = (Vec::new(), Vec::new());
    for p in paths {
        let m = load_world_model(&p)?;
        match m.sidecar.modality {
            Modality::Vt => vt.push(m),
            Modality::V => v.push(m),
        }
    }
    vt.sort_by_key(|m| m.sidecar.seed);
    v.sort_by_key(|m| m.sidecar.seed);
    if vt.is_empty() {
        return Err(ForecastError::Input(format!(
            "no visuotactile world model (`{SIDECAR}` with modality vt) under {}",
            dir.display()
        )));
    }
    Ok(ModelSet { vt, v })
}

/// Records the script policy on every condition whose recording is missing, incomplete or of
/// another provenance in `dir` (`dir/<episode_id>.mcap`), in parallel; matching files are kept.
pub fn ensure_test_recordings(
    conditions: &[Condition],
    dir: &Path,
    threads: usize,
    progress: &Progress,
) -> Result<Vec<PathBuf>> {
    let threads = if threads == 0 {
        rayon::current_num_threads()
    } else {
        threads
    };
    // A cache of what the code produces: recordings of another provenance are re-recorded.
    crate::collect::collect(
        conditions,
        dir,
        BackendKind::Rapier,
        threads,
        progress,
        true,
        None,
    )
    .map_err(|e| ForecastError::Collect(Box::new(e)))?;
    Ok(conditions
        .iter()
        .map(|c| crate::collect::recording_path(dir, c))
        .collect())
}

/// Scores of every test episode (protocol order) for every model, and of the references.
pub(crate) struct Scores {
    /// Test episodes' domains.
    pub domains: Vec<Domain>,
    /// Test episode ids.
    pub ids: Vec<String>,
    /// `vt[s][e]`, `v[s][e]`, `shuffled[s][e]` (VT seed s with shuffled touch).
    pub vt: Vec<Vec<EpisodeScore>>,
    pub v: Vec<Vec<EpisodeScore>>,
    pub shuffled: Vec<Vec<EpisodeScore>>,
    /// Calibration scores `cal_vt[s][c]`, `cal_v[s][c]`.
    pub cal_vt: Vec<Vec<EpisodeScore>>,
    pub cal_v: Vec<Vec<EpisodeScore>>,
}

fn batches(ds: &Dataset, cfg: &ForecastConfig) -> Result<Vec<WindowBatch>> {
    let spec = WindowSpec {
        horizon: cfg.horizon,
        stride: cfg.stride,
        ..WindowSpec::val()
    };
    (0..ds.len())
        .into_par_iter()
        .map(|e| {
            let w = vtlift_models::data::windows(ds, &[e], &spec);
            Ok(WindowBatch::build(ds, &w, cfg.horizon, false)?)
        })
        .collect()
}

/// Partner of each episode for shuffled touch: the next one of the same domain, wrapping.
fn partners(domains: &[Domain]) -> Vec<usize> {
    (0..domains.len())
        .map(|e| {
            let same: Vec<usize> = (0..domains.len())
                .filter(|&j| domains[j] == domains[e])
                .collect();
            let pos = same.iter().position(|&j| j == e).expect("itself");
            same[(pos + 1) % same.len()]
        })
        .collect()
}

pub(crate) fn score_all(
    models: &ModelSet,
    test: &Dataset,
    cal: &Dataset,
    cfg: &ForecastConfig,
) -> Result<Scores> {
    let tb = batches(test, cfg)?;
    let cb = batches(cal, cfg)?;
    let domains: Vec<Domain> = test.episodes.iter().map(|e| e.condition.domain).collect();
    let partner = partners(&domains);
    let run =
        |m: &LoadedWorldModel, bs: &[WindowBatch], shuffle: bool| -> Result<Vec<EpisodeScore>> {
            (0..bs.len())
                .into_par_iter()
                .map(|e| {
                    let touch = shuffle.then(|| &bs[partner[e]]);
                    score_episode(m, &bs[e], touch)
                })
                .collect()
        };
    let mut s = Scores {
        domains,
        ids: test.episodes.iter().map(|e| e.id.clone()).collect(),
        vt: Vec::new(),
        v: Vec::new(),
        shuffled: Vec::new(),
        cal_vt: Vec::new(),
        cal_v: Vec::new(),
    };
    for m in &models.vt {
        s.vt.push(run(m, &tb, false)?);
        s.shuffled.push(run(m, &tb, true)?);
        s.cal_vt.push(run(m, &cb, false)?);
    }
    for m in &models.v {
        s.v.push(run(m, &tb, false)?);
        s.cal_v.push(run(m, &cb, false)?);
    }
    Ok(s)
}

/// The whole evaluation: models from `models_dir`, calibration recordings from `data_dir`
/// (`calibration_*.mcap`), test recordings from `test_dir` (recorded there first when
/// missing); writes `table2.md`, `table2.csv` and `forecast.json` into `out_dir`.
pub fn run_forecast(
    models_dir: &Path,
    data_dir: &Path,
    test_dir: &Path,
    out_dir: &Path,
    cfg: &ForecastConfig,
    progress: &Progress,
) -> Result<ForecastReport> {
    vtlift_files::check_output_dir(out_dir)?;
    let models = load_models(models_dir)?;
    let conditions = cfg.test_conditions();
    let paths = ensure_test_recordings(&conditions, test_dir, cfg.threads, progress)?;
    let bar = progress;
    bar.start("forecast", "", 0);
    bar.status("loading recordings");
    let test = Dataset::load_files(&paths, cfg.threads)?;
    if let Some(e) = test.episodes.iter().find(|e| e.method != "script") {
        return Err(ForecastError::Input(format!(
            "{}: test recording of method `{}`, expected the script policy",
            e.id, e.method
        )));
    }
    let cal = Dataset::load_dir(
        data_dir,
        &LoadOptions {
            name_prefixes: vec!["calibration_".into()],
            splits: vec![Split::Calibration],
            max_per_split: cfg.max_calibration,
            threads: cfg.threads,
        },
    )?;
    if cal.is_empty() {
        return Err(ForecastError::Input(format!(
            "no calibration recordings (calibration_*.mcap) in {}",
            data_dir.display()
        )));
    }
    bar.status(&format!(
        "forecasting {} test and {} calibration episodes with {} VT + {} V models",
        test.len(),
        cal.len(),
        models.vt.len(),
        models.v.len()
    ));
    let pool = vtlift_models::pool(cfg.threads).map_err(|e| ForecastError::Input(e.to_string()))?;
    let scores = pool.install(|| score_all(&models, &test, &cal, cfg))?;
    bar.finish();
    let report = ForecastReport::new(&models, &scores, cfg, test_dir, data_dir);
    write_outputs(&report, out_dir)?;
    Ok(report)
}
