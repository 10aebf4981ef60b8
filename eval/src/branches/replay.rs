//! The common prefix: one reference run of the FFB collection policy per condition, and
//! verified independent replays of its stored actions.
//!
//! The reference runs the force-feedback collection policy under exactly the protocol's
//! rules (script action computed every step; policy queried at t = 42..134 with its
//! three-frame history, replies at 42 and 43 ignored; from t = 44 the executed action is the
//! script's a\[2\] and the feedback rate a\[6\], dims 0, 1, 3, 4, 5 zero), rendering the camera,
//! and stores its actions, every observation and a [`SimState`] after every action. It also
//! records the policy's action at each branch step (the base of the candidate grid).
//!
//! A branch never restores a snapshot: it resets a simulator afresh, replays the stored
//! actions (the script is still called every step, as in an episode) and compares every
//! observation and simulator state with the reference — RGB byte for byte, everything numeric
//! within a tolerance (the study's 1e-7). The first difference stops the run with a
//! [`ReplayMismatch`] naming the condition, prefix, observation index and quantity.
use super::error::{BranchError, ReplayMismatch, Result};
use vtlift_sim::condition::Condition;
use vtlift_sim::env::{LiftEnv, Observation};
use vtlift_sim::policy::{FfbPolicy, Frame, History, Policy, PolicyInput};
use vtlift_sim::protocol::{CONTROL_END, FIRST_QUERY, TAKEOVER};

/// The study's replay tolerance on numeric observations and simulator state.
pub const REPLAY_TOLERANCE: f64 = 1e-7;

/// The simulator state compared between a reference and a replay.
#[derive(Clone, Debug, PartialEq)]
pub struct SimState {
    /// Joint positions (rad, m): 7 arm joints, 2 fingers.
    pub qpos: [f64; 9],
    /// Joint velocities (rad/s, m/s).
    pub qvel: [f64; 9],
    /// Box centre (m, world) and quaternion xyzw, from the physics backend.
    pub cube_pose: [f64; 7],
    /// Box angular (rad/s) and linear (m/s) velocity, world.
    pub cube_velocity: [f64; 6],
    /// Gripper-rate state c (dimensionless, [−1, 1]²).
    pub gripper: [f64; 2],
    /// Simulated time (s).
    pub time: f64,
}

impl SimState {
    /// The current state of `env`'s simulator.
    pub fn of(env: &LiftEnv) -> SimState {
        let sim = env.sim();
        let b = sim.backend();
        let pose = b.cube_pose();
        let (c, q) = (pose.translation.vector, pose.rotation.quaternion().coords);
        let (w, v) = b.cube_velocity();
        SimState {
            qpos: b.qpos(),
            qvel: b.qvel(),
            cube_pose: [c.x, c.y, c.z, q.x, q.y, q.z, q.w],
            cube_velocity: [w.x, w.y, w.z, v.x, v.y, v.z],
            gripper: sim.gripper().state(),
            time: b.time(),
        }
    }

