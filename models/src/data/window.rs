//! World-model windows and deterministic shuffles.

use serde::{Deserialize, Serialize};
use vtlift_rng::Rng;

use super::load::Dataset;
use super::{HORIZON, TRAIN_STRIDE, VAL_STRIDE};

/// One window: the history at action index `t` of episode `episode` and the K steps after.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Window {
    /// Episode index in the [`Dataset`].
    pub episode: usize,
    /// Action index of the window's current observation.
    pub t: usize,
}

/// Which windows [`windows`] lists.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct WindowSpec {
    /// Future steps K (default [`HORIZON`] = 5).
    pub horizon: usize,
    /// Distance between window starts (actions).
    pub stride: usize,
    /// First start t (default 0).
    pub first: usize,
    /// Largest start t allowed (default: none; a window always needs t + K ≤ actions).
    pub last: Option<usize>,
}

impl WindowSpec {
    /// The study's training windows: K = 5, stride 3, every start.
    pub fn train() -> Self {
        Self {
            horizon: HORIZON,
            stride: TRAIN_STRIDE,
            first: 0,
            last: None,
        }
    }

    /// The study's validation and forecast windows: K = 5, stride 5, every start.
    pub fn val() -> Self {
        Self {
            stride: VAL_STRIDE,
            ..Self::train()
        }
    }

    /// Window starts of an episode with `n_actions` actions.
    pub fn starts(&self, n_actions: usize) -> Vec<usize> {
        let stride = self.stride.max(1);
        (self.first..)
            .step_by(stride)
            .take_while(|&t| t + self.horizon <= n_actions && self.last.is_none_or(|l| t <= l))
            .collect()
    }
}

/// Every window of the listed episodes, episode by episode, starts ascending.
pub fn windows(ds: &Dataset, episodes: &[usize], spec: &WindowSpec) -> Vec<Window> {
    episodes
        .iter()
        .flat_map(|&e| {
            spec.starts(ds.episodes[e].n_actions())
                .into_iter()
                .map(move |t| Window { episode: e, t })
        })
        .collect()
}

/// `items` in the order of a permutation drawn from `(seed, "data/shuffle", epoch)`: the
/// same for a seed and epoch on every machine and thread count.
pub fn shuffled<T: Clone>(items: &[T], seed: u64, epoch: usize) -> Vec<T> {
    let mut rng = Rng::for_purpose(seed, "data/shuffle").fork(&format!("epoch-{epoch}"));
    rng.permutation(items.len())
        .into_iter()
        .map(|i| items[i].clone())
        .collect()
}
