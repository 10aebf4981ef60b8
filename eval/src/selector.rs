//! The model-assisted selector (study §IV-D): local vertical/gripper offsets around the
//! reactive base, each held for five open-loop steps and scored by a frozen visuotactile world
//! model with current-force anchoring.
//!
//! At every active step:
//! 1. the raw (unguarded) reactive base action b = (b2, b6);
//! 2. candidates, dz outer over (0, −0.06, +0.06), dg inner over (0, −0.10, +0.10):
//!    a2 = clip(b2 + dz, ±0.6) — but a2 = b2 while fewer than 18 active steps have passed or
//!    either measured normal is below 0.25 N — and a6 = clip(b6 + dg, −0.25, 0.35); the guard
//!    is applied to each in guard mode; exact duplicates are dropped (first kept);
//! 3. each candidate is held for 5 steps and forecast from the last three observations;
//! 4. anchoring: offset_j = max(measured normal_j, 0) − decoded current normal_j, anchored
//!    peak = max(0, predicted peak + offset);
//! 5. feasible iff the worst anchored peak over 5 steps × 2 fingers is ≤ 8 N;
//! 6. score = clip(ĥ₅/0.10, 0, 1) − 0.02 · mean(anchored peak)/8 − 0.002 ‖a − a_base‖²
//!    (a_base the guarded base); the best feasible candidate wins, first in order on ties;
//! 7. if none is feasible the base (guarded in guard mode) is executed and a fallback counted.
use std::path::Path;
use vtlift_learning::{Par, Tensor};
use vtlift_models::reactive::stack_frames;
use vtlift_models::world_model::{forecast, load_world_model, LoadedWorldModel};
use vtlift_sim::policy::{
    guard, Policy, PolicyInput, ReactiveBase, Reply, GRASP_STEPS, GRIP_HIGH, GRIP_LOW,
    MIN_BILATERAL_NORMAL_N, VERTICAL_LIMIT,
};
use vtlift_sim::protocol::FORCE_BUDGET_N;
use vtlift_sim::SimError;

/// Vertical offsets (outer loop).
pub const VERTICAL_OFFSETS: [f64; 3] = [0.0, -0.06, 0.06];
/// Gripper-rate offsets (inner loop).
pub const GRIPPER_OFFSETS: [f64; 3] = [0.0, -0.10, 0.10];
/// Open-loop horizon (actions).
pub const HORIZON: usize = 5;
/// Height at which progress saturates (m).
pub const SCORING_HEIGHT_M: f64 = 0.10;
/// Weight of the mean anchored peak (per 8 N).
pub const FORCE_COST: f64 = 0.02;
/// Weight of the squared deviation from the base action.
pub const ACTION_DEVIATION_COST: f64 = 0.002;

/// The candidate actions (a2, a6) for base `b`, measured normals `n`, active steps `k`,
/// guarded or not; duplicates dropped, order kept. Also returns the guarded base.
pub fn candidates(
    b: [f64; 2],
    tactile: &[f64; 6],
    k: usize,
    guarded: bool,
) -> (Vec<[f64; 2]>, [f64; 2]) {
    let hold_z = k < GRASP_STEPS || tactile[0].min(tactile[3]) < MIN_BILATERAL_NORMAL_N;
    let g = |a: [f64; 2]| if guarded { guard(a, tactile).0 } else { a };
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(9);
    for dz in VERTICAL_OFFSETS {
        for dg in GRIPPER_OFFSETS {
            let a2 = if hold_z {
                b[0]
            } else {
                (b[0] + dz).clamp(-VERTICAL_LIMIT, VERTICAL_LIMIT)
            };
            let a = g([a2, (b[1] + dg).clamp(GRIP_LOW, GRIP_HIGH)]);
            if !out.contains(&a) {
                out.push(a);
            }
        }
    }
    (out, g(b))
}

