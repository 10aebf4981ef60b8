//! The reactive learners' view of the shared dataset ([`crate::data`]): intervention-window
//! transitions with the study's reward, the training statistics and action range, and
//! batch assembly.
//!
//! * Episodes: the `train` and `val` splits of `DIR/*.mcap` (by `condition.split`; file
//!   names starting `train`/`val` are pre-selected so calibration files are not read).
//! * Observation at action index t: frames t−2, t−1, t (oldest first), as
//!   [`crate::data::Episode::write_history`] writes them: RGB `[9, 64, 64]` u8, channel
//!   `3k + c` = colour c of frame k, row 0 on top; tactile `[3, 6]` (N) and proprioception
//!   `[3, 9]` raw (the encoders normalise them with their buffers). [`stack_frames`] builds
//!   the same layout from a policy's history.
//! * Transitions t = [`WINDOW_START`]..[`WINDOW_END`] (44..=134, 91 per episode): action
//!   `(a₂, a₆)` of `actions[t]`, next observation at t + 1, reward Eq. (5) on the recorded
//!   `obs[t+1].height` and `obs[t+1].substep_normal_peak`, bootstrap 0 at t = 134 (the
//!   intervention boundary) and 1 elsewhere.
//! * Statistics (training episodes only): tactile and proprioception mean/std of
//!   [`NormStats::from_training`] (every observation of the training episodes, population
//!   std ≥ 1e-3), and the per-dimension min/max of the training actions (the action range,
//!   which must be finite, non-degenerate and inside [−1, 1]).

use std::path::Path;

use serde::{Deserialize, Serialize};
use vtlift_learning::{ImageBatch, Tensor};
use vtlift_sim::env::IMAGE_BYTES;
use vtlift_sim::episode::Trajectory;

use super::reward::eq5_reward;
use super::{ReactiveError, Result};
use crate::data::{
    transitions, Dataset, Episode, LoadOptions, NormStats, Split, TransitionBatch, TransitionRef,
    TransitionSpec,
};
use crate::nets::{HISTORY, IMG_C, IMG_HW, POLICY_ACT, PROP, TACT};

/// First intervention action (the common takeover).
pub const WINDOW_START: usize = vtlift_sim::protocol::TAKEOVER;
/// One past the last intervention action.
pub const WINDOW_END: usize = vtlift_sim::protocol::CONTROL_END;
/// Oldest frame of the first intervention history.
pub const FIRST_FRAME: usize = WINDOW_START - (HISTORY - 1);
/// Next observation of the last transition.
pub const LAST_FRAME: usize = WINDOW_END;
const PIXELS: usize = IMG_HW * IMG_HW;

impl From<crate::data::DataError> for ReactiveError {
    fn from(e: crate::data::DataError) -> Self {
        ReactiveError::Data(e.to_string())
    }
}

/// Normalisation statistics and action range, from training episodes only.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Tactile mean per dimension (N).
    pub tactile_mean: Vec<f32>,
    /// Tactile std per dimension (N, ≥ 1e-3).
    pub tactile_std: Vec<f32>,
    /// Proprioception mean per dimension.
    pub proprio_mean: Vec<f32>,
    /// Proprioception std per dimension (≥ 1e-3).
    pub proprio_std: Vec<f32>,
    /// Training-action minimum of (a₂, a₆).
    pub action_low: Vec<f32>,
    /// Training-action maximum of (a₂, a₆).
    pub action_high: Vec<f32>,
}

/// One intervention-window transition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    /// Episode index in [`ReactiveData::dataset`].
    pub episode: usize,
    /// Action index t (44..=134).
    pub t: usize,
    /// Executed `(a₂, a₆)`.
    pub action: [f32; 2],
    /// Eq. (5) on the recorded next state.
    pub reward: f32,
    /// 0 for the last intervention transition, else 1.
    pub bootstrap: f32,
}

/// An observation batch as the reactive networks take it.
#[derive(Clone, Debug)]
pub struct ObsBatch {
    /// `[N, 9, 64, 64]` u8.
    pub rgb: ImageBatch,
    /// `[N, 3, 6]` raw tactile (N).
    pub tactile: Tensor,
    /// `[N, 3, 9]` raw proprioception.
    pub proprio: Tensor,
}

