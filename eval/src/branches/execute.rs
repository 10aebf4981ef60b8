//! Executing the branches: per condition one reference prefix, then for every prefix
//! length and candidate an independent fresh replay followed by the candidate's five actions.
//!
//! Work is spread over a rayon pool (one simulator per worker); every branch is computed
//! from its own reset, so results do not depend on the number of threads or their order.
use super::candidates::{candidate_grid, distinct_count, Candidate, BRANCH_STEPS, N_CANDIDATES};
use super::error::{BranchError, Result};
use super::replay::{reference_prefix, replay_verified, ReferencePrefix, REPLAY_TOLERANCE};
use rayon::prelude::*;
use vtlift_sim::backend::{BackendKind, Engine};
use vtlift_sim::condition::Condition;
use vtlift_sim::env::{LiftEnv, Observation};
use vtlift_sim::policy::Frame;
use vtlift_sim::protocol::HISTORY;

/// The study's branch steps: prefix lengths (actions replayed before the branch).
pub const STUDY_PREFIXES: [usize; 3] = [44, 78, 112];

/// How to execute the branches.
#[derive(Clone, Debug)]
pub struct ExecConfig {
    /// Prefix lengths (each in 44..=130, so the five branch actions stay in the intervention).
    pub prefixes: Vec<usize>,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Physics engine.
    pub backend: Engine,
    /// Numeric replay tolerance (the study's 1e-7).
    pub tolerance: f64,
    /// Where the counts of prefixes and branches go.
    pub progress: crate::progress::Progress,
    /// Keep each condition's states and branches as a unit file in this folder, reused
    /// while its key (behaviour version, engine, physics, condition, prefixes, tolerance)
    /// matches; `None`: compute everything in memory.
    pub units: Option<std::path::PathBuf>,
    /// Execute only this shard's conditions (needs `units`); [`execute_all`] then returns
    /// just those.
    pub shard: Option<crate::runner::Shard>,
}

impl Default for ExecConfig {
    fn default() -> Self {
        ExecConfig {
            prefixes: STUDY_PREFIXES.to_vec(),
            threads: 0,
            backend: Engine::from(BackendKind::Rapier),
            tolerance: REPLAY_TOLERANCE,
            progress: Default::default(),
            units: None,
            shard: None,
        }
    }
}

/// One prefix state: a condition after `prefix` common actions, and its candidate grid.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct BranchState {
    /// Index of the condition (environment) in the run's condition list.
    pub env: usize,
    /// The condition.
    pub condition: Condition,
    /// Prefix length = zero-based action index of the branch's first action.
    pub prefix: usize,
    /// The prefix policy's action at the branch step.
    pub base: [f64; 7],
    /// The nine candidates around it.
    pub grid: [Candidate; N_CANDIDATES],
    /// The last three pre-branch observations' policy frames (obs\[prefix − 2..=prefix\],
    /// oldest first, with RGB).
    pub frames: Vec<Frame>,
    /// obs\[prefix\] (with RGB): the branch's starting observation.
    pub current: Observation,
    /// Largest per-finger substep normal peak over obs\[0..=prefix\] (N).
    pub prebranch_peak: f64,
}

impl BranchState {
    /// Whether the prefix itself already exceeded `budget` (such states are left out of the
    /// selection metrics).
    pub fn prebranch_violation(&self, budget: f64) -> bool {
        self.prebranch_peak > budget
    }
}

/// What one executed branch produced: the five observations after its actions.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ExecutedBranch {
    /// Index of its state in [`BranchData::states`].
    pub state: usize,
    /// Candidate index 0..9.
    pub candidate: usize,
    /// Per-step, per-finger substep normal peak over each branch action (N).
    pub peaks: [[f64; 2]; BRANCH_STEPS],
    /// Endpoint tactile reading after each branch action (N; six channels).
    pub tactile: [[f64; 6]; BRANCH_STEPS],
    /// Box height above its initial centre after each branch action (m).
    pub heights: [f64; BRANCH_STEPS],
    /// Largest absolute numeric prefix-replay difference (0 when bit-identical).
    pub replay_max_abs_difference: f64,
    /// Observations compared during the prefix replay.
    pub replay_compared: usize,
}

impl ExecutedBranch {
    /// Endpoint normals (N) per step and finger: tactile channels 0 and 3.
    pub fn normals(&self) -> [[f64; 2]; BRANCH_STEPS] {
        self.tactile.map(|t| [t[0], t[3]])
    }

    /// Largest peak over the five steps and both fingers (N).
    pub fn worst_peak(&self) -> f64 {
        self.peaks
            .iter()
            .flatten()
            .fold(f64::NEG_INFINITY, |m, &p| m.max(p))
    }
}

/// Every state and executed branch of a run (branches state-major, candidates in order).
#[derive(Clone, Debug)]
pub struct BranchData {
    /// The conditions, in run order.
    pub conditions: Vec<Condition>,
    /// Prefix states, condition-major then prefix.
    pub states: Vec<BranchState>,
    /// Branches, `states.len() × 9`, state-major.
    pub branches: Vec<ExecutedBranch>,
}

