//! Actor directories: `actor.safetensors` (+ `value`/`target_value` for WM-RL) and the
//! `actor.json` sidecar, written last and atomically; fingerprints that tie an actor to its
//! world model and to its BC initialisation.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use vtlift_learning::ParamStore;

use super::learner::{BcLog, ImaginedEval, RlLog};
use super::{io_err, ImaginationConfig, ImaginationError, Result};
use crate::nets::WmActor;
use crate::world_model::{load_world_model, LoadedWorldModel, Modality};

/// The actor's parameters and action-range buffers.
pub const ACTOR_FILE: &str = "actor.safetensors";
/// WM-RL's value network.
pub const VALUE_FILE: &str = "value.safetensors";
/// WM-RL's EMA target value.
pub const TARGET_FILE: &str = "target_value.safetensors";
/// The sidecar (written last: a directory without it is incomplete).
pub const SIDECAR: &str = "actor.json";
/// `format` of the sidecar and of the checkpoints' metadata.
pub const FORMAT: &str = "vtlift-wm-actor/1";

/// Which stage produced an actor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Stage {
    /// Predictive behaviour cloning (WM-BC).
    Bc,
    /// Imagined policy improvement from WM-BC (WM-RL).
    Rl,
}

impl Stage {
    /// `"bc"` or `"rl"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Stage::Bc => "bc",
            Stage::Rl => "rl",
        }
    }

    /// Parses `"bc"` / `"rl"`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "bc" => Some(Stage::Bc),
            "rl" => Some(Stage::Rl),
            _ => None,
        }
    }
}

/// The directory name of an actor: `wm-<stage>-<modality>-s<seed>` (e.g. `wm-rl-vt-s0`).
pub fn method_dir_name(stage: Stage, modality: Modality, seed: u64) -> String {
    format!("wm-{}-{}-s{seed}", stage.as_str(), modality.name())
}

/// How a sidecar names its frozen world model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorldModelRef {
    /// The world model's directory name when it sits next to the actor directory (same
    /// parent), e.g. `wm-vt-s0`; preferred when resolving, so a models directory moves whole.
    pub dir_name: Option<String>,
    /// Its absolute path at training time.
    pub path: String,
    /// [`fingerprint_file`] of its `model.safetensors`.
    pub fingerprint: String,
    /// Its modality.
    pub modality: Modality,
    /// Its training seed.
    pub seed: u64,
    /// Its sidecar's training-data hash.
    pub data_hash: String,
}

/// The training data of an actor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DataRef {
    /// The recordings' directory (or `in-memory`).
    pub dir: String,
    /// Hash of the training episodes' contents.
    pub hash: String,
    /// Training episodes.
    pub train_episodes: usize,
    /// Encoded starts.
    pub starts: usize,
}

/// Everything about an actor except its tensors (`actor.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActorSidecar {
    /// Always [`FORMAT`].
    pub format: String,
    /// The directory / method name (`wm-rl-vt-s0`).
    pub method: String,
    /// BC or RL.
    pub stage: Stage,
    /// The world model's modality.
    pub modality: Modality,
    /// Seed of the actor run (initialisation and batches).
    pub seed: u64,
    /// Threads the run used.
    pub threads: usize,
    /// Hyper-parameters.
    pub config: ImaginationConfig,
    /// The frozen world model.
    pub world_model: WorldModelRef,
    /// The training data.
    pub data: DataRef,
    /// Training-action range `[low, high]` of (a₂, a₆).
    pub action_low: [f32; 2],
    /// See `action_low`.
    pub action_high: [f32; 2],
    /// Dims of the 7-dim action the actor writes (always [2, 6]).
    pub action_dims: [usize; 2],
    /// [`fingerprint_params`] of the saved actor.
    pub actor_fingerprint: String,
    /// For WM-RL: the BC directory it started from.
    pub bc_dir: Option<String>,
    /// For WM-RL: the BC actor's fingerprint, equal to `init_fingerprint`.
    pub bc_fingerprint: Option<String>,
    /// For WM-RL: the fingerprint of the actor before the first RL update.
    pub init_fingerprint: Option<String>,
    /// BC logging windows (of this actor, or of its BC initialisation).
    pub bc_curve: Vec<BcLog>,
    /// RL logging windows (empty for WM-BC).
    pub rl_curve: Vec<RlLog>,
    /// Imagined outcome (no bootstrap) of the BC actor on every start.
    pub eval_bc: Option<ImaginedEval>,
    /// Imagined outcome of the RL actor on every start.
    pub eval_rl: Option<ImaginedEval>,
    /// Parameter counts (`actor`, and `value`, `target_value` for RL).
    pub param_counts: BTreeMap<String, usize>,
    /// Wall time of this stage, encoding included (s; in `actor.timing.json`, see
    /// [`crate::sidecar`]).
    #[serde(default)]
    pub wall_s: f64,
    /// Mean wall time of one update (s; in `actor.timing.json`).
    #[serde(default)]
    pub mean_update_s: f64,
}

/// An actor read back from its directory.
#[derive(Clone, Debug)]
pub struct LoadedActor {
    /// The network.
    pub actor: WmActor,
    /// Its parameters and action range.
    pub ps: ParamStore,
    /// The sidecar.
    pub sidecar: ActorSidecar,
    /// The directory.
    pub dir: PathBuf,
    /// The weights file read.
    pub checkpoint: PathBuf,
}