/// The network input of one observation history: `frames` oldest first, each
/// `(rgb 64×64×3 HWC with row 0 on top, tactile, proprio)`, in the layout of the training
/// windows. Returns a batch of one.
pub fn stack_frames(frames: &[(&[u8], &[f64; 6], &[f64; 9])]) -> Result<ObsBatch> {
    if frames.len() != HISTORY {
        return Err(ReactiveError::Data(format!(
            "a history has {HISTORY} frames, got {}",
            frames.len()
        )));
    }
    let mut rgb = vec![0u8; IMG_C * PIXELS];
    let mut tactile = Vec::with_capacity(HISTORY * TACT);
    let mut proprio = Vec::with_capacity(HISTORY * PROP);
    for (k, (img, tac, pro)) in frames.iter().enumerate() {
        if img.len() != IMAGE_BYTES {
            return Err(ReactiveError::Data(format!(
                "frame {k}: image of {} bytes, expected {IMAGE_BYTES}",
                img.len()
            )));
        }
        let planes = &mut rgb[k * 3 * PIXELS..(k + 1) * 3 * PIXELS];
        for (p, px) in img.chunks_exact(3).enumerate() {
            for c in 0..3 {
                planes[c * PIXELS + p] = px[c];
            }
        }
        tactile.extend(tac.iter().map(|&v| v as f32));
        proprio.extend(pro.iter().map(|&v| v as f32));
    }
    Ok(ObsBatch {
        rgb: ImageBatch::new([1, IMG_C, IMG_HW, IMG_HW], rgb)?,
        tactile: Tensor::new(&[1, HISTORY, TACT], tactile)?,
        proprio: Tensor::new(&[1, HISTORY, PROP], proprio)?,
    })
}

/// Training and validation transitions over a [`Dataset`], with their statistics.
#[derive(Clone, Debug)]
pub struct ReactiveData {
    /// The train and val episodes.
    pub dataset: Dataset,
    /// Episode indices of the training split.
    pub train_episodes: Vec<usize>,
    /// Episode indices of the validation split.
    pub val_episodes: Vec<usize>,
    /// Training transitions (episode order, then t).
    pub train: Vec<Transition>,
    /// Validation transitions.
    pub val: Vec<Transition>,
    /// Statistics of the training episodes.
    pub stats: Stats,
    /// [`Dataset::hash_of`] the training then validation episodes (content hashes).
    pub data_hash: String,
    /// Where the data came from (the directory, or `in-memory`).
    pub source: String,
}

fn transitions_of(ds: &Dataset, episodes: &[usize]) -> Result<Vec<Transition>> {
    transitions(ds, episodes, &TransitionSpec::default())
        .into_iter()
        .map(|TransitionRef { episode, t }| {
            let e = &ds.episodes[episode];
            let a = e.action(t);
            let u = [a[2], a[6]];
            let h = e.height[t + 1] as f64;
            let p = [e.peak[2 * (t + 1)] as f64, e.peak[2 * (t + 1) + 1] as f64];
            let r = eq5_reward(h, p, [u[0] as f64, u[1] as f64]);
            if !r.is_finite() {
                return Err(ReactiveError::Data(format!(
                    "{}: non-finite reward at t = {t}",
                    e.id
                )));
            }
            Ok(Transition {
                episode,
                t,
                action: u,
                reward: r as f32,
                bootstrap: if t + 1 == WINDOW_END { 0.0 } else { 1.0 },
            })
        })
        .collect()
}

impl ReactiveData {
    /// Loads the `train` and `val` recordings of `dir` (in parallel on the current rayon
    /// pool).
    pub fn load(dir: &Path) -> Result<Self> {
        let opts = LoadOptions {
            name_prefixes: vec!["train".into(), "val".into()],
            splits: vec![Split::Train, Split::Val],
            ..LoadOptions::default()
        };
        let mut data = Self::from_dataset(Dataset::load_dir(dir, &opts)?)?;
        data.source = dir.display().to_string();
        Ok(data)
    }

    /// Builds the data from recorded trajectories (`train` and `val` splits; others ignored).
    pub fn from_trajectories(trajs: &[Trajectory]) -> Result<Self> {
        let episodes = trajs
            .iter()
            .filter(|t| matches!(t.condition.split.as_str(), "train" | "val"))
            .map(|t| Episode::from_trajectory(t, &t.condition.episode_id))
            .collect::<std::result::Result<Vec<_>, _>>()?;
        Self::from_dataset(Dataset::from_episodes(episodes))
    }

