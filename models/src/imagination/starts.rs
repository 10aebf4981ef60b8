//! Encoded starts: world-model latents of training histories with their recorded actions.

use vtlift_learning::{Graph, ImageBatch, Par, Tensor};

use super::{FrozenWorldModel, ImaginationConfig, ImaginationError, Result};
use crate::data::{DataError, Dataset};
use crate::nets::{HISTORY, IMG_C, IMG_HW, LATENT, POLICY_ACT, PROP, TACT};

/// The encoded starts of a set of episodes: row i is (episode, t) = `refs[i]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Starts {
    /// `(episode index in the dataset, action index t)` per row.
    pub refs: Vec<(usize, usize)>,
    /// `[S, 128]` latents of the histories at t (frames t−2, t−1, t).
    pub latents: Tensor,
    /// `[S, 2]` recorded controlled dims (a₂, a₆) of `actions[t]`.
    pub actions: Tensor,
    /// `[S]` 1 when the H-step rollout ends before the boundary (`t + H < boundary`), 0 when
    /// it reaches it (no bootstrap).
    pub bootstrap: Tensor,
}

/// Start indices of an episode with `n_actions` actions: `start, start + stride, …` up to
/// `min(n_actions, boundary) − horizon` (44, 46, …, 130 in the study).
pub fn start_indices(cfg: &ImaginationConfig, n_actions: usize) -> Vec<usize> {
    let terminal = n_actions.min(cfg.boundary);
    if terminal < cfg.start + cfg.horizon {
        return Vec::new();
    }
    (cfg.start..=terminal - cfg.horizon)
        .step_by(cfg.stride)
        .collect()
}

impl Starts {
    /// Number of starts S.
    pub fn len(&self) -> usize {
        self.refs.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.refs.is_empty()
    }

    /// Rows `idx` of the latents, `[B, 128]`.
    pub fn latents_of(&self, idx: &[usize]) -> Tensor {
        gather(&self.latents, idx, LATENT)
    }

    /// Rows `idx` of the recorded actions, `[B, 2]`.
    pub fn actions_of(&self, idx: &[usize]) -> Tensor {
        gather(&self.actions, idx, POLICY_ACT)
    }

    /// Rows `idx` of the bootstrap flags, `[B]`.
    pub fn bootstrap_of(&self, idx: &[usize]) -> Tensor {
        gather(&self.bootstrap, idx, 1)
            .reshape(&[idx.len()])
            .expect("same size")
    }

    /// Per-dimension (min, max) of the recorded actions, each clamped to [−1, 1]: the
    /// training-action range the actor's tanh is mapped into.
    pub fn action_range(&self) -> Result<([f32; 2], [f32; 2])> {
        let mut low = [f32::INFINITY; POLICY_ACT];
        let mut high = [f32::NEG_INFINITY; POLICY_ACT];
        for row in self.actions.data().chunks_exact(POLICY_ACT) {
            for j in 0..POLICY_ACT {
                low[j] = low[j].min(row[j]);
                high[j] = high[j].max(row[j]);
            }
        }
        for j in 0..POLICY_ACT {
            low[j] = low[j].clamp(-1.0, 1.0);
            high[j] = high[j].clamp(-1.0, 1.0);
            if !(high[j] - low[j] > 1e-6) {
                return Err(ImaginationError::Config(format!(
                    "training-action range of dim {} is [{}, {}]: it must be finite and \
                     non-degenerate",
                    [2, 6][j],
                    low[j],
                    high[j]
                )));
            }
        }
        Ok((low, high))
    }
}

fn gather(t: &Tensor, idx: &[usize], width: usize) -> Tensor {
    let d = t.data();
    let mut out = Vec::with_capacity(idx.len() * width);
    for &i in idx {
        out.extend_from_slice(&d[i * width..(i + 1) * width]);
    }
    Tensor::new(&[idx.len(), width], out).expect("rows of the right width")
}

/// Encodes the starts of `episodes` (see [`start_indices`]) with the frozen world model,
/// `cfg.encode_chunk` histories at a time, without gradients. Histories are frames
/// t−2, t−1, t (front-padded at observation 0, as the world model's windows).
pub fn encode_starts(
    model: &FrozenWorldModel,
    ds: &Dataset,
    episodes: &[usize],
    cfg: &ImaginationConfig,
    par: Par,
) -> Result<Starts> {
    cfg.validate()?;
    let mut refs = Vec::new();
    for &e in episodes {
        let ep = ds
            .episodes
            .get(e)
            .ok_or_else(|| DataError::Request(format!("no episode {e}")))?;
        refs.extend(
            start_indices(cfg, ep.n_actions())
                .into_iter()
                .map(|t| (e, t)),
        );
    }
    if refs.is_empty() {
        return Err(DataError::Empty("no encoded starts in the training episodes".into()).into());
    }
    let hist = IMG_C * IMG_HW * IMG_HW;
    let mut latents = Vec::with_capacity(refs.len() * LATENT);
    let mut actions = Vec::with_capacity(refs.len() * POLICY_ACT);
    let mut bootstrap = Vec::with_capacity(refs.len());
    for chunk in refs.chunks(cfg.encode_chunk) {
        let n = chunk.len();
        let mut rgb = vec![0u8; n * hist];
        let mut tac = vec![0f32; n * HISTORY * TACT];
        let mut prop = vec![0f32; n * HISTORY * PROP];
        for (i, &(e, t)) in chunk.iter().enumerate() {
            let ep = &ds.episodes[e];
            ep.write_history(
                t,
                0,
                &mut rgb[i * hist..(i + 1) * hist],
                &mut tac[i * HISTORY * TACT..(i + 1) * HISTORY * TACT],
                &mut prop[i * HISTORY * PROP..(i + 1) * HISTORY * PROP],
            );
            let a = ep.action(t);
            actions.extend(vtlift_sim::protocol::CONTROL_DIMS.iter().map(|&d| a[d]));
            let terminal = ep.n_actions().min(cfg.boundary);
            bootstrap.push(if t + cfg.horizon < terminal { 1.0 } else { 0.0 });
        }
        let g = Graph::no_grad(par);
        let z = model.encode(
            &g,
            &ImageBatch::new([n, IMG_C, IMG_HW, IMG_HW], rgb)?,
            &Tensor::new(&[n, HISTORY, TACT], tac)?,
            &Tensor::new(&[n, HISTORY, PROP], prop)?,
        )?;
        if !z.all_finite() {
            return Err(ImaginationError::NonFinite {
                what: "encoded latent",
                step: 0,
            });
        }
        latents.extend_from_slice(z.data());
    }
    let s = refs.len();
    Ok(Starts {
        latents: Tensor::new(&[s, LATENT], latents)?,
        actions: Tensor::new(&[s, POLICY_ACT], actions)?,
        bootstrap: Tensor::new(&[s], bootstrap)?,
        refs,
    })
}
