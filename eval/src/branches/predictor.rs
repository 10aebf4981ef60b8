//! Predictors of executed branches: the [`BranchPredictor`] trait, the persistence
//! baselines, and the world-model adapter ([`WorldModelForecaster`], wrapped raw or
//! force-anchored by [`WorldModelPredictor`]).
//!
//! A predictor is warmed with the last three pre-branch observations' policy frames
//! (RGB, tactile, proprioception) and forecasts, for each candidate's constant five-step
//! action sequence, per step: the per-finger interval peak (the substep normal peak over
//! that action, N), the endpoint tactile normals (channels 0 and 3, N) and the box height
//! above its initial centre (m). A quantity a predictor does not forecast is `None`.
use super::candidates::BRANCH_STEPS;
use std::sync::Arc;
use vtlift_sim::policy::Frame;

/// A five-step action sequence (7-D actions, the protocol's action units).
pub type ActionSequence = [[f64; 7]; BRANCH_STEPS];

/// Per-step, per-finger values over the five branch steps.
pub type FingerSteps = [[f64; 2]; BRANCH_STEPS];

/// Privileged simulator quantities, readable only by predictors whose
/// [`BranchPredictor::privileged`] is `true` (diagnostic references no deployed policy has).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Privileged {
    /// Box centre height above its initial centre at the branch state, obs\[t\] (m).
    pub height_m: f64,
}

/// What a predictor is given at a branch state.
#[derive(Clone, Copy, Debug)]
pub struct BranchContext<'a> {
    /// Branch step t (the zero-based index of the first branch action = prefix length).
    pub t: usize,
    /// Policy frames of obs\[t − 2\], obs\[t − 1\], obs\[t\], oldest first (RGB present).
    pub frames: &'a [Frame],
    /// Measured per-finger substep normal peak of the last prefix action (obs\[t\], N): the
    /// "previous interval peak" of the tactile sensor.
    pub previous_peak: [f64; 2],
    /// Privileged state; see [`Privileged`].
    pub privileged: Privileged,
}

impl BranchContext<'_> {
    /// Measured current normals max(tactile\[0, 3\], 0) of obs\[t\] (N).
    pub fn current_normals(&self) -> [f64; 2] {
        let t = &self.frames.last().expect("three frames").tactile;
        [t[0].max(0.0), t[3].max(0.0)]
    }
}

/// One candidate's forecast. `None`: the predictor does not forecast that quantity.
#[derive(Clone, Debug, PartialEq)]
pub struct Forecast {
    /// Per-step, per-finger interval peak (N).
    pub peak: Option<FingerSteps>,
    /// Per-step, per-finger endpoint tactile normal (N).
    pub normals: Option<FingerSteps>,
    /// Per-step box height above its initial centre (m).
    pub height: Option<[f64; BRANCH_STEPS]>,
}

impl Forecast {
    /// Largest forecast peak over steps and fingers, if peaks are forecast.
    pub fn worst_peak(&self) -> Option<f64> {
        self.peak
            .map(|p| p.iter().flatten().fold(f64::NEG_INFINITY, |m, &v| m.max(v)))
    }
}

/// Why a [`BranchPredictor`] or [`WorldModelForecaster`] could not forecast: any error
/// (an extension point's own type, boxed), reported with the predictor's name, the
/// condition and the prefix, its source chain kept.
pub type PredictError = Box<dyn std::error::Error + Send + Sync>;

/// A predictor of executed branches.
///
/// `predict` receives one context and a batch of candidate sequences (the nine of a state)
/// and returns one [`Forecast`] per sequence, in order. It must be deterministic and
/// thread-safe: states are forecast in parallel.
pub trait BranchPredictor: Send + Sync {
    /// Unique name used in `branches.csv` (e.g. `current-normal-persistence`, `vt-raw-s0`).
    fn name(&self) -> String;
    /// Reporting group: seed replicates share one (e.g. `VT raw`); defaults to the name.
    fn group(&self) -> String {
        self.name()
    }
    /// Whether it reads [`BranchContext::privileged`] (reported as such; never a policy).
    fn privileged(&self) -> bool;
    /// Forecasts every sequence from the context.
    fn predict(
        &self,
        ctx: &BranchContext<'_>,
        sequences: &[ActionSequence],
    ) -> Result<Vec<Forecast>, PredictError>;
}

/// The study's persistence baselines: each holds one measured quantity of the pre-branch
/// state as its forecast of every candidate sequence (no action sensitivity).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Persistence {
    /// The current normals (obs\[t\] tactile channels 0, 3) as every future interval peak
    /// and endpoint normal: the study's primary force persistence. No height.
    CurrentNormal,
    /// The measured previous interval peak (obs\[t\]'s substep normal peak) as every future
    /// interval peak, the current normals as endpoint normals. No height.
    PreviousPeak,
    /// The true pre-branch box height (privileged): an intentionally favourable height
    /// reference. No forces.
    PrivilegedHeight,
}

impl Persistence {
    /// The three, in reporting order.
    pub const ALL: [Persistence; 3] = [
        Persistence::CurrentNormal,
        Persistence::PreviousPeak,
        Persistence::PrivilegedHeight,
    ];

    /// The one forecast it makes for every sequence from `ctx`.
    fn forecast(self, ctx: &BranchContext<'_>) -> Forecast {
        let n = ctx.current_normals();
        match self {
            Persistence::CurrentNormal => Forecast {
                peak: Some([n; BRANCH_STEPS]),
                normals: Some([n; BRANCH_STEPS]),
                height: None,
            },
            Persistence::PreviousPeak => Forecast {
                peak: Some([ctx.previous_peak; BRANCH_STEPS]),
                normals: Some([n; BRANCH_STEPS]),
                height: None,
            },
            Persistence::PrivilegedHeight => Forecast {
                peak: None,
                normals: None,
                height: Some([ctx.privileged.height_m; BRANCH_STEPS]),
            },
        }
    }
}