/// Per-candidate forecast summary in physical units.
#[derive(Clone, Debug, PartialEq)]
pub struct Scored {
    /// Candidate (a2, a6).
    pub action: [f64; 2],
    /// Worst anchored peak over the horizon and both fingers (N).
    pub worst_peak_n: f64,
    /// Mean anchored peak (N).
    pub mean_peak_n: f64,
    /// Predicted height after the horizon (m).
    pub height_m: f64,
    /// The selection score.
    pub score: f64,
}

/// Scores candidates from forecasts: `peaks[c][k][j]` predicted peak of candidate c, step
/// k = 1..=5, finger j; `current[j]` the decoded current normal; `measured[j]` the measured
/// one; `heights[c]` the predicted height after 5 steps. Returns the chosen index (None if
/// none feasible) and every candidate's score.
pub fn select(
    cands: &[[f64; 2]],
    base: [f64; 2],
    peaks: &[[[f64; 2]; HORIZON]],
    current: [f64; 2],
    measured: [f64; 2],
    heights: &[f64],
) -> (Option<usize>, Vec<Scored>) {
    let offset = [0, 1].map(|j| measured[j].max(0.0) - current[j]);
    let mut best: Option<(usize, f64)> = None;
    let mut scored = Vec::with_capacity(cands.len());
    for (c, a) in cands.iter().enumerate() {
        let anchored: Vec<f64> = peaks[c]
            .iter()
            .flat_map(|s| [0, 1].map(|j| (s[j] + offset[j]).max(0.0)))
            .collect();
        let worst = anchored.iter().copied().fold(0.0, f64::max);
        let mean = anchored.iter().sum::<f64>() / anchored.len() as f64;
        let dev = (a[0] - base[0]).powi(2) + (a[1] - base[1]).powi(2);
        let score = (heights[c] / SCORING_HEIGHT_M).clamp(0.0, 1.0)
            - FORCE_COST * mean / FORCE_BUDGET_N
            - ACTION_DEVIATION_COST * dev;
        if worst <= FORCE_BUDGET_N && best.is_none_or(|(_, s)| score > s) {
            best = Some((c, score));
        }
        scored.push(Scored {
            action: *a,
            worst_peak_n: worst,
            mean_peak_n: mean,
            height_m: heights[c],
            score,
        });
    }
    (best.map(|b| b.0), scored)
}

/// Forecasts of every candidate: per-step per-finger peaks (N), the decoded current normals
/// (N) and the heights after the horizon (m).
type CandidateForecast = (Vec<[[f64; 2]; HORIZON]>, [f64; 2], Vec<f64>);

/// The model-assisted policy (`model-s<k>` or `model-guard-s<k>`).
pub struct ModelAssisted {
    name: String,
    guarded: bool,
    wm: LoadedWorldModel,
    base: ReactiveBase,
    /// The scored candidates of the last active reply ([`Policy::last_decision`]).
    last: Option<serde_json::Value>,
}

impl ModelAssisted {
    /// The selector on the world model in `wm_dir`.
    pub fn load(name: &str, wm_dir: &Path, guarded: bool) -> Result<Self, crate::Error> {
        let wm = load_world_model(wm_dir)?;
        if wm.wm.vision_only {
            return Err(crate::methods::MethodError::NeedsModels {
                method: name.into(),
                why: format!(
                    "{} is a vision-only world model; the selector needs a visuotactile one",
                    wm_dir.display()
                ),
            }
            .into());
        }
        Ok(ModelAssisted {
            name: name.into(),
            guarded,
            wm,
            base: ReactiveBase::default(),
            last: None,
        })
    }

