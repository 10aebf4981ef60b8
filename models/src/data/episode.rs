//! One recording as compact per-episode arrays.

use serde::{Deserialize, Serialize};
use vtlift_sim::condition::Condition;
use vtlift_sim::env::{IMAGE_BYTES, IMAGE_SIZE};
use vtlift_sim::episode::Trajectory;

use super::{DataError, Result};
use crate::nets::{HISTORY, PROP, TACT, WM_ACT};

/// Side of the RGB target image (pixels).
pub const RGB16: usize = 16;
/// Floats of one RGB target image (3 × 16 × 16).
pub const RGB16_BYTES: usize = 3 * RGB16 * RGB16;
const PIXELS: usize = IMAGE_SIZE * IMAGE_SIZE;
const POOL: usize = IMAGE_SIZE / RGB16;

/// The split of an episode (`condition.split`).
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    /// Training episodes (the only source of normalisation statistics).
    Train,
    /// Validation episodes (checkpoint selection).
    Val,
    /// Calibration episodes (split-conformal radii).
    Calibration,
    /// Test episodes.
    Test,
    /// Any other label.
    Other(String),
}

impl Split {
    /// The split of a condition's label (`train`, `val`, `calibration`, `test`, …).
    pub fn parse(label: &str) -> Split {
        match label {
            "train" => Split::Train,
            "val" | "validation" => Split::Val,
            "calibration" => Split::Calibration,
            "test" => Split::Test,
            other => Split::Other(other.to_string()),
        }
    }
}

/// One episode as f32 arrays (see the [module docs](super) for shapes and units).
///
/// `T` = number of observations (151 for protocol episodes), `T − 1` actions.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode {
    /// Episode id (e.g. `train_0000`).
    pub id: String,
    /// Split from `condition.split`.
    pub split: Split,
    /// The condition the episode ran on.
    pub condition: Condition,
    /// The method that produced it (`script`, `ffb`, …).
    pub method: String,
    /// `[T, 3, 64, 64]` u8, channel-first, row 0 on top.
    pub rgb: Vec<u8>,
    /// `[T, 3, 16, 16]` in [0, 1]: the image area-pooled 4 × 4, / 255.
    pub rgb16: Vec<f32>,
    /// `[T, 6]` tactile `[F1_n, F1_t1, F1_t2, F2_n, F2_t1, F2_t2]` (N).
    pub tactile: Vec<f32>,
    /// `[T, 9]` grip-site position (m), hand quaternion xyzw, finger positions (m).
    pub proprio: Vec<f32>,
    /// `[T]` box height relative to reset (m). Privileged: a training target only.
    pub height: Vec<f32>,
    /// `[T]` table support flag (0/1).
    pub support: Vec<f32>,
    /// `[T, 2]` per-finger contact flags (0/1).
    pub contact: Vec<f32>,
    /// `[T, 2]` per-finger maximum normal force over the preceding action's substeps (N).
    pub peak: Vec<f32>,
    /// `[T]` native (robosuite Lift shaped) reward of the preceding action (0 at i = 0).
    pub reward: Vec<f32>,
    /// `[T − 1, 7]` executed actions (dx, dy, dz, dax, day, daz, gripper rate).
    pub actions: Vec<f32>,
    /// FNV-1a hash of every array above (the data hash of checkpoints).
    pub hash: u64,
}

fn fnv(h: &mut u64, bytes: &[u8]) {
    for &b in bytes {
        *h ^= b as u64;
        *h = h.wrapping_mul(0x0000_0100_0000_01B3);
    }
}

impl Episode {
    /// Converts a recorded trajectory; `origin` names it in errors. Every observation must
    /// carry an image and every value must be finite.
    pub fn from_trajectory(traj: &Trajectory, origin: &str) -> Result<Episode> {
        let invalid = |reason: String| DataError::Invalid {
            origin: origin.to_string(),
            reason,
        };
        let n = traj.observations.len();
        if n < 2 || traj.actions.len() != n - 1 {
            return Err(invalid(format!(
                "{n} observations and {} actions (need T ≥ 2 observations and T − 1 actions)",
                traj.actions.len()
            )));
        }
        let mut ep = Episode {
            id: traj.condition.episode_id.clone(),
            split: Split::parse(&traj.condition.split),
            condition: traj.condition.clone(),
            method: traj.method.clone(),
            rgb: Vec::with_capacity(n * IMAGE_BYTES),
            rgb16: Vec::with_capacity(n * RGB16_BYTES),
            tactile: Vec::with_capacity(n * TACT),
            proprio: Vec::with_capacity(n * PROP),
            height: Vec::with_capacity(n),
            support: Vec::with_capacity(n),
            contact: Vec::with_capacity(2 * n),
            peak: Vec::with_capacity(2 * n),
            reward: Vec::with_capacity(n),
            actions: Vec::with_capacity((n - 1) * WM_ACT),
            hash: 0,
        };
        for (i, o) in traj.observations.iter().enumerate() {
            let rgb = o.rgb.as_deref().ok_or_else(|| {
                invalid(format!(
                    "observation {i} has no image (record rendered episodes)"
                ))
            })?;
            if rgb.len() != IMAGE_BYTES {
                return Err(invalid(format!(
                    "observation {i}: image of {} bytes, expected {IMAGE_BYTES}",
                    rgb.len()
                )));
            }
            let base = ep.rgb.len();
            ep.rgb.resize(base + IMAGE_BYTES, 0);
            for p in 0..PIXELS {
                for c in 0..3 {
                    ep.rgb[base + c * PIXELS + p] = rgb[3 * p + c];
                }
            }
            pool16(&ep.rgb[base..], &mut ep.rgb16);
            let finite = o
                .tactile
                .iter()
                .chain(&o.proprio)
                .chain(&o.substep_normal_peak);
            if finite.chain([&o.height, &o.reward]).any(|v| !v.is_finite()) {
                return Err(invalid(format!("observation {i} has a non-finite value")));
            }
            ep.tactile.extend(o.tactile.iter().map(|&v| v as f32));
            ep.proprio.extend(o.proprio.iter().map(|&v| v as f32));
            ep.height.push(o.height as f32);
            ep.support.push(o.support as u8 as f32);
            ep.contact.extend(o.contact.iter().map(|&c| c as u8 as f32));
            ep.peak
                .extend(o.substep_normal_peak.iter().map(|&v| v as f32));
            ep.reward.push(o.reward as f32);
        }
        for (t, a) in traj.actions.iter().enumerate() {
            if a.iter().any(|v| !v.is_finite()) {
                return Err(invalid(format!("action {t} is not finite")));
            }
            ep.actions.extend(a.iter().map(|&v| v as f32));
        }
        ep.hash = ep.content_hash();
        Ok(ep)
    }