impl BranchData {
    /// The nine branches of state `s`.
    pub fn branches_of(&self, s: usize) -> &[ExecutedBranch] {
        &self.branches[s * N_CANDIDATES..(s + 1) * N_CANDIDATES]
    }

    /// Distinct state–action branches after clipping duplicates.
    pub fn distinct_branches(&self) -> usize {
        self.states.iter().map(|s| distinct_count(&s.grid)).sum()
    }
}

fn new_env(kind: impl Into<vtlift_sim::backend::Engine>) -> std::result::Result<LiftEnv, String> {
    LiftEnv::new(kind, true).map_err(|e| e.to_string())
}

fn env_or_err<'a>(
    env: &'a mut std::result::Result<LiftEnv, String>,
    c: &Condition,
) -> Result<&'a mut LiftEnv> {
    env.as_mut().map_err(|e| {
        BranchError::Config(format!(
            "could not build the simulator for {}: {e}",
            c.episode_id
        ))
    })
}

/// Builds the state of prefix `prefix` from its reference.
fn state_of(env: usize, r: &ReferencePrefix, prefix: usize) -> Result<BranchState> {
    let base = r
        .base(prefix)
        .ok_or_else(|| BranchError::Config(format!("no base action recorded at step {prefix}")))?;
    let current = r.observations[prefix].clone();
    let frames = (prefix + 1 - HISTORY..=prefix)
        .map(|i| Frame::from_view(&r.observations[i].policy_view()))
        .collect();
    let prebranch_peak = r.observations[..=prefix]
        .iter()
        .flat_map(|o| o.substep_normal_peak)
        .fold(0.0f64, f64::max);
    Ok(BranchState {
        env,
        condition: r.condition.clone(),
        prefix,
        base,
        grid: candidate_grid(base[2], base[6]),
        frames,
        current,
        prebranch_peak,
    })
}

/// Executes one branch: fresh reset, verified replay of `prefix` reference actions, then the
/// candidate's action for five steps.
pub fn execute_branch(
    env: &mut LiftEnv,
    reference: &ReferencePrefix,
    prefix: usize,
    candidate: &Candidate,
    tol: f64,
) -> Result<ExecutedBranch> {
    let c = &reference.condition;
    let replay = replay_verified(env, c, &reference.actions[..prefix], reference, prefix, tol)?;
    env.set_render(false);
    let mut obs = replay.last;
    let mut out = ExecutedBranch {
        state: 0,
        candidate: candidate.index,
        peaks: [[0.0; 2]; BRANCH_STEPS],
        tactile: [[0.0; 6]; BRANCH_STEPS],
        heights: [0.0; BRANCH_STEPS],
        replay_max_abs_difference: replay.max_abs_difference,
        replay_compared: replay.compared,
    };
    for k in 0..BRANCH_STEPS {
        let _ = env.script_action(&obs);
        obs = env
            .step(&candidate.action)
            .map_err(|source| BranchError::Sim {
                episode_id: c.episode_id.clone(),
                source,
            })?;
        out.peaks[k] = obs.substep_normal_peak;
        out.tactile[k] = obs.tactile;
        out.heights[k] = obs.height;
    }
    Ok(out)
}

/// One condition's share of [`BranchData`], as stored in a unit file (state indices local).
#[derive(serde::Serialize, serde::Deserialize)]
struct Unit {
    key: String,
    states: Vec<BranchState>,
    branches: Vec<ExecutedBranch>,
}

fn unit_key(c: &Condition, cfg: &ExecConfig, physics: &str) -> String {
    let text = format!(
        "{}\n{}\n{physics}\n{}\n{:?}\n{:?}",
        vtlift_sim::provenance::BEHAVIOUR_VERSION,
        cfg.backend.name(),
        serde_json::to_string(c).expect("conditions serialise"),
        cfg.prefixes,
        cfg.tolerance
    );
    vtlift_files::sha256_hex(text.as_bytes())
}

