//! World-model predictors from a directory of checkpoints (`--models DIR`).
//!
//! Every `DIR/model.json` or `DIR/*/model.json` (as written by `vtlift train wm`) becomes a
//! [`NetForecaster`]: the frozen network rolled open-loop through the candidates' actions
//! from the three pre-branch frames, in physical units. Each then gives a raw and an
//! anchored predictor ([`WorldModelPredictor::both`]): `vt-raw-s0`, `vt-anchored-s0`, …,
//! `vision-raw-s0`, … in groups `VT raw`, `VT anchored`, `Vision raw`, `Vision anchored`.
use super::candidates::BRANCH_STEPS;
use super::error::{BranchError, Result};
use super::predictor::{
    ActionSequence, BranchPredictor, PredictError, WmModality, WmRollout, WorldModelForecaster,
    WorldModelPredictor,
};
use std::path::Path;
use std::sync::Arc;
use vtlift_learning::{ImageBatch, Par, ParamStore, Tensor};
use vtlift_models::nets::WorldModel;
use vtlift_models::reactive::stack_frames;
use vtlift_models::world_model::forecast;
use vtlift_sim::policy::Frame;

/// A frozen world-model network as a [`WorldModelForecaster`].
#[derive(Clone, Debug)]
pub struct NetForecaster {
    wm: WorldModel,
    ps: ParamStore,
    seed: u64,
}

impl NetForecaster {
    /// Wraps a network (its `vision_only` flag gives the modality) and its parameters.
    pub fn new(wm: WorldModel, ps: ParamStore, seed: u64) -> Self {
        NetForecaster { wm, ps, seed }
    }
}

fn repeat_rows(t: &Tensor, n: usize) -> std::result::Result<Tensor, vtlift_learning::Error> {
    let mut shape = t.shape().to_vec();
    shape[0] = n;
    Tensor::new(&shape, t.data().repeat(n))
}

impl WorldModelForecaster for NetForecaster {
    fn modality(&self) -> WmModality {
        if self.wm.vision_only {
            WmModality::Vision
        } else {
            WmModality::Visuotactile
        }
    }

    fn seed(&self) -> u64 {
        self.seed
    }

    fn rollout(
        &self,
        frames: &[Frame],
        sequences: &[ActionSequence],
    ) -> std::result::Result<Vec<WmRollout>, PredictError> {
        let views = frames
            .iter()
            .map(|f| {
                f.rgb
                    .as_deref()
                    .map(|rgb| (rgb, &f.tactile, &f.proprio))
                    .ok_or("a pre-branch frame has no image")
            })
            .collect::<std::result::Result<Vec<_>, _>>()?;
        let one = stack_frames(&views)?;
        let n = sequences.len();
        let mut shape = one.rgb.shape();
        shape[0] = n;
        let rgb = ImageBatch::new(shape, one.rgb.data().repeat(n))?;
        let (tac, pro) = (repeat_rows(&one.tactile, n)?, repeat_rows(&one.proprio, n)?);
        // Actions time-major [K, B, 7].
        let mut acts = vec![0.0f32; BRANCH_STEPS * n * 7];
        for (c, seq) in sequences.iter().enumerate() {
            for (k, a) in seq.iter().enumerate() {
                for d in 0..7 {
                    acts[(k * n + c) * 7 + d] = a[d] as f32;
                }
            }
        }
        let actions = Tensor::new(&[BRANCH_STEPS, n, 7], acts)?;
        let f = forecast(&self.wm, &self.ps, (&rgb, &tac, &pro), &actions, Par::Seq)?;
        if f.steps != BRANCH_STEPS + 1 || f.batch != n {
            return Err(format!(
                "forecast of {} steps × {} rows, expected {} × {n}",
                f.steps,
                f.batch,
                BRANCH_STEPS + 1
            )
            .into());
        }
        let force = |step: usize, c: usize, ch: usize| f.force[(step * n + c) * 6 + ch] as f64;
        Ok((0..n)
            .map(|c| WmRollout {
                current_normals: [force(0, c, 0), force(0, c, 3)],
                peak: std::array::from_fn(|k| {
                    [0, 1].map(|j| f.peak[((k + 1) * n + c) * 2 + j] as f64)
                }),
                normals: std::array::from_fn(|k| [force(k + 1, c, 0), force(k + 1, c, 3)]),
                height: std::array::from_fn(|k| f.height[(k + 1) * n + c] as f64),
            })
            .collect())
    }
}

