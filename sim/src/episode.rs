//! Running one protocol episode: the common approach, the method's intervention, the common
//! lowering, and the per-episode record.
use crate::condition::{Condition, Domain};
use crate::env::{LiftEnv, Observation};
use crate::error::{Result, SimError};
use crate::policy::{Frame, History, Policy, PolicyInput};
use crate::protocol::outcome::Outcome;
use crate::protocol::{self, CONTROL_END, FIRST_QUERY, HORIZON, TAKEOVER};
use crate::provenance::Provenance;
use serde::{Deserialize, Serialize};

/// Forces seen during one 0.002 s substep.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SubstepForces {
    /// Tactile reading after the substep (N).
    pub tactile: [f64; 6],
    /// Table support force (N).
    pub support_n: f64,
    /// Finger actuator forces (N).
    pub actuator_n: [f64; 2],
}

/// Everything an episode produced, for recordings and datasets.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// The condition.
    pub condition: Condition,
    /// Method name.
    pub method: String,
    /// Physics engine.
    pub backend: String,
    /// obs\[0\]..=obs\[150\] (with images when rendered).
    pub observations: Vec<Observation>,
    /// The 150 executed actions.
    pub actions: Vec<[f64; 7]>,
    /// 150 × 25 substep force samples.
    pub substeps: Vec<Vec<SubstepForces>>,
    /// What produced it (absent in recordings of versions before provenance).
    pub provenance: Option<Provenance>,
    /// `(t, decision)` for every active action whose policy reported one
    /// ([`Policy::last_decision`]); not part of MCAP recordings.
    pub decisions: Vec<(usize, serde_json::Value)>,
    /// The teaching close-ups of obs\[0\]..=obs\[150\] with force arrows
    /// ([`LiftEnv::render_teaching`]), when [`RunOptions::teaching_view`] asked for them; not
    /// part of MCAP recordings.
    pub teaching_frames: Vec<Vec<u8>>,
    /// `(t, [a₂, a₆])` at every active action: what [`RunOptions::shadow`] would have done in
    /// the same state (never executed); empty without one. Not part of MCAP recordings.
    pub shadow_actions: Vec<(usize, [f64; 2])>,
}

impl Trajectory {
    /// The largest per-finger normal force of the episode (N, the larger of the two fingers'
    /// sums) and the substep it came in (counted from the first action, 25 per action).
    pub fn peak_substep(&self) -> (f64, usize) {
        let mut peak = (0.0f64, 0usize);
        for (t, subs) in self.substeps.iter().enumerate() {
            for (j, s) in subs.iter().enumerate() {
                let n = s.tactile[0].max(s.tactile[3]);
                if n > peak.0 {
                    peak = (n, t * subs.len() + j);
                }
            }
        }
        peak
    }
}

/// One line of `episodes.jsonl`: identity, outcomes and counters of one execution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Method name (e.g. `ffb`, `wm-rl-vt-s0`).
    pub method: String,
    /// Method group for tables (seed replicates share a group; e.g. `wm-rl-vt`).
    pub group: String,
    /// Domain of the condition.
    pub domain: Domain,
    /// Index within the domain.
    pub index: usize,
    /// Environment seed.
    pub seed: u64,
    /// Episode id (e.g. `id_000`).
    pub episode_id: String,
    /// Box geometry key.
    pub geometry: String,
    /// Physics engine.
    pub backend: String,
    /// Outcomes.
    #[serde(flatten)]
    pub outcome: Outcome,
    /// Active steps at which the measured-force guard acted.
    pub guard_interventions: usize,
    /// Active steps at which a model-assisted selector fell back to its base.
    pub model_fallbacks: usize,
    /// The condition's parameters.
    pub params: Condition,
    /// FNV-1a hash of the numeric trajectory (observations and actions), hex.
    pub trajectory_hash: String,
    /// What produced it (absent in records of versions before provenance).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
}