impl BranchPredictor for Persistence {
    fn name(&self) -> String {
        match self {
            Persistence::CurrentNormal => "current-normal-persistence",
            Persistence::PreviousPeak => "previous-peak-persistence",
            Persistence::PrivilegedHeight => "privileged-height-persistence",
        }
        .into()
    }
    fn group(&self) -> String {
        match self {
            Persistence::CurrentNormal => "Current-normal persistence",
            Persistence::PreviousPeak => "Previous-peak persistence",
            Persistence::PrivilegedHeight => "Privileged height persistence",
        }
        .into()
    }
    fn privileged(&self) -> bool {
        *self == Persistence::PrivilegedHeight
    }
    fn predict(
        &self,
        ctx: &BranchContext<'_>,
        sequences: &[ActionSequence],
    ) -> Result<Vec<Forecast>, PredictError> {
        Ok(vec![self.forecast(ctx); sequences.len()])
    }
}

/// The three persistence baselines, in reporting order.
pub fn persistence_predictors() -> Vec<Arc<dyn BranchPredictor>> {
    Persistence::ALL
        .into_iter()
        .map(|p| Arc::new(p) as Arc<dyn BranchPredictor>)
        .collect()
}

/// Input modality of a world model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WmModality {
    /// Vision and proprioception (touch excluded).
    Vision,
    /// Vision, touch and proprioception.
    Visuotactile,
}

impl WmModality {
    /// `vision` / `vt`.
    pub fn short(self) -> &'static str {
        match self {
            WmModality::Vision => "vision",
            WmModality::Visuotactile => "vt",
        }
    }

    /// `Vision` / `VT`.
    pub fn label(self) -> &'static str {
        match self {
            WmModality::Vision => "Vision",
            WmModality::Visuotactile => "VT",
        }
    }
}

/// A world model's decoded open-loop rollout of one sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct WmRollout {
    /// Decoded normals of the *current* state (step 0, tactile channels 0 and 3, N): what
    /// anchoring compares with the measured normals.
    pub current_normals: [f64; 2],
    /// Decoded per-step, per-finger interval peak (N).
    pub peak: FingerSteps,
    /// Decoded per-step endpoint normals (N).
    pub normals: FingerSteps,
    /// Decoded per-step height above the initial box centre (m).
    pub height: [f64; BRANCH_STEPS],
}

/// What the world-model side implements: one trained model (one modality, one seed)
/// rolled open-loop from a history through candidate sequences. A vision model must not
/// read the frames' tactile channels.
pub trait WorldModelForecaster: Send + Sync {
    /// Modality.
    fn modality(&self) -> WmModality;
    /// Training seed.
    fn seed(&self) -> u64;
    /// Rolls every sequence out from the three frames (oldest first), in order.
    fn rollout(
        &self,
        frames: &[Frame],
        sequences: &[ActionSequence],
    ) -> Result<Vec<WmRollout>, PredictError>;
}

/// A world model as a branch predictor, raw or force-anchored.
///
/// Anchored: offset = measured current normals − decoded current normals (per finger), added
/// to every predicted interval peak and clipped at 0 (protocol §11 step 3). The measured
/// normals come from the context, so anchored vision also receives them.
#[derive(Clone)]
pub struct WorldModelPredictor {
    model: Arc<dyn WorldModelForecaster>,
    anchored: bool,
}

impl WorldModelPredictor {
    /// Wraps `model`; `anchored` adds the force anchor.
    pub fn new(model: Arc<dyn WorldModelForecaster>, anchored: bool) -> Self {
        WorldModelPredictor { model, anchored }
    }

    /// Raw and anchored predictors of one model.
    pub fn both(model: Arc<dyn WorldModelForecaster>) -> [Arc<dyn BranchPredictor>; 2] {
        [
            Arc::new(WorldModelPredictor::new(model.clone(), false)),
            Arc::new(WorldModelPredictor::new(model, true)),
        ]
    }

    fn mode(&self) -> &'static str {
        if self.anchored {
            "anchored"
        } else {
            "raw"
        }
    }
}

/// The anchored peaks: `max(0, peak + (measured − decoded))` per finger.
pub fn anchor_peaks(peak: &FingerSteps, measured: [f64; 2], decoded: [f64; 2]) -> FingerSteps {
    let off = [measured[0] - decoded[0], measured[1] - decoded[1]];
    peak.map(|p| [(p[0] + off[0]).max(0.0), (p[1] + off[1]).max(0.0)])
}

impl BranchPredictor for WorldModelPredictor {
    fn name(&self) -> String {
        format!(
            "{}-{}-s{}",
            self.model.modality().short(),
            self.mode(),
            self.model.seed()
        )
    }
    fn group(&self) -> String {
        format!("{} {}", self.model.modality().label(), self.mode())
    }
    fn privileged(&self) -> bool {
        false
    }
    fn predict(
        &self,
        ctx: &BranchContext<'_>,
        sequences: &[ActionSequence],
    ) -> Result<Vec<Forecast>, PredictError> {
        let rolls = self.model.rollout(ctx.frames, sequences)?;
        if rolls.len() != sequences.len() {
            return Err(
                format!("{} rollouts for {} sequences", rolls.len(), sequences.len()).into(),
            );
        }
        let measured = ctx.current_normals();
        Ok(rolls
            .into_iter()
            .map(|r| Forecast {
                peak: Some(if self.anchored {
                    anchor_peaks(&r.peak, measured, r.current_normals)
                } else {
                    r.peak
                }),
                normals: Some(r.normals),
                height: Some(r.height),
            })
            .collect())
    }
}