    /// Builds the data from a loaded dataset (its train and val episodes).
    pub fn from_dataset(dataset: Dataset) -> Result<Self> {
        let train_episodes = dataset.indices(Split::Train);
        let val_episodes = dataset.indices(Split::Val);
        for e in train_episodes.iter().chain(&val_episodes) {
            let ep = &dataset.episodes[*e];
            if ep.n_actions() < WINDOW_END {
                return Err(ReactiveError::Data(format!(
                    "{}: {} actions, the intervention window needs {WINDOW_END}",
                    ep.id,
                    ep.n_actions()
                )));
            }
        }
        let train = transitions_of(&dataset, &train_episodes)?;
        let val = transitions_of(&dataset, &val_episodes)?;
        if train.is_empty() || val.is_empty() {
            return Err(ReactiveError::Data(format!(
                "need train and val episodes, got {} and {}",
                train_episodes.len(),
                val_episodes.len()
            )));
        }
        let norm = NormStats::from_training(&dataset)?;
        let mut low = [f32::INFINITY; POLICY_ACT];
        let mut high = [f32::NEG_INFINITY; POLICY_ACT];
        for tr in &train {
            for j in 0..POLICY_ACT {
                low[j] = low[j].min(tr.action[j]);
                high[j] = high[j].max(tr.action[j]);
            }
        }
        for j in 0..POLICY_ACT {
            if !(low[j] >= -1.0 && high[j] <= 1.0 && high[j] - low[j] > 1e-6) {
                return Err(ReactiveError::Data(format!(
                    "training-action range of dim {j} is [{}, {}]: it must be finite, \
                     non-degenerate and inside [-1, 1]",
                    low[j], high[j]
                )));
            }
        }
        let all: Vec<usize> = train_episodes
            .iter()
            .chain(&val_episodes)
            .copied()
            .collect();
        Ok(Self {
            data_hash: dataset.hash_of(&all),
            source: "in-memory".into(),
            dataset,
            train_episodes,
            val_episodes,
            train,
            val,
            stats: Stats {
                tactile_mean: norm.tactile_mean.to_vec(),
                tactile_std: norm.tactile_std.to_vec(),
                proprio_mean: norm.proprio_mean.to_vec(),
                proprio_std: norm.proprio_std.to_vec(),
                action_low: low.to_vec(),
                action_high: high.to_vec(),
            },
        })
    }

    /// Number of training and validation episodes.
    pub fn episode_counts(&self) -> (usize, usize) {
        (self.train_episodes.len(), self.val_episodes.len())
    }

    /// The observation batch of `(episode, t)` pairs: frames t−2..=t of each.
    pub fn obs(&self, at: &[(usize, usize)]) -> Result<ObsBatch> {
        let n = at.len();
        let per = IMG_C * PIXELS;
        let mut rgb = vec![0u8; n * per];
        let mut tactile = vec![0f32; n * HISTORY * TACT];
        let mut proprio = vec![0f32; n * HISTORY * PROP];
        for (i, &(e, t)) in at.iter().enumerate() {
            let ep = self
                .dataset
                .episodes
                .get(e)
                .ok_or_else(|| ReactiveError::Data(format!("no episode {e}")))?;
            if !(FIRST_FRAME + HISTORY - 1..=LAST_FRAME.min(ep.n_obs() - 1)).contains(&t) {
                return Err(ReactiveError::Data(format!(
                    "{}: observation {t} is outside the intervention histories",
                    ep.id
                )));
            }
            ep.write_history(
                t,
                0,
                &mut rgb[i * per..(i + 1) * per],
                &mut tactile[i * HISTORY * TACT..(i + 1) * HISTORY * TACT],
                &mut proprio[i * HISTORY * PROP..(i + 1) * HISTORY * PROP],
            );
        }
        Ok(ObsBatch {
            rgb: ImageBatch::new([n, IMG_C, IMG_HW, IMG_HW], rgb)?,
            tactile: Tensor::new(&[n, HISTORY, TACT], tactile)?,
            proprio: Tensor::new(&[n, HISTORY, PROP], proprio)?,
        })
    }

    /// The raw actions `[N, 2]` of `set[idx]`.
    pub fn actions(set: &[Transition], idx: &[usize]) -> Result<Tensor> {
        Ok(Tensor::new(
            &[idx.len(), POLICY_ACT],
            idx.iter().flat_map(|&i| set[i].action).collect(),
        )?)
    }

    /// The IQL batch of `set[idx]` ([`TransitionBatch::build`]): observations, next
    /// observations, raw actions, rewards and bootstrap masks.
    pub fn iql_batch(
        &self,
        set: &[Transition],
        idx: &[usize],
    ) -> Result<super::IqlBatch<ObsBatch>> {
        let refs: Vec<TransitionRef> = idx
            .iter()
            .map(|&i| TransitionRef {
                episode: set[i].episode,
                t: set[i].t,
            })
            .collect();
        let b = TransitionBatch::build(&self.dataset, &refs, &TransitionSpec::default())?;
        let n = idx.len();
        Ok(super::IqlBatch {
            obs: ObsBatch {
                rgb: b.rgb,
                tactile: b.tactile,
                proprio: b.proprio,
            },
            next_obs: ObsBatch {
                rgb: b.next_rgb,
                tactile: b.next_tactile,
                proprio: b.next_proprio,
            },
            action: b.action,
            reward: Tensor::new(&[n], idx.iter().map(|&i| set[i].reward).collect())?,
            bootstrap: Tensor::from_fn(&[n], |i| 1.0 - b.last.data()[i]),
        })
    }
}
