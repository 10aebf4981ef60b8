//! Per-episode forecast scores of one model.

use serde::{Deserialize, Serialize};
use vtlift_learning::Par;
use vtlift_models::data::WindowBatch;
use vtlift_models::nets::TACT;
use vtlift_models::world_model::{forecast, LoadedWorldModel};

use super::Result;

/// One model's scores on one episode: means over the episode's windows and the K future
/// steps (and components), and the episode maxima of the conformal scores.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeScore {
    /// Endpoint-force MAE over the 6 tactile components (N).
    pub endpoint_mae: f64,
    /// Interval-peak MAE over both fingers (N).
    pub peak_mae: f64,
    /// Height-rollout MAE (m).
    pub height_mae: f64,
    /// Endpoint persistence: the measured forces of the current observation held (N).
    pub persistence_endpoint_mae: f64,
    /// Peak persistence: the model's decoded current peak held (N).
    pub persistence_peak_mae: f64,
    /// Height persistence: the model's decoded current height held (m).
    pub persistence_height_mae: f64,
    /// Conformal force score: max over windows, steps and fingers of `[p − p̂]₊` (N).
    pub force_score: f64,
    /// Conformal height score: max over windows and steps of `|ĥ − h|` (m).
    pub height_score: f64,
}

/// Scores `m` on the windows of one episode (`b`, built without future images). With
/// `touch = Some(other)`, the model sees `other`'s tactile histories instead of its own
/// (shuffled touch; `other` must have the same window starts); everything it is scored
/// against stays `b`'s.
pub fn score_episode(
    m: &LoadedWorldModel,
    b: &WindowBatch,
    touch: Option<&WindowBatch>,
) -> Result<EpisodeScore> {
    let k1 = b.horizon + 1;
    let n = b.size();
    let tactile = match touch {
        Some(o) => {
            if o.windows
                .iter()
                .map(|w| w.t)
                .ne(b.windows.iter().map(|w| w.t))
            {
                return Err(super::ForecastError::Input(
                    "shuffled touch: episodes with different windows".into(),
                ));
            }
            o.tactile_at(0)?
        }
        None => b.tactile_at(0)?,
    };
    let f = forecast(
        &m.wm,
        &m.ps,
        (&b.rgb0, &tactile, &b.proprio_at(0)?),
        &b.action,
        Par::Seq,
    )?;
    debug_assert_eq!((f.steps, f.batch), (k1, n));
    let (force, peak, height) = (b.force.data(), b.peak.data(), b.height.data());
    let mut s = EpisodeScore::default();
    let steps = (b.horizon * n) as f64;
    for k in 1..k1 {
        for j in 0..n {
            let row = k * n + j;
            let now = j; // state 0 of window j
            for c in 0..TACT {
                s.endpoint_mae +=
                    (f.force[row * TACT + c] as f64 - force[row * TACT + c] as f64).abs();
                s.persistence_endpoint_mae +=
                    (force[now * TACT + c] as f64 - force[row * TACT + c] as f64).abs();
            }
            for finger in 0..2 {
                let actual = peak[row * 2 + finger] as f64;
                let pred = f.peak[row * 2 + finger] as f64;
                s.peak_mae += (pred - actual).abs();
                s.persistence_peak_mae += (f.peak[now * 2 + finger] as f64 - actual).abs();
                s.force_score = s.force_score.max(actual - pred);
            }
            let h = height[row] as f64;
            let err = (f.height[row] as f64 - h).abs();
            s.height_mae += err;
            s.persistence_height_mae += (f.height[now] as f64 - h).abs();
            s.height_score = s.height_score.max(err);
        }
    }
    s.endpoint_mae /= steps * TACT as f64;
    s.persistence_endpoint_mae /= steps * TACT as f64;
    s.peak_mae /= steps * 2.0;
    s.persistence_peak_mae /= steps * 2.0;
    s.height_mae /= steps;
    s.persistence_height_mae /= steps;
    Ok(s)
}