/// A change to the tactile stream the policy sees (not the physics), e.g. the stress test's
/// injected sensor error. Called for every observation index from 42 on, before the policy
/// sees it.
pub trait TactileFilter {
    /// Modifies the tactile reading of observation `i` in place.
    fn apply(&mut self, i: usize, tactile: &mut [f64; 6]);
}

/// Options of one run.
#[derive(Default)]
pub struct RunOptions<'a> {
    /// Keep the full trajectory (images, substeps) for recording.
    pub trajectory: bool,
    /// Change what the policy sees of the tactile stream.
    pub tactile_filter: Option<&'a mut dyn TactileFilter>,
    /// Table group name (defaults to the method name).
    pub group: Option<String>,
    /// With `trajectory`, skip the camera (substep forces and numeric observations only).
    pub no_images: bool,
    /// With `trajectory`, also render the teaching close-up with force arrows at every
    /// observation ([`Trajectory::teaching_frames`]).
    pub teaching_view: bool,
    /// With `trajectory`, a second policy asked at every query with the same input as the
    /// executed one (its replies are recorded in [`Trajectory::shadow_actions`], never
    /// executed): e.g. the reactive base beside a learned actor.
    pub shadow: Option<&'a mut dyn Policy>,
    /// Further inputs that shape the run (e.g. a stress bank's fingerprint), recorded in
    /// [`Provenance::extra`].
    pub extra_provenance: std::collections::BTreeMap<String, String>,
}

/// An executed episode.
pub struct Episode {
    /// The record.
    pub record: EpisodeRecord,
    /// The trajectory, if requested.
    pub trajectory: Option<Trajectory>,
}

/// FNV-1a hash of the numeric trajectory (tactile, proprioception, box pose, height, actions).
pub fn hash_trajectory(obs: &[Observation], actions: &[[f64; 7]]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: f64| {
        for b in v.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01B3);
        }
    };
    for o in obs {
        o.tactile
            .iter()
            .chain(o.proprio.iter())
            .chain(o.cube_pose.iter())
            .for_each(|v| eat(*v));
        eat(o.height);
    }
    for a in actions {
        a.iter().for_each(|v| eat(*v));
    }
    format!("{h:016x}")
}

fn check_reply(policy: &str, t: usize, a: &[f64; 2]) -> Result<()> {
    for (k, v) in a.iter().enumerate() {
        if !v.is_finite() {
            return Err(SimError::NonFinite {
                what: "policy reply",
                index: k,
                value: *v,
            });
        }
        if v.abs() > 1.0 + 1e-9 {
            return Err(SimError::Data {
                origin: format!("policy `{policy}` at t = {t}"),
                message: format!("reply component {k} = {v} is outside [-1, 1]"),
            });
        }
    }
    Ok(())
}