    /// FNV-1a over the id and every array (f32 little-endian, RGB bytes).
    pub fn content_hash(&self) -> u64 {
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        fnv(&mut h, self.id.as_bytes());
        fnv(&mut h, &self.rgb);
        for arr in [
            &self.tactile,
            &self.proprio,
            &self.height,
            &self.support,
            &self.contact,
            &self.peak,
            &self.reward,
            &self.actions,
        ] {
            for v in arr.iter() {
                fnv(&mut h, &v.to_le_bytes());
            }
        }
        h
    }

    /// Number of observations T.
    pub fn n_obs(&self) -> usize {
        self.height.len()
    }

    /// Number of actions T − 1.
    pub fn n_actions(&self) -> usize {
        self.actions.len() / WM_ACT
    }

    /// Image of observation `i`, `[3, 64, 64]` u8.
    pub fn frame(&self, i: usize) -> &[u8] {
        &self.rgb[i * IMAGE_BYTES..(i + 1) * IMAGE_BYTES]
    }

    /// Tactile reading of observation `i` (N).
    pub fn tactile_at(&self, i: usize) -> &[f32] {
        &self.tactile[i * TACT..(i + 1) * TACT]
    }

    /// Proprioception of observation `i`.
    pub fn proprio_at(&self, i: usize) -> &[f32] {
        &self.proprio[i * PROP..(i + 1) * PROP]
    }

    /// Executed action `t` (7 dims).
    pub fn action(&self, t: usize) -> &[f32] {
        &self.actions[t * WM_ACT..(t + 1) * WM_ACT]
    }

    /// Writes the observation history at `t` (see [`history_indices`]) into `rgb`
    /// (`[9, 64, 64]`, channel `3k + c` = colour c of frame k, oldest first), `tactile`
    /// (`[3, 6]`) and `proprio` (`[3, 9]`).
    pub fn write_history(
        &self,
        t: usize,
        first: usize,
        rgb: &mut [u8],
        tactile: &mut [f32],
        proprio: &mut [f32],
    ) {
        for (k, i) in history_indices(t, first).into_iter().enumerate() {
            rgb[k * IMAGE_BYTES..(k + 1) * IMAGE_BYTES].copy_from_slice(self.frame(i));
            tactile[k * TACT..(k + 1) * TACT].copy_from_slice(self.tactile_at(i));
            proprio[k * PROP..(k + 1) * PROP].copy_from_slice(self.proprio_at(i));
        }
    }
}

/// Observation indices of the history at `t`, oldest first: `t−2, t−1, t`, each clamped
/// to at least `first` (front padding by repeating the first frame, as the protocol's
/// history does; `first` = 0 for dataset windows, 42 to mimic a policy's first query at
/// t = 42). Requires `t ≥ first`.
pub fn history_indices(t: usize, first: usize) -> [usize; HISTORY] {
    std::array::from_fn(|k| (t + k + 1).saturating_sub(HISTORY).max(first))
}

/// Area-pools one CHW 64×64 image to 16×16 (mean of 4 × 4 blocks of `x / 255`).
fn pool16(chw: &[u8], out: &mut Vec<f32>) {
    for c in 0..3 {
        let plane = &chw[c * PIXELS..(c + 1) * PIXELS];
        for y in 0..RGB16 {
            for x in 0..RGB16 {
                let mut s = 0.0f32;
                for dy in 0..POOL {
                    for dx in 0..POOL {
                        s += plane[(POOL * y + dy) * IMAGE_SIZE + POOL * x + dx] as f32 / 255.0;
                    }
                }
                out.push(s / (POOL * POOL) as f32);
            }
        }
    }
}
