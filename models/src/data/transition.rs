//! Intervention-window transitions for behaviour cloning and IQL.

use serde::{Deserialize, Serialize};
use vtlift_learning::{ImageBatch, Tensor};
use vtlift_sim::protocol::{CONTROL_DIMS, CONTROL_END, TAKEOVER};

use super::load::Dataset;
use super::{DataError, Result};
use crate::nets::{HISTORY, IMG_C, IMG_HW, POLICY_ACT, PROP, TACT};

/// One transition `obs_t → (a₂, a₆)_t → obs_{t+1}` of episode `episode`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TransitionRef {
    /// Episode index in the [`Dataset`].
    pub episode: usize,
    /// Action index t.
    pub t: usize,
}

/// Which transitions [`transitions`] lists.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TransitionSpec {
    /// First action index (default 44, the takeover).
    pub start: usize,
    /// One past the last action index (default 135, the end of the intervention).
    pub end: usize,
    /// Distance between listed transitions (default 1).
    pub stride: usize,
    /// Front padding of the histories: frames before this index repeat it (default 0;
    /// 42 reproduces what a policy saw, whose history starts at its first query).
    pub history_first: usize,
}

impl Default for TransitionSpec {
    fn default() -> Self {
        Self {
            start: TAKEOVER,
            end: CONTROL_END,
            stride: 1,
            history_first: 0,
        }
    }
}

/// Every transition of the listed episodes, episode by episode, t ascending.
pub fn transitions(ds: &Dataset, episodes: &[usize], spec: &TransitionSpec) -> Vec<TransitionRef> {
    episodes
        .iter()
        .flat_map(|&e| {
            let n = ds.episodes[e].n_actions();
            (spec.start..spec.end.min(n))
                .step_by(spec.stride.max(1))
                .map(move |t| TransitionRef { episode: e, t })
        })
        .collect()
}

/// A batch of B transitions.
#[derive(Clone, Debug)]
pub struct TransitionBatch {
    /// The transitions, in batch order.
    pub refs: Vec<TransitionRef>,
    /// Histories at t, `[B, 9, 64, 64]` u8.
    pub rgb: ImageBatch,
    /// Tactile histories at t, `[B, 3, 6]` (N).
    pub tactile: Tensor,
    /// Proprioception histories at t, `[B, 3, 9]`.
    pub proprio: Tensor,
    /// Executed controlled dims `(a₂, a₆)` of `actions[t]`, `[B, 2]`.
    pub action: Tensor,
    /// The full executed action `actions[t]`, `[B, 7]`.
    pub action7: Tensor,
    /// Histories at t + 1, `[B, 9, 64, 64]`.
    pub next_rgb: ImageBatch,
    /// Tactile histories at t + 1, `[B, 3, 6]`.
    pub next_tactile: Tensor,
    /// Proprioception histories at t + 1, `[B, 3, 9]`.
    pub next_proprio: Tensor,
    /// Recorded next-state height `obs[t+1].height`, `[B]` (m).
    pub next_height: Tensor,
    /// Recorded interval peaks of action t, `obs[t+1].substep_normal_peak`, `[B, 2]` (N).
    pub next_peak: Tensor,
    /// 1 where t + 1 is the end of the spec's window (the intervention boundary: no
    /// bootstrap), else 0; `[B]`.
    pub last: Tensor,
}

impl TransitionBatch {
    /// Assembles `refs` of `ds` under `spec` (its `history_first` and `end`).
    pub fn build(ds: &Dataset, refs: &[TransitionRef], spec: &TransitionSpec) -> Result<Self> {
        let b = refs.len();
        if b == 0 {
            return Err(DataError::Empty("a batch of no transitions".into()));
        }
        let hist = IMG_C * IMG_HW * IMG_HW;
        let mut rgb = [vec![0u8; b * hist], vec![0u8; b * hist]];
        let mut tac = [
            vec![0.0f32; b * HISTORY * TACT],
            vec![0.0f32; b * HISTORY * TACT],
        ];
        let mut prop = [
            vec![0.0f32; b * HISTORY * PROP],
            vec![0.0f32; b * HISTORY * PROP],
        ];
        let mut action = Vec::with_capacity(b * POLICY_ACT);
        let mut action7 = Vec::with_capacity(b * 7);
        let (mut height, mut peak, mut last) = (Vec::new(), Vec::new(), Vec::new());
        for (j, r) in refs.iter().enumerate() {
            let e = ds
                .episodes
                .get(r.episode)
                .ok_or_else(|| DataError::Request(format!("transition episode {}", r.episode)))?;
            if r.t + 1 > e.n_actions() || r.t < spec.history_first {
                return Err(DataError::Request(format!(
                    "{}: transition at t = {} outside {}..{}",
                    e.id,
                    r.t,
                    spec.history_first,
                    e.n_actions()
                )));
            }
            for s in 0..2 {
                e.write_history(
                    r.t + s,
                    spec.history_first,
                    &mut rgb[s][j * hist..(j + 1) * hist],
                    &mut tac[s][j * HISTORY * TACT..(j + 1) * HISTORY * TACT],
                    &mut prop[s][j * HISTORY * PROP..(j + 1) * HISTORY * PROP],
                );
            }
            let a = e.action(r.t);
            action.extend(CONTROL_DIMS.iter().map(|&d| a[d]));
            action7.extend_from_slice(a);
            height.push(e.height[r.t + 1]);
            peak.extend_from_slice(&e.peak[2 * (r.t + 1)..2 * (r.t + 2)]);
            last.push((r.t + 1 == spec.end) as u8 as f32);
        }
        let [rgb_t, rgb_n] = rgb;
        let [tac_t, tac_n] = tac;
        let [prop_t, prop_n] = prop;
        let img = [b, IMG_C, IMG_HW, IMG_HW];
        Ok(TransitionBatch {
            refs: refs.to_vec(),
            rgb: ImageBatch::new(img, rgb_t)?,
            tactile: Tensor::new(&[b, HISTORY, TACT], tac_t)?,
            proprio: Tensor::new(&[b, HISTORY, PROP], prop_t)?,
            action: Tensor::new(&[b, POLICY_ACT], action)?,
            action7: Tensor::new(&[b, 7], action7)?,
            next_rgb: ImageBatch::new(img, rgb_n)?,
            next_tactile: Tensor::new(&[b, HISTORY, TACT], tac_n)?,
            next_proprio: Tensor::new(&[b, HISTORY, PROP], prop_n)?,
            next_height: Tensor::new(&[b], height)?,
            next_peak: Tensor::new(&[b, 2], peak)?,
            last: Tensor::new(&[b], last)?,
        })
    }
}