    fn quantities(&self) -> [(&'static str, &[f64]); 6] {
        [
            ("qpos", &self.qpos),
            ("qvel", &self.qvel),
            ("sim cube_pose", &self.cube_pose),
            ("sim cube_velocity", &self.cube_velocity),
            ("gripper state", &self.gripper),
            ("sim time", std::slice::from_ref(&self.time)),
        ]
    }
}

/// The numeric quantities of an observation, by name (flags as 0/1).
fn observation_quantities(o: &Observation) -> Vec<(&'static str, Vec<f64>)> {
    let b = |x: bool| if x { 1.0 } else { 0.0 };
    vec![
        ("tactile", o.tactile.to_vec()),
        ("proprio", o.proprio.to_vec()),
        ("height", vec![o.height]),
        ("support", vec![b(o.support)]),
        ("support_force", vec![o.support_force]),
        ("contact", o.contact.map(b).to_vec()),
        ("vertical_contact_force", o.vertical_contact_force.to_vec()),
        ("cube_pose", o.cube_pose.to_vec()),
        ("cube_velocity", o.cube_velocity.to_vec()),
        ("slip", vec![b(o.slip)]),
        ("success", vec![b(o.success)]),
        ("grasp", vec![b(o.grasp)]),
        ("phase", vec![o.phase as f64]),
        ("substep_normal_peak", o.substep_normal_peak.to_vec()),
        ("time", vec![o.time]),
        ("reward", vec![o.reward]),
    ]
}

/// Where the first difference between two recorded steps is.
#[derive(Clone, Debug, PartialEq)]
pub struct Difference {
    /// Quantity with component, e.g. `qvel[3]`.
    pub quantity: String,
    /// Reference value.
    pub reference: f64,
    /// Replayed value.
    pub replay: f64,
    /// Extra detail (RGB).
    pub detail: String,
}

/// Compares one replayed step with its reference: RGB byte-identical (both present or both
/// absent), every numeric quantity within `tol`. Returns the largest absolute numeric
/// difference, or the first quantity that fails (RGB first, then observation order, then
/// simulator state). A non-finite value on either side fails unless both are bit-equal.
pub fn compare_step(
    reference: (&Observation, &SimState),
    replay: (&Observation, &SimState),
    tol: f64,
) -> std::result::Result<f64, Difference> {
    let (ro, rs) = reference;
    let (po, ps) = replay;
    if ro.i != po.i {
        return Err(Difference {
            quantity: "observation index".into(),
            reference: ro.i as f64,
            replay: po.i as f64,
            detail: String::new(),
        });
    }
    match (&ro.rgb, &po.rgb) {
        (Some(a), Some(b)) => {
            if a.len() != b.len() {
                return Err(Difference {
                    quantity: "rgb length".into(),
                    reference: a.len() as f64,
                    replay: b.len() as f64,
                    detail: String::new(),
                });
            }
            let differing = a.iter().zip(b).filter(|(x, y)| x != y).count();
            if let Some(k) = a.iter().zip(b).position(|(x, y)| x != y) {
                let (px, ch) = (k / 3, k % 3);
                let side = vtlift_sim::env::IMAGE_SIZE;
                return Err(Difference {
                    quantity: "rgb".into(),
                    reference: a[k] as f64,
                    replay: b[k] as f64,
                    detail: format!(
                        "{differing} of {} bytes differ, first at byte {k} (row {}, column {}, channel {ch})",
                        a.len(),
                        px / side,
                        px % side
                    ),
                });
            }
        }
        (None, None) => {}
        (a, _) => {
            return Err(Difference {
                quantity: "rgb presence".into(),
                reference: a.is_some() as u8 as f64,
                replay: (!a.is_some()) as u8 as f64,
                detail: "one side rendered the camera and the other did not".into(),
            })
        }
    }
    let mut max_diff: f64 = 0.0;
    let mut check = |name: &str, a: &[f64], b: &[f64]| -> std::result::Result<(), Difference> {
        for (k, (x, y)) in a.iter().zip(b).enumerate() {
            let d = (x - y).abs();
            let same_bits = x.to_bits() == y.to_bits();
            if !same_bits && !(d <= tol) {
                return Err(Difference {
                    quantity: format!("{name}[{k}]"),
                    reference: *x,
                    replay: *y,
                    detail: String::new(),
                });
            }
            if !same_bits {
                max_diff = max_diff.max(d);
            }
        }
        Ok(())
    };
    for ((name, a), (_, b)) in observation_quantities(ro)
        .into_iter()
        .zip(observation_quantities(po))
    {
        check(name, &a, &b)?;
    }
    for ((name, a), (_, b)) in rs.quantities().into_iter().zip(ps.quantities()) {
        check(name, a, b)?;
    }
    Ok(max_diff)
}

/// The reference run of a condition's common prefix.
#[derive(Clone, Debug)]
pub struct ReferencePrefix {
    /// The condition.
    pub condition: Condition,
    /// The executed actions 0..len.
    pub actions: Vec<[f64; 7]>,
    /// obs\[0\]..=obs\[len\], rendered.
    pub observations: Vec<Observation>,
    /// The simulator state after each of those observations.
    pub states: Vec<SimState>,
    /// `(t, action)`: the prefix policy's action at each requested branch step t (the base
    /// of that state's candidates), computed from obs\[t\] exactly as if it were executed.
    pub bases: Vec<(usize, [f64; 7])>,
}

impl ReferencePrefix {
    /// The base action at branch step `t`, if it was requested.
    pub fn base(&self, t: usize) -> Option<[f64; 7]> {
        self.bases.iter().find(|(s, _)| *s == t).map(|(_, a)| *a)
    }

    /// Number of actions in the stored prefix.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Whether no action is stored.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }
}

fn sim_err(c: &Condition) -> impl FnOnce(vtlift_sim::SimError) -> BranchError + '_ {
    move |source| BranchError::Sim {
        episode_id: c.episode_id.clone(),
        source,
    }
}

