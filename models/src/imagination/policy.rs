//! WM-BC and WM-RL actors as [`vtlift_sim::policy::Policy`]s.
//!
//! Method names: `wm-bc-v`, `wm-bc-vt`, `wm-rl-v`, `wm-rl-vt`, optionally with a seed suffix
//! `-s<k>` (seed 0 without one). [`load_wm_policy`]`(name, MODELS)` reads
//! `MODELS/wm-<stage>-<m>-s<k>/` (`actor.safetensors`, `actor.json`) and the world model its
//! sidecar names (fingerprint checked). At every active query (t ≥ 44) the policy stacks the
//! 3-frame history like the training data ([`crate::reactive::stack_frames`]: oldest first,
//! front-padded from the first query at t = 42), encodes it with the frozen world model
//! (eval mode; the vision-only model zeroes normalised touch itself), and replies with the
//! actor's (a₂, a₆) in the training-action range. Warm-up queries (t = 42, 43) get the
//! default reply, which the protocol ignores.

use std::path::Path;

use vtlift_learning::{Graph, Par, ParamStore};
use vtlift_sim::policy::{Policy, PolicyInput, Reply};
use vtlift_sim::provenance::PolicySource;

use super::checkpoint::{load_actor_dir, method_dir_name, Stage};
use super::{ImaginationError, Result};
use crate::nets::{WmActor, WorldModel};
use crate::reactive::{bounded_action, network_reply, ObsBatch};
use crate::world_model::Modality;

/// Parses `wm-<bc|rl>-<v|vt>[-s<k>]` into (stage, modality, seed; 0 without a suffix).
pub fn parse_wm_method(name: &str) -> Option<(Stage, Modality, u64)> {
    let (base, seed) = crate::split_seed_suffix(name);
    let (stage, modality) = base.strip_prefix("wm-")?.split_once('-')?;
    Some((
        Stage::parse(stage)?,
        Modality::parse(modality)?,
        crate::method_seed(seed)?,
    ))
}

/// A trained imagined actor on its frozen world model. Cloning is cheap (tensors share
/// their buffers), so a method factory can clone one loaded policy.
#[derive(Clone, Debug)]
pub struct WmPolicy {
    name: String,
    wm: WorldModel,
    wm_ps: ParamStore,
    actor: WmActor,
    actor_ps: ParamStore,
    source: PolicySource,
}

impl WmPolicy {
    /// Loads the actor directory `dir`, checks that it holds `stage` on a `modality` world
    /// model, and loads that world model; `name` is the method name used in records.
    pub fn load(dir: &Path, name: &str, stage: Stage, modality: Modality) -> Result<Self> {
        let a = load_actor_dir(dir)?;
        if a.sidecar.stage != stage || a.sidecar.modality != modality {
            return Err(ImaginationError::Checkpoint {
                path: dir.to_path_buf(),
                reason: format!(
                    "holds wm-{}-{}, requested wm-{}-{}",
                    a.sidecar.stage.as_str(),
                    a.sidecar.modality.name(),
                    stage.as_str(),
                    modality.name()
                ),
            });
        }
        let wm = a.sidecar.world_model.load(dir)?;
        let actor_hash = crate::checkpoint_hash(&a.checkpoint)?;
        let mut p = Self::new(name, wm.wm, wm.ps, a.actor, a.ps);
        p.source = crate::learned_source(name, vec![actor_hash, wm.checkpoint]);
        Ok(p)
    }

    /// A policy from networks in memory (its provenance names no checkpoint files).
    pub fn new(
        name: &str,
        wm: WorldModel,
        wm_ps: ParamStore,
        actor: WmActor,
        actor_ps: ParamStore,
    ) -> Self {
        Self {
            name: name.to_string(),
            wm,
            wm_ps,
            actor,
            actor_ps,
            source: crate::learned_source(name, Vec::new()),
        }
    }

    /// The action `[a₂, a₆]` for the first row of an observation batch, clamped to [−1, 1]
    /// (the training range lies inside it).
    pub fn action(&self, obs: &ObsBatch) -> Result<[f64; 2]> {
        let g = Graph::no_grad(Par::Seq);
        let z = self
            .wm
            .encode(&g, &self.wm_ps, &obs.rgb, &obs.tactile, &obs.proprio, None)?;
        let d = self.actor.forward(&self.actor_ps, z)?.to_vec();
        bounded_action(&d).ok_or(ImaginationError::NonFinite {
            what: "policy action",
            step: 0,
        })
    }
}

impl Policy for WmPolicy {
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
        network_reply(&self.name, input, |obs| {
            self.action(obs).map_err(|e| e.to_string())
        })
    }
}

/// The policy of an imagined-actor method name (`wm-bc-v`, `wm-bc-vt`, `wm-rl-v`,
/// `wm-rl-vt`, each with an optional `-s<k>`), loaded from `models/wm-<stage>-<m>-s<k>/`.
/// `Ok(None)` when `method` is not such a name; an error when it is but the directory (or
/// its world model) is missing or malformed.
pub fn load_wm_policy(method: &str, models: &Path) -> Result<Option<Box<dyn Policy>>> {
    let Some((stage, modality, seed)) = parse_wm_method(method) else {
        return Ok(None);
    };
    let dir = models.join(method_dir_name(stage, modality, seed));
    Ok(Some(Box::new(WmPolicy::load(
        &dir, method, stage, modality,
    )?)))
}