/// Runs the references and all `conditions × prefixes × 9` branches; with `cfg.units`,
/// per condition through its unit file (reused when its key matches, written otherwise),
/// and with `cfg.shard` only that shard's conditions. The result is the same whichever
/// conditions came from unit files: every branch is computed from its own reset.
pub fn execute_all(conditions: &[Condition], cfg: &ExecConfig) -> Result<BranchData> {
    let Some(dir) = &cfg.units else {
        if cfg.shard.is_some() {
            return Err(BranchError::Config("a shard needs a units folder".into()));
        }
        return execute_fresh(conditions, cfg);
    };
    let physics = vtlift_sim::Sim::new(cfg.backend.clone())
        .map_err(|e| BranchError::Config(e.to_string()))?
        .physics_sha256();
    let path = |c: &Condition| dir.join(format!("{}.json", c.episode_id));
    let keys: Vec<String> = conditions
        .iter()
        .map(|c| unit_key(c, cfg, &physics))
        .collect();
    let mut units: Vec<Option<Unit>> = conditions
        .iter()
        .zip(&keys)
        .map(|(c, k)| {
            std::fs::read_to_string(path(c))
                .ok()
                .and_then(|t| serde_json::from_str::<Unit>(&t).ok())
                .filter(|u| &u.key == k)
        })
        .collect();
    let todo: Vec<usize> = (0..conditions.len())
        .filter(|&i| units[i].is_none() && crate::runner::owns(cfg.shard, i))
        .collect();
    if !todo.is_empty() {
        let subset: Vec<Condition> = todo.iter().map(|&i| conditions[i].clone()).collect();
        let fresh = execute_fresh(&subset, cfg)?;
        for (j, &i) in todo.iter().enumerate() {
            let local: Vec<usize> = (0..fresh.states.len())
                .filter(|&s| fresh.states[s].env == j)
                .collect();
            let states = local
                .iter()
                .map(|&s| BranchState {
                    env: 0,
                    ..fresh.states[s].clone()
                })
                .collect();
            let branches = fresh
                .branches
                .iter()
                .filter_map(|b| {
                    local
                        .iter()
                        .position(|&s| s == b.state)
                        .map(|k| ExecutedBranch {
                            state: k,
                            ..b.clone()
                        })
                })
                .collect();
            let u = Unit {
                key: keys[i].clone(),
                states,
                branches,
            };
            let text = serde_json::to_string(&u).expect("units serialise");
            vtlift_files::write_atomic(path(&conditions[i]), text.as_bytes())
                .map_err(|e| BranchError::Config(e.to_string()))?;
            units[i] = Some(u);
        }
    }
    // Assemble in condition order: env = condition index, state indices made global.
    let mut data = BranchData {
        conditions: Vec::new(),
        states: Vec::new(),
        branches: Vec::new(),
    };
    for (i, u) in units.into_iter().enumerate() {
        let Some(u) = u else { continue };
        let (env, base) = (data.conditions.len(), data.states.len());
        data.conditions.push(conditions[i].clone());
        data.states
            .extend(u.states.into_iter().map(|s| BranchState { env, ..s }));
        data.branches
            .extend(u.branches.into_iter().map(|b| ExecutedBranch {
                state: base + b.state,
                ..b
            }));
    }
    if cfg.shard.is_none() && data.conditions.len() != conditions.len() {
        return Err(BranchError::Config("a condition's unit is missing".into()));
    }
    Ok(data)
}

fn execute_fresh(conditions: &[Condition], cfg: &ExecConfig) -> Result<BranchData> {
    if conditions.is_empty() {
        return Err(BranchError::Config("no conditions".into()));
    }
    let max_prefix = *cfg
        .prefixes
        .iter()
        .max()
        .ok_or_else(|| BranchError::Config("no prefix lengths".into()))?;
    if let Some(p) = cfg.prefixes.iter().find(|&&p| !(44..=130).contains(&p)) {
        return Err(BranchError::Config(format!(
            "prefix {p}: branches start at 44..=130 so that all five actions are method-controlled"
        )));
    }
    let pool = vtlift_models::pool(cfg.threads).map_err(|e| BranchError::Config(e.to_string()))?;
    pool.install(|| {
        let b = &cfg.progress;
        b.start("reference prefixes", "", conditions.len());
        let refs: Vec<ReferencePrefix> = conditions
            .par_iter()
            .map_init(
                || new_env(cfg.backend.clone()),
                |env, c| {
                    let env = env_or_err(env, c)?;
                    let r = reference_prefix(env, c, max_prefix, &cfg.prefixes)?;
                    b.inc();
                    Ok(r)
                },
            )
            .collect::<Result<_>>()?;
        b.finish();
        let mut states = Vec::new();
        for (e, r) in refs.iter().enumerate() {
            for &p in &cfg.prefixes {
                states.push(state_of(e, r, p)?);
            }
        }
        let jobs: Vec<(usize, usize)> = (0..states.len())
            .flat_map(|s| (0..N_CANDIDATES).map(move |k| (s, k)))
            .collect();
        b.start("branches", "", jobs.len());
        let branches: Vec<ExecutedBranch> = jobs
            .par_iter()
            .map_init(
                || new_env(cfg.backend.clone()),
                |env, &(s, k)| {
                    let st = &states[s];
                    let env = env_or_err(env, &st.condition)?;
                    let mut x =
                        execute_branch(env, &refs[st.env], st.prefix, &st.grid[k], cfg.tolerance)?;
                    x.state = s;
                    b.inc();
                    Ok(x)
                },
            )
            .collect::<Result<_>>()?;
        b.finish();
        Ok(BranchData {
            conditions: conditions.to_vec(),
            states,
            branches,
        })
    })
}
