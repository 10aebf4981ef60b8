//! Trained reactive actors as [`vtlift_sim::policy::Policy`]s.
//!
//! Method names: `bc-v`, `bc-vt`, `iql-v`, `iql-vt`, optionally with a seed suffix `-s<k>`
//! (`iql-vt-s2`). `load_reactive_policy(name, MODELS)` reads `MODELS/<group>-s<k>/`
//! (seed 0 without a suffix): `actor.safetensors` (weights, normalisation statistics and
//! action range in its buffers) and the sidecar `reactive.json` (algorithm and modality).
//! The policy stacks the 3-frame history like the training data ([`super::stack_frames`]),
//! zeroes the normalised tactile input for vision-only actors, and replies with the bounded
//! Gaussian mean mapped back to the training-action range `[low, high] ⊂ [−1, 1]`.

use std::path::{Path, PathBuf};

use vtlift_learning::{Graph, Par, ParamStore};
use vtlift_sim::policy::{Policy, PolicyInput, Reply};
use vtlift_sim::provenance::PolicySource;
use vtlift_sim::SimError;

use super::train::{method_dir_name, FORMAT};
use super::{stack_frames, Modality, ObsBatch, ReactiveError, Result, SIDECAR};
use crate::nets::ReactiveActor;

/// Reactive learning algorithm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Algo {
    /// Behaviour cloning (minimum-validation checkpoint).
    Bc,
    /// Implicit Q-learning (final update).
    Iql,
}

impl Algo {
    /// `"bc"` or `"iql"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Algo::Bc => "bc",
            Algo::Iql => "iql",
        }
    }
}

/// Parses `<bc|iql>-<v|vt>[-s<k>]` into (algorithm, modality, seed; 0 without a suffix).
pub fn parse_method(name: &str) -> Option<(Algo, Modality, u64)> {
    let (base, seed) = crate::split_seed_suffix(name);
    let (algo, modality) = base.split_once('-')?;
    let algo = match algo {
        "bc" => Algo::Bc,
        "iql" => Algo::Iql,
        _ => return None,
    };
    Some((algo, Modality::parse(modality)?, crate::method_seed(seed)?))
}

/// A trained reactive actor behind the [`Policy`] trait. Cloning is cheap (tensors share
/// their buffers until written), so a method factory can clone one loaded policy.
#[derive(Clone, Debug)]
pub struct ReactivePolicy {
    name: String,
    actor: ReactiveActor,
    ps: ParamStore,
    modality: Modality,
    source: PolicySource,
}