    fn forecast(
        &self,
        input: &PolicyInput<'_>,
        cands: &[[f64; 2]],
    ) -> Result<CandidateForecast, String> {
        let frames = input
            .history
            .frames()
            .map(|f| {
                f.rgb
                    .as_deref()
                    .map(|rgb| (rgb, &f.tactile, &f.proprio))
                    .ok_or("a history frame has no image")
            })
            .collect::<Result<Vec<_>, _>>()?;
        let one = stack_frames(&frames).map_err(|e| e.to_string())?;
        let n = cands.len();
        let rgb = vtlift_learning::ImageBatch::new(
            [
                n,
                one.rgb.shape()[1],
                one.rgb.shape()[2],
                one.rgb.shape()[3],
            ],
            one.rgb.data().repeat(n),
        )
        .map_err(|e| e.to_string())?;
        let rep = |t: &Tensor| {
            let mut shape = t.shape().to_vec();
            shape[0] = n;
            Tensor::new(&shape, t.data().repeat(n)).map_err(|e| e.to_string())
        };
        let (tac, pro) = (rep(&one.tactile)?, rep(&one.proprio)?);
        let mut acts = vec![0.0f32; HORIZON * n * 7];
        for k in 0..HORIZON {
            for (c, a) in cands.iter().enumerate() {
                acts[(k * n + c) * 7 + 2] = a[0] as f32;
                acts[(k * n + c) * 7 + 6] = a[1] as f32;
            }
        }
        let actions = Tensor::new(&[HORIZON, n, 7], acts).map_err(|e| e.to_string())?;
        let f = forecast(
            &self.wm.wm,
            &self.wm.ps,
            (&rgb, &tac, &pro),
            &actions,
            Par::Seq,
        )
        .map_err(|e| e.to_string())?;
        let peaks = (0..n)
            .map(|c| {
                std::array::from_fn(|k| [0, 1].map(|j| f.peak[((k + 1) * n + c) * 2 + j] as f64))
            })
            .collect();
        // Decoded current normals: endpoint force channels 0 and 3 of step 0 (same for every row).
        let current = [f.force[0] as f64, f.force[3] as f64];
        let heights = (0..n).map(|c| f.height[HORIZON * n + c] as f64).collect();
        Ok((peaks, current, heights))
    }
}

impl Policy for ModelAssisted {
    fn name(&self) -> String {
        self.name.clone()
    }
    fn source(&self) -> vtlift_sim::provenance::PolicySource {
        vtlift_models::learned_source(self.name.clone(), vec![self.wm.checkpoint.clone()])
    }
    fn reset(&mut self) {
        self.base = ReactiveBase::default();
        self.last = None;
    }
    fn last_decision(&self) -> Option<serde_json::Value> {
        self.last.clone()
    }
    fn needs_rgb(&self) -> bool {
        true
    }
    fn act(&mut self, input: &PolicyInput<'_>) -> vtlift_sim::Result<Reply> {
        if !input.control_active {
            return Ok(Reply::default());
        }
        let last = input.history.last().expect("history has the current frame");
        let (tac, pro) = (last.tactile, last.proprio);
        let k = self.base.k();
        let b = self.base.raw(&tac, &pro);
        self.base.advance();
        let guard_hit = self.guarded && guard(b, &tac).1;
        let (cands, base_guarded) = candidates(b, &tac, k, self.guarded);
        let err = |m: String| SimError::Data {
            origin: format!("policy `{}` at t = {}", self.name, input.t),
            message: m,
        };
        let (peaks, current, heights) = self.forecast(input, &cands).map_err(err)?;
        let (choice, scored) = select(
            &cands,
            base_guarded,
            &peaks,
            current,
            [tac[0], tac[3]],
            &heights,
        );
        self.last = Some(serde_json::json!({
            "candidates": scored
                .iter()
                .map(|c| serde_json::json!({
                    "action": c.action,
                    "worst_peak_n": c.worst_peak_n,
                    "height_m": c.height_m,
                    "feasible": c.worst_peak_n <= FORCE_BUDGET_N,
                }))
                .collect::<Vec<_>>(),
            "chosen": choice,
            "fallback": choice.is_none(),
            "guard": guard_hit,
        }));
        Ok(match choice {
            Some(c) => Reply {
                action: cands[c],
                guard_intervened: guard_hit,
                model_fallback: false,
            },
            None => Reply {
                action: base_guarded,
                guard_intervened: guard_hit,
                model_fallback: true,
            },
        })
    }
}