/// The raw and anchored predictors of every world model under `dir` (`dir/model.json` and
/// `dir/*/model.json`), visuotactile first, each sorted by seed.
pub fn world_model_predictors(dir: &Path) -> Result<Vec<Arc<dyn BranchPredictor>>> {
    let set = crate::forecast::load_models(dir)
        .map_err(|e| BranchError::Config(format!("--models {}: {e}", dir.display())))?;
    let mut out: Vec<Arc<dyn BranchPredictor>> = Vec::new();
    // Raw predictors of a modality first, then anchored, so groups appear in that order.
    for models in [&set.vt, &set.v] {
        let fs: Vec<Arc<dyn WorldModelForecaster>> = models
            .iter()
            .map(|m| {
                Arc::new(NetForecaster::new(
                    m.wm.clone(),
                    m.ps.clone(),
                    m.sidecar.seed,
                )) as Arc<dyn WorldModelForecaster>
            })
            .collect();
        for anchored in [false, true] {
            for f in &fs {
                out.push(Arc::new(WorldModelPredictor::new(f.clone(), anchored)));
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::branches::predictor::{BranchContext, Privileged};

    fn frame(k: u8) -> Frame {
        Frame {
            rgb: Some(vec![40 + k; vtlift_sim::env::IMAGE_BYTES]),
            tactile: [1.0 + k as f64, 0.1, 0.0, 2.0, -0.1, 0.0],
            proprio: [0.0, 0.0, 0.9, 1.0, 0.0, 0.0, 0.0, 0.02, -0.02],
        }
    }

    #[test]
    fn an_untrained_network_rolls_out_every_candidate_in_order() {
        let (wm, ps) = WorldModel::new(3, false);
        let f = NetForecaster::new(wm, ps, 3);
        assert_eq!(f.modality(), WmModality::Visuotactile);
        let frames = [frame(0), frame(1), frame(2)];
        let seqs: Vec<ActionSequence> = (0..3)
            .map(|c| {
                let mut a = [0.0; 7];
                a[2] = 0.1 * c as f64;
                a[6] = 0.3 - 0.2 * c as f64;
                [a; BRANCH_STEPS]
            })
            .collect();
        let all = f.rollout(&frames, &seqs).unwrap();
        assert_eq!(all.len(), 3);
        // Batching does not change a row: candidate 2 alone gives the same rollout.
        let alone = f.rollout(&frames, &seqs[2..]).unwrap();
        for (a, b) in all[2]
            .peak
            .iter()
            .flatten()
            .zip(alone[0].peak.iter().flatten())
        {
            assert!((a - b).abs() < 1e-4, "{a} vs {b}");
        }
        assert_eq!(all[0].current_normals, all[1].current_normals);
        assert!(all.iter().all(|r| r.height.iter().all(|h| h.is_finite())));
        // As predictors: raw and anchored differ only by the per-finger offset (clipped at 0).
        let [raw, anchored] = WorldModelPredictor::both(Arc::new(f));
        assert_eq!(
            (raw.name(), raw.group()),
            ("vt-raw-s3".into(), "VT raw".into())
        );
        assert_eq!(anchored.name(), "vt-anchored-s3");
        let ctx = BranchContext {
            t: 78,
            frames: &frames,
            previous_peak: [0.0; 2],
            privileged: Privileged { height_m: 0.0 },
        };
        let r = raw.predict(&ctx, &seqs).unwrap();
        let a = anchored.predict(&ctx, &seqs).unwrap();
        let off = [
            3.0 - all[0].current_normals[0],
            2.0 - all[0].current_normals[1],
        ];
        for (ri, ai) in r.iter().zip(&a) {
            let (rp, ap) = (ri.peak.unwrap(), ai.peak.unwrap());
            for k in 0..BRANCH_STEPS {
                for j in 0..2 {
                    assert!((ap[k][j] - (rp[k][j] + off[j]).max(0.0)).abs() < 1e-12);
                }
            }
            assert_eq!(ri.height, ai.height);
        }
        let (vwm, vps) = WorldModel::new(4, true);
        assert_eq!(
            NetForecaster::new(vwm, vps, 4).modality(),
            WmModality::Vision
        );
    }

    #[test]
    fn a_directory_without_models_is_an_error_naming_it() {
        let dir =
            std::env::temp_dir().join(format!("vtlift-branches-nomodels-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let e = world_model_predictors(&dir).err().expect("no models");
        assert!(e.to_string().contains(&dir.display().to_string()), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