/// Runs the FFB collection policy on `condition` for `len` actions (rendering the camera),
/// recording everything, and the policy's action at every step in `branch_steps` (each
/// ≤ `len`; a branch step needs t ≥ 44 so that the policy's reply is executed).
pub fn reference_prefix(
    env: &mut LiftEnv,
    condition: &Condition,
    len: usize,
    branch_steps: &[usize],
) -> Result<ReferencePrefix> {
    if let Some(&t) = branch_steps
        .iter()
        .find(|&&t| t > len || !(TAKEOVER..CONTROL_END).contains(&t))
    {
        return Err(BranchError::Config(format!(
            "branch step {t} must lie in {TAKEOVER}..{CONTROL_END} and not after the prefix length {len}"
        )));
    }
    env.set_render(true);
    let mut policy = FfbPolicy;
    policy.reset();
    let mut obs = vec![env.reset(condition).map_err(sim_err(condition))?];
    let mut states = vec![SimState::of(env)];
    let mut actions = Vec::with_capacity(len);
    let mut bases = Vec::new();
    let mut history = History::new();
    for t in 0..=len {
        let last = obs.last().expect("obs[0] exists");
        let script = env.script_action(last);
        let mut action = script;
        if (FIRST_QUERY..CONTROL_END).contains(&t) {
            history.push(Frame::from_view(&last.policy_view()));
            let reply = policy
                .act(&PolicyInput {
                    t,
                    control_active: t >= TAKEOVER,
                    history: &history,
                    script_action: &script,
                })
                .map_err(sim_err(condition))?;
            if t >= TAKEOVER {
                action = [0.0; 7];
                action[2] = reply.action[0];
                action[6] = reply.action[1];
            }
        }
        if branch_steps.contains(&t) {
            bases.push((t, action));
        }
        if t == len {
            break;
        }
        let next = env.step(&action).map_err(sim_err(condition))?;
        actions.push(action);
        obs.push(next);
        states.push(SimState::of(env));
    }
    Ok(ReferencePrefix {
        condition: condition.clone(),
        actions,
        observations: obs,
        states,
        bases,
    })
}

/// What a verified replay produced.
#[derive(Clone, Debug)]
pub struct VerifiedReplay {
    /// The last replayed observation (obs\[actions.len()\]).
    pub last: Observation,
    /// Largest absolute numeric difference seen (0 when bit-identical).
    pub max_abs_difference: f64,
    /// Observations compared (actions + 1).
    pub compared: usize,
}

/// Resets `env` to `condition`, replays `actions` (calling the script each step, rendering)
/// and compares every observation and simulator state with `reference` (RGB exactly, numbers
/// within `tol`). `prefix` only labels the error. On return the environment stands at the
/// end of the replay, ready for the branch's own actions.
pub fn replay_verified(
    env: &mut LiftEnv,
    condition: &Condition,
    actions: &[[f64; 7]],
    reference: &ReferencePrefix,
    prefix: usize,
    tol: f64,
) -> Result<VerifiedReplay> {
    if actions.len() > reference.len() {
        return Err(BranchError::Config(format!(
            "replay of {} actions against a reference of {}",
            actions.len(),
            reference.len()
        )));
    }
    env.set_render(true);
    let mismatch = |step: usize, d: Difference| ReplayMismatch {
        episode_id: reference.condition.episode_id.clone(),
        seed: reference.condition.seed,
        prefix,
        step,
        quantity: d.quantity,
        reference: d.reference,
        replay: d.replay,
        detail: d.detail,
        tolerance: tol,
    };
    let mut obs = env.reset(condition).map_err(sim_err(condition))?;
    let mut max_diff = 0.0f64;
    let mut check = |env: &LiftEnv, o: &Observation, i: usize| -> Result<()> {
        let d = compare_step(
            (&reference.observations[i], &reference.states[i]),
            (o, &SimState::of(env)),
            tol,
        )
        .map_err(|d| mismatch(i, d))?;
        max_diff = max_diff.max(d);
        Ok(())
    };
    check(env, &obs, 0)?;
    for (t, a) in actions.iter().enumerate() {
        let _ = env.script_action(&obs);
        obs = env.step(a).map_err(sim_err(condition))?;
        check(env, &obs, t + 1)?;
    }
    Ok(VerifiedReplay {
        last: obs,
        max_abs_difference: max_diff,
        compared: actions.len() + 1,
    })
}