fn bad(path: &Path, reason: impl Into<String>) -> ReactiveError {
    ReactiveError::Checkpoint {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

impl ReactivePolicy {
    /// Loads the method directory `dir` and checks that its sidecar says `algo` and
    /// `modality`; `name` is the method name used in records.
    pub fn load(dir: &Path, name: &str, algo: Algo, modality: Modality) -> Result<Self> {
        let side_path = dir.join(SIDECAR);
        let text = std::fs::read_to_string(&side_path).map_err(|e| {
            bad(
                &side_path,
                format!("cannot read the sidecar ({e}); is the run complete?"),
            )
        })?;
        let side: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| bad(&side_path, format!("not JSON: {e}")))?;
        let field = |k: &str| side.get(k).and_then(|v| v.as_str()).unwrap_or("");
        if field("format") != FORMAT {
            return Err(bad(
                &side_path,
                format!("format `{}`, expected `{FORMAT}`", field("format")),
            ));
        }
        if field("algo") != algo.as_str() || field("modality") != modality.name() {
            return Err(bad(
                &side_path,
                format!(
                    "holds {}-{}, requested {}-{}",
                    field("algo"),
                    field("modality"),
                    algo.as_str(),
                    modality
                ),
            ));
        }
        let (actor, mut ps) = ReactiveActor::new(0, modality.vision_only());
        let checkpoint = dir.join("actor.safetensors");
        ps.load(&checkpoint)?;
        let source = crate::learned_source(name, vec![crate::checkpoint_hash(&checkpoint)?]);
        Ok(Self {
            name: name.to_string(),
            actor,
            ps,
            modality,
            source,
        })
    }

    /// The input modality.
    pub fn modality(&self) -> Modality {
        self.modality
    }

    /// The deployed action `[a₂, a₆]` for one observation batch (the first row), clamped to
    /// [−1, 1] (the training range lies inside it).
    pub fn action(&self, obs: &ObsBatch) -> Result<[f64; 2]> {
        let g = Graph::no_grad(Par::Seq);
        let a = self
            .actor
            .act(&g, &self.ps, &obs.rgb, &obs.tactile, &obs.proprio)?;
        bounded_action(a.data()).ok_or(ReactiveError::NonFinite {
            what: "policy action",
            step: 0,
        })
    }
}

impl Policy for ReactivePolicy {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn source(&self) -> PolicySource {
        self.source.clone()
    }

    fn needs_rgb(&self) -> bool {
        true
    }

    fn act(&mut self, input: &PolicyInput<'_>) -> vtlift_sim::Result<Reply> {
        // Warm-up replies are ignored by the protocol; the history is kept by the caller.
        network_reply(&self.name, input, |obs| {
            self.action(obs).map_err(|e| e.to_string())
        })
    }
}

/// The reply of a network policy: the default while the protocol is warming up, otherwise
/// `action` on the stacked 3-frame history. Errors name the policy and the step.
pub fn network_reply(
    name: &str,
    input: &PolicyInput<'_>,
    action: impl FnOnce(&ObsBatch) -> std::result::Result<[f64; 2], String>,
) -> vtlift_sim::Result<Reply> {
    if !input.control_active {
        return Ok(Reply::default());
    }
    let err = |message: String| SimError::Data {
        origin: format!("policy `{name}` at t = {}", input.t),
        message,
    };
    let frames = input
        .history
        .frames()
        .map(|f| {
            f.rgb
                .as_deref()
                .map(|rgb| (rgb, &f.tactile, &f.proprio))
                .ok_or_else(|| err("a history frame has no image".into()))
        })
        .collect::<vtlift_sim::Result<Vec<_>>>()?;
    let obs = stack_frames(&frames).map_err(|e| err(e.to_string()))?;
    let action = action(&obs).map_err(err)?;
    Ok(Reply {
        action,
        ..Reply::default()
    })
}

/// The first two outputs as an action clamped to [−1, 1]; `None` when missing or not finite.
pub fn bounded_action(d: &[f32]) -> Option<[f64; 2]> {
    (d.len() >= 2 && d[..2].iter().all(|v| v.is_finite())).then(|| {
        [
            (d[0] as f64).clamp(-1.0, 1.0),
            (d[1] as f64).clamp(-1.0, 1.0),
        ]
    })
}

/// The directory of a reactive method under `models`: `models/<group>-s<k>/`.
pub fn method_dir(models: &Path, method: &str) -> Option<PathBuf> {
    let (algo, modality, seed) = parse_method(method)?;
    Some(models.join(method_dir_name(algo.as_str(), modality, seed)))
}

/// The concrete policy of a reactive method name (`bc-v`, `bc-vt`, `iql-v`, `iql-vt`, each
/// with an optional `-s<k>`), loaded from `models/<group>-s<k>/`; clone it for every
/// episode. `Ok(None)` when `method` is not a reactive method name; an error when it is but
/// the directory is missing, incomplete or holds another algorithm or modality.
pub fn load_reactive(method: &str, models: &Path) -> Result<Option<ReactivePolicy>> {
    let Some((algo, modality, seed)) = parse_method(method) else {
        return Ok(None);
    };
    let dir = models.join(method_dir_name(algo.as_str(), modality, seed));
    ReactivePolicy::load(&dir, method, algo, modality).map(Some)
}

/// [`load_reactive`] as a boxed [`Policy`].
pub fn load_reactive_policy(method: &str, models: &Path) -> Result<Option<Box<dyn Policy>>> {
    Ok(load_reactive(method, models)?.map(|p| Box::new(p) as Box<dyn Policy>))
}