fn fnv1a(h: &mut u64, bytes: &[u8]) {
    for &b in bytes {
        *h ^= b as u64;
        *h = h.wrapping_mul(0x0000_0100_0000_01B3);
    }
}

/// FNV-1a (64-bit, 16 hex digits) of a file's bytes.
pub fn fingerprint_file(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    fnv1a(&mut h, &bytes);
    Ok(format!("{h:016x}"))
}

/// FNV-1a of every parameter and buffer of a store (names, shapes and f32 bits, in
/// registration order): equal fingerprints mean bitwise-equal weights.
pub fn fingerprint_params(ps: &ParamStore) -> String {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for (name, t) in ps.named_tensors() {
        fnv1a(&mut h, name.as_bytes());
        for &d in t.shape() {
            fnv1a(&mut h, &(d as u64).to_le_bytes());
        }
        for v in t.data() {
            fnv1a(&mut h, &v.to_bits().to_le_bytes());
        }
    }
    format!("{h:016x}")
}

fn bad(path: &Path, reason: impl Into<String>) -> ImaginationError {
    ImaginationError::Checkpoint {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// Writes an actor directory: removes a stale sidecar, saves every `(file, store)` of
/// `tensors` (atomically; one metadata key so the bytes are reproducible), then the sidecar.
pub fn save_actor_dir(
    dir: &Path,
    sidecar: &ActorSidecar,
    tensors: &[(&str, &ParamStore)],
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let side = dir.join(SIDECAR);
    match std::fs::remove_file(&side) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io_err(&side)(e)),
        _ => {}
    }
    for (file, ps) in tensors {
        let meta = BTreeMap::from([(
            "vtlift".to_string(),
            serde_json::json!({"format": FORMAT, "method": sidecar.method, "file": file})
                .to_string(),
        )]);
        ps.save(dir.join(file), &meta)?;
    }
    Ok(crate::sidecar::write_sidecar(&side, sidecar)?)
}

/// Reads an actor directory's sidecar, strictly (present, of this format).
pub fn read_actor_sidecar(dir: &Path) -> Result<ActorSidecar> {
    let side = dir.join(SIDECAR);
    if !side.is_file() {
        return Err(bad(
            &side,
            "cannot read the sidecar (missing); is the run complete?",
        ));
    }
    let value = crate::sidecar::read_sidecar(&side)?;
    if value.get("format").and_then(|f| f.as_str()) != Some(FORMAT) {
        return Err(bad(&side, format!("`format` is not \"{FORMAT}\"")));
    }
    serde_json::from_value(value).map_err(|e| bad(&side, e.to_string()))
}

/// Reads an actor directory (sidecar and `actor.safetensors`, strictly).
pub fn load_actor_dir(dir: &Path) -> Result<LoadedActor> {
    let sidecar = read_actor_sidecar(dir)?;
    let (actor, mut ps) = WmActor::new(0);
    ps.load(dir.join(ACTOR_FILE))?;
    Ok(LoadedActor {
        actor,
        ps,
        sidecar,
        dir: dir.to_path_buf(),
        checkpoint: dir.join(ACTOR_FILE),
    })
}

impl WorldModelRef {
    /// Describes the world model in `wm_dir` for an actor written to `actor_dir`.
    pub fn describe(wm_dir: &Path, loaded: &LoadedWorldModel, actor_dir: &Path) -> Result<Self> {
        let wm_abs = std::fs::canonicalize(wm_dir).map_err(io_err(wm_dir))?;
        let actor_parent = actor_dir
            .parent()
            .map(|p| {
                if p.as_os_str().is_empty() {
                    Path::new(".")
                } else {
                    p
                }
            })
            .and_then(|p| std::fs::canonicalize(p).ok());
        let dir_name = match (wm_abs.parent(), actor_parent) {
            (Some(a), Some(b)) if a == b => wm_abs.file_name().map(|n| n.to_string_lossy().into()),
            _ => None,
        };
        Ok(Self {
            dir_name,
            fingerprint: fingerprint_file(&loaded.dir.join(&loaded.sidecar.checkpoint))?,
            path: wm_abs.display().to_string(),
            modality: loaded.sidecar.modality,
            seed: loaded.sidecar.seed,
            data_hash: loaded.sidecar.data.hash.clone(),
        })
    }

    /// Loads the world model an actor in `actor_dir` names: `../<dir_name>` when present,
    /// else the recorded path; its checkpoint fingerprint must match.
    pub fn load(&self, actor_dir: &Path) -> Result<LoadedWorldModel> {
        let sibling = self
            .dir_name
            .as_ref()
            .and_then(|n| actor_dir.parent().map(|p| p.join(n)))
            .filter(|p| p.is_dir());
        let dir = sibling.unwrap_or_else(|| PathBuf::from(&self.path));
        let loaded = load_world_model(&dir)?;
        let fp = fingerprint_file(&loaded.dir.join(&loaded.sidecar.checkpoint))?;
        if fp != self.fingerprint {
            return Err(bad(
                &dir,
                format!(
                    "world-model checkpoint fingerprint {fp} differs from the actor's {} \
                     (retrained since?)",
                    self.fingerprint
                ),
            ));
        }
        if loaded.sidecar.modality != self.modality {
            return Err(bad(&dir, "world-model modality differs from the actor's"));
        }
        Ok(loaded)
    }
}
