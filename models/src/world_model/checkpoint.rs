//! `model.safetensors` + `model.json`: saving and loading trained world models.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use vtlift_learning::ParamStore;

use super::config::{Modality, WmConfig};
use super::train::{EpochRecord, Trained};
use super::{Result, WmError};
use crate::data::NormStats;
use crate::nets::WorldModel;

/// File name of the parameters and normalisation buffers.
pub const CHECKPOINT: &str = "model.safetensors";
/// File name of the sidecar.
pub const SIDECAR: &str = "model.json";
/// `format` of the sidecar and of the checkpoint's metadata.
pub const FORMAT: &str = "vtlift-world-model";
/// Sidecar layout version.
pub const FORMAT_VERSION: u32 = 1;

/// Where the training data came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DataInfo {
    /// The recordings' directory.
    pub dir: String,
    /// Hash of the training and validation episodes' contents (FNV-1a, 16 hex digits).
    pub hash: String,
    /// Training episodes used.
    pub train_episodes: usize,
    /// Validation episodes used.
    pub val_episodes: usize,
    /// Training windows per epoch.
    pub train_windows: usize,
    /// Validation windows.
    pub val_windows: usize,
}

/// Everything about a trained world model except its tensors (`model.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WmSidecar {
    /// Always [`FORMAT`].
    pub format: String,
    /// [`FORMAT_VERSION`].
    pub version: u32,
    /// Visuotactile or vision only.
    pub modality: Modality,
    /// Training seed.
    pub seed: u64,
    /// Hyper-parameters.
    pub config: WmConfig,
    /// Normalisation statistics (also in the checkpoint's buffers).
    pub stats: NormStats,
    /// Training data.
    pub data: DataInfo,
    /// Parameter count (652,157).
    pub params: usize,
    /// Threads the run used (results are deterministic for a seed and thread count).
    pub threads: usize,
    /// Updates made.
    pub updates: usize,
    /// Epoch whose parameters were kept (1-based; 0 for a profiling run).
    pub best_epoch: usize,
    /// Its validation loss without the latent term.
    pub best_val_selection: f64,
    /// The validation curve.
    pub curve: Vec<EpochRecord>,
    /// Wall time of training (s; kept in `model.timing.json`, see [`crate::sidecar`]).
    #[serde(default)]
    pub wall_time_s: f64,
    /// Mean wall time of one update, batch assembly included (s; in `model.timing.json`).
    #[serde(default)]
    pub mean_update_s: f64,
    /// The checkpoint's file name, relative to the sidecar.
    pub checkpoint: String,
}

/// A world model read back from disk.
#[derive(Clone, Debug)]
pub struct LoadedWorldModel {
    /// The network (vision-only flag from the sidecar).
    pub wm: WorldModel,
    /// Its parameters and buffers.
    pub ps: ParamStore,
    /// The sidecar.
    pub sidecar: WmSidecar,
    /// The directory it was read from.
    pub dir: PathBuf,
    /// The checkpoint file's hash (for the provenance of policies built on it).
    pub checkpoint: vtlift_sim::provenance::FileHash,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> WmError + '_ {
    move |source| WmError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `out/model.safetensors` and then `out/model.json` (both atomically; a directory
/// without the sidecar is incomplete).
pub fn save_world_model(out: &Path, trained: &Trained) -> Result<()> {
    std::fs::create_dir_all(out).map_err(io(out))?;
    let meta = BTreeMap::from([
        ("format".to_string(), FORMAT.to_string()),
        (
            "modality".to_string(),
            trained.sidecar.modality.name().to_string(),
        ),
        ("seed".to_string(), trained.sidecar.seed.to_string()),
    ]);
    trained.ps.save(out.join(CHECKPOINT), &meta)?;
    Ok(crate::sidecar::write_sidecar(
        &out.join(SIDECAR),
        &trained.sidecar,
    )?)
}

/// Reads a world model from a directory holding `model.json` and its checkpoint (or from
/// the path of the sidecar itself). A missing, foreign or mis-shaped file is an error
/// naming it; nothing panics on bad input.
pub fn load_world_model(path: &Path) -> Result<LoadedWorldModel> {
    let sidecar_path = if path.is_dir() {
        path.join(SIDECAR)
    } else {
        path.to_path_buf()
    };
    let dir = sidecar_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    std::fs::metadata(&sidecar_path).map_err(io(&sidecar_path))?;
    let bad = |reason: String| WmError::Sidecar {
        path: sidecar_path.clone(),
        reason,
    };
    let value = crate::sidecar::read_sidecar(&sidecar_path)?;
    if value.get("format").and_then(|f| f.as_str()) != Some(FORMAT) {
        return Err(bad(format!("`format` is not \"{FORMAT}\"")));
    }
    let sidecar: WmSidecar = serde_json::from_value(value).map_err(|e| bad(e.to_string()))?;
    if sidecar.version != FORMAT_VERSION {
        return Err(bad(format!(
            "version {} (this build reads {FORMAT_VERSION})",
            sidecar.version
        )));
    }
    let checkpoint = vtlift_files::resolve_inside(&dir, &sidecar.checkpoint)
        .map_err(|e| bad(format!("`checkpoint`: {e}")))?;
    let (wm, mut ps) = WorldModel::new(0, sidecar.modality.vision_only());
    let meta = ps.load(&checkpoint)?;
    if meta.get("format").is_some_and(|f| f != FORMAT) {
        return Err(bad(format!(
            "checkpoint metadata format `{}`",
            meta["format"]
        )));
    }
    if let Some(m) = meta
        .get("modality")
        .filter(|m| *m != sidecar.modality.name())
    {
        return Err(bad(format!(
            "the sidecar says modality `{}` but {} says `{m}`",
            sidecar.modality.name(),
            checkpoint.display()
        )));
    }
    let checkpoint = crate::checkpoint_hash(&checkpoint)?;
    Ok(LoadedWorldModel {
        wm,
        ps,
        sidecar,
        dir,
        checkpoint,
    })
}