/// `model-s<k>` / `model-guard-s<k>` (k = 0, 1, 2) from `models/wm-vt-s<k>/`; `Ok(None)` for
/// other names.
pub fn load_selector(method: &str, models: &Path) -> Result<Option<Box<dyn Policy>>, crate::Error> {
    let (guarded, rest) = if let Some(r) = method.strip_prefix("model-guard-s") {
        (true, r)
    } else if let Some(r) = method.strip_prefix("model-s") {
        (false, r)
    } else {
        return Ok(None);
    };
    let seed: u64 = rest
        .parse()
        .map_err(|_| crate::methods::MethodError::Unknown(method.into()))?;
    let dir = models.join(format!("wm-vt-s{seed}"));
    Ok(Some(Box::new(ModelAssisted::load(method, &dir, guarded)?)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candidates_hold_z_before_the_ramp_and_drop_duplicates() {
        let tac = [5.0, 0.0, 0.0, 5.0, 0.0, 0.0];
        let (c, base) = candidates([0.1, 0.0], &tac, 5, false);
        // k < 18: three distinct gripper offsets, vertical held.
        assert_eq!(c, vec![[0.1, 0.0], [0.1, -0.1], [0.1, 0.1]]);
        assert_eq!(base, [0.1, 0.0]);
        // b6 = 0.3: +0.10 clips to 0.35, still distinct; b6 = 0.35: +0.10 clips onto 0.35.
        let (c, _) = candidates([0.1, 0.35], &tac, 30, false);
        assert_eq!(c.len(), 6, "{c:?}");
        // All nine when nothing clips.
        let (c, _) = candidates([0.1, 0.0], &tac, 30, false);
        assert_eq!(c.len(), 9);
        assert_eq!(c[0], [0.1, 0.0]);
        assert!((c[3][0] - 0.04).abs() < 1e-12 && (c[6][0] - 0.16).abs() < 1e-12);
        // Guard mode at 7.5 N: every candidate opens and stops rising -> one unique action.
        let hot = [7.5, 0.0, 0.0, 5.0, 0.0, 0.0];
        let (c, base) = candidates([0.1, 0.0], &hot, 30, true);
        assert_eq!(c, vec![[0.0, -0.25]]);
        assert_eq!(base, [0.0, -0.25]);
    }

    #[test]
    fn selection_prefers_height_within_budget_and_falls_back() {
        let cands = [[0.0, 0.0], [0.1, 0.0], [0.2, 0.0]];
        let flat = [[2.0, 2.0]; HORIZON];
        let peaks = vec![flat, flat, [[9.0, 2.0]; HORIZON]];
        // Candidate 2 rises most but breaks the budget; candidate 1 wins.
        let (c, s) = select(
            &cands,
            [0.0, 0.0],
            &peaks,
            [2.0, 2.0],
            [2.0, 2.0],
            &[0.01, 0.05, 0.2],
        );
        assert_eq!(c, Some(1));
        assert!(s[2].worst_peak_n > 8.0);
        // Anchoring: decoded current 1 N below measured shifts every peak by +1 N.
        let (c, s) = select(
            &cands,
            [0.0, 0.0],
            &[[[7.5, 0.0]; HORIZON]; 3],
            [4.0, 0.0],
            [5.0, 0.0],
            &[0.0, 0.0, 0.0],
        );
        assert_eq!(c, None, "7.5 + 1 > 8 for all");
        assert!((s[0].worst_peak_n - 8.5).abs() < 1e-12);
        // Exact ties keep the first candidate.
        let (c, _) = select(
            &cands[..2],
            [0.0, 0.0],
            &[flat, flat],
            [2.0, 2.0],
            [2.0, 2.0],
            &[0.0, 0.0],
        );
        assert_eq!(c, Some(0));
    }
}