/// Runs one episode of `policy` on `condition`.
pub fn run_episode(
    env: &mut LiftEnv,
    policy: &mut dyn Policy,
    condition: &Condition,
    mut opts: RunOptions<'_>,
) -> Result<Episode> {
    let name = policy.name();
    let mut shadow = opts.shadow.take().filter(|_| opts.trajectory);
    let shadow_rgb = shadow.as_deref().is_some_and(|s| s.needs_rgb());
    env.set_render(policy.needs_rgb() || shadow_rgb || (opts.trajectory && !opts.no_images));
    env.set_teaching_view(opts.trajectory && opts.teaching_view);
    policy.reset();
    if let Some(s) = shadow.as_deref_mut() {
        s.reset();
    }
    let mut shadow_actions = Vec::new();
    let mut obs = vec![env.reset(condition)?];
    let mut teaching_frames: Vec<Vec<u8>> = env.render_teaching().into_iter().collect();
    let mut actions = Vec::with_capacity(HORIZON);
    let mut substeps = Vec::with_capacity(if opts.trajectory { HORIZON } else { 0 });
    let mut history = History::new();
    let (mut guards, mut fallbacks) = (0, 0);
    let mut decisions = Vec::new();
    for t in 0..HORIZON {
        let last = obs.last().expect("at least obs[0]");
        let script = env.script_action(last);
        let mut action = script;
        if (FIRST_QUERY..CONTROL_END).contains(&t) {
            let mut frame = Frame::from_view(&last.policy_view());
            if let Some(f) = opts.tactile_filter.as_deref_mut() {
                f.apply(last.i, &mut frame.tactile);
            }
            history.push(frame);
            let active = t >= TAKEOVER;
            let input = PolicyInput {
                t,
                control_active: active,
                history: &history,
                script_action: &script,
            };
            let reply = policy.act(&input)?;
            if let Some(s) = shadow.as_deref_mut() {
                let r = s.act(&input)?;
                if active {
                    shadow_actions.push((t, r.action));
                }
            }
            if active {
                if opts.trajectory {
                    if let Some(d) = policy.last_decision() {
                        decisions.push((t, d));
                    }
                }
                check_reply(&name, t, &reply.action)?;
                action = [0.0; 7];
                action[2] = reply.action[0];
                action[6] = reply.action[1];
                guards += reply.guard_intervened as usize;
                fallbacks += reply.model_fallback as usize;
            }
        }
        debug_assert!(
            !protocol::in_intervention(t)
                || protocol::ZEROED_DIMS.iter().all(|&d| action[d] == 0.0)
        );
        let mut forces = Vec::with_capacity(if opts.trajectory { 25 } else { 0 });
        let next = env.step_with(&action, |s| {
            if opts.trajectory {
                forces.push(SubstepForces {
                    tactile: s.tactile.values,
                    support_n: s.tactile.support_force,
                    actuator_n: s.finger_forces_n,
                });
            }
        })?;
        if opts.trajectory {
            substeps.push(forces);
        }
        teaching_frames.extend(env.render_teaching());
        actions.push(action);
        obs.push(next);
    }
    let outcome = Outcome::of(&obs, condition.force_budget);
    let backend = env.sim().backend().name();
    let mut provenance = Provenance::new(
        policy.source(),
        condition,
        backend,
        &env.sim().physics_sha256(),
    );
    provenance.extra = opts.extra_provenance.clone();
    let record = EpisodeRecord {
        method: name.clone(),
        group: opts.group.clone().unwrap_or_else(|| name.clone()),
        domain: condition.domain,
        index: condition.index,
        seed: condition.seed,
        episode_id: condition.episode_id.clone(),
        geometry: condition.geometry.clone(),
        backend: backend.into(),
        outcome,
        guard_interventions: guards,
        model_fallbacks: fallbacks,
        params: condition.clone(),
        trajectory_hash: hash_trajectory(&obs, &actions),
        provenance: Some(provenance),
    };
    let trajectory = opts.trajectory.then(|| Trajectory {
        condition: condition.clone(),
        method: name,
        backend: record.backend.clone(),
        observations: obs,
        actions,
        substeps,
        provenance: record.provenance.clone(),
        decisions,
        teaching_frames,
        shadow_actions,
    });
    env.set_teaching_view(false);
    Ok(Episode { record, trajectory })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_substep_finds_either_fingers_largest_normal() {
        let forces = |n1: f64, n2: f64| SubstepForces {
            tactile: [n1, 9.0, 9.0, n2, 9.0, 9.0],
            ..Default::default()
        };
        let mut substeps = vec![vec![forces(1.0, 0.5); 25]; 3];
        substeps[1][7] = forces(0.2, 4.0);
        substeps[2][3] = forces(3.9, 0.0);
        let tr = Trajectory {
            condition: crate::condition::study_test_conditions()[0].clone(),
            method: "ffb".into(),
            backend: "rapier".into(),
            observations: vec![],
            actions: vec![],
            substeps,
            provenance: None,
            decisions: vec![],
            teaching_frames: vec![],
            shadow_actions: vec![],
        };
        assert_eq!(tr.peak_substep(), (4.0, 25 + 7));
    }
}
