//! Normalisation statistics from the training episodes.

use serde::{Deserialize, Serialize};

use super::episode::Split;
use super::load::Dataset;
use super::{DataError, Result, MIN_STD};
use crate::nets::{PROP, TACT};

/// Per-dimension mean and population std (clamped to ≥ [`MIN_STD`]) of the world model's
/// normalised quantities, over the training episodes only: tactile (N), proprio, height
/// (m) and peak (N) over every observation; reward over observations 1..T (observation 0
/// has no reward).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NormStats {
    /// Tactile mean (N).
    pub tactile_mean: [f32; TACT],
    /// Tactile std (N).
    pub tactile_std: [f32; TACT],
    /// Proprioception mean.
    pub proprio_mean: [f32; PROP],
    /// Proprioception std.
    pub proprio_std: [f32; PROP],
    /// Height mean (m).
    pub height_mean: f32,
    /// Height std (m).
    pub height_std: f32,
    /// Native-reward mean.
    pub reward_mean: f32,
    /// Native-reward std.
    pub reward_std: f32,
    /// Peak normal-force mean per finger (N).
    pub peak_mean: [f32; 2],
    /// Peak normal-force std per finger (N).
    pub peak_std: [f32; 2],
    /// Training episodes the statistics come from.
    pub episodes: usize,
}

/// Running per-dimension sums in f64.
struct Moments<const W: usize> {
    n: f64,
    sum: [f64; W],
    sq: [f64; W],
}

impl<const W: usize> Moments<W> {
    fn new() -> Self {
        Self {
            n: 0.0,
            sum: [0.0; W],
            sq: [0.0; W],
        }
    }
    fn add(&mut self, rows: &[f32]) {
        for row in rows.chunks_exact(W) {
            self.n += 1.0;
            for d in 0..W {
                let v = row[d] as f64;
                self.sum[d] += v;
                self.sq[d] += v * v;
            }
        }
    }
    fn finish(&self) -> ([f32; W], [f32; W]) {
        let mut mean = [0.0; W];
        let mut std = [0.0; W];
        for d in 0..W {
            let m = self.sum[d] / self.n;
            let var = (self.sq[d] / self.n - m * m).max(0.0);
            mean[d] = m as f32;
            std[d] = (var.sqrt() as f32).max(MIN_STD);
        }
        (mean, std)
    }
}

impl NormStats {
    /// Statistics of the dataset's [`Split::Train`] episodes; an error when there are none.
    pub fn from_training(ds: &Dataset) -> Result<NormStats> {
        let train = ds.indices(Split::Train);
        if train.is_empty() {
            return Err(DataError::Empty(
                "no training episodes for the normalisation statistics".into(),
            ));
        }
        Ok(Self::from_episodes(ds, &train))
    }

    /// Statistics of the listed episodes (callers pass training episodes only).
    pub fn from_episodes(ds: &Dataset, indices: &[usize]) -> NormStats {
        let (mut t, mut p, mut h, mut r, mut k) = (
            Moments::<TACT>::new(),
            Moments::<PROP>::new(),
            Moments::<1>::new(),
            Moments::<1>::new(),
            Moments::<2>::new(),
        );
        for &i in indices {
            let e = &ds.episodes[i];
            t.add(&e.tactile);
            p.add(&e.proprio);
            h.add(&e.height);
            r.add(&e.reward[1..]);
            k.add(&e.peak);
        }
        let (tactile_mean, tactile_std) = t.finish();
        let (proprio_mean, proprio_std) = p.finish();
        let (hm, hs) = h.finish();
        let (rm, rs) = r.finish();
        let (peak_mean, peak_std) = k.finish();
        NormStats {
            tactile_mean,
            tactile_std,
            proprio_mean,
            proprio_std,
            height_mean: hm[0],
            height_std: hs[0],
            reward_mean: rm[0],
            reward_std: rs[0],
            peak_mean,
            peak_std,
            episodes: indices.len(),
        }
    }

    /// `(x − mean) / std` in place for rows of width `mean.len()`.
    pub fn normalise(values: &mut [f32], mean: &[f32], std: &[f32]) {
        let w = mean.len();
        for (i, v) in values.iter_mut().enumerate() {
            *v = (*v - mean[i % w]) / std[i % w].max(MIN_STD);
        }
    }

    /// Every std finite and positive and every mean finite.
    pub fn check(&self) -> Result<()> {
        let means = self
            .tactile_mean
            .iter()
            .chain(&self.proprio_mean)
            .chain(&self.peak_mean)
            .chain([&self.height_mean, &self.reward_mean]);
        let stds = self
            .tactile_std
            .iter()
            .chain(&self.proprio_std)
            .chain(&self.peak_std)
            .chain([&self.height_std, &self.reward_std]);
        if means.into_iter().any(|m| !m.is_finite())
            || stds.into_iter().any(|s| !(*s > 0.0) || !s.is_finite())
        {
            return Err(DataError::Invalid {
                origin: "normalisation statistics".into(),
                reason: "a mean is not finite or a std is not finite and positive".into(),
            });
        }
        Ok(())
    }
}
