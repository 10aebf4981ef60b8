//! Small scripted experiments on the simulator, for people who want to poke the physics
//! (`vtlift sim hold`, `vtlift sim lift`) and for the physics-contract tests.
//!
//! Each runs the study's common approach (the grip site flies to 6.5 cm above the grasp target,
//! then down to it, gripper open, actions 0–43), then its own gripper and arm schedule.
use crate::condition::Condition;
use crate::error::Result;
use crate::sim::{Sim, Substep};
use serde::Serialize;

/// Actions of the common approach.
pub const APPROACH_ACTIONS: usize = 44;

/// The study's Cartesian tracking action toward a grip-site target (world, m):
/// clip(12 (target − eef), ±0.6) on dims 0–2, zero rotation, gripper `grip`.
pub fn track(sim: &Sim, target: [f64; 3], grip: f64) -> [f64; 7] {
    let p = sim.grip_site_pose().translation.vector;
    let mut a = [0.0; 7];
    for k in 0..3 {
        a[k] = (12.0 * (target[k] - p[k])).clamp(-0.6, 0.6);
    }
    a[6] = grip;
    a
}

/// Resets and runs the common approach (actions 0–43: 6.5 cm above the target for 22 actions,
/// then at the target, gripper opening).
pub fn approach(sim: &mut Sim, condition: &Condition) -> Result<()> {
    sim.reset(condition)?;
    let g = condition.grasp_target();
    for t in 0..APPROACH_ACTIONS {
        let z = if t < 22 { g[2] + 0.065 } else { g[2] };
        let a = track(sim, [g[0], g[1], z], -1.0);
        sim.step_action(&a, |_| {})?;
    }
    Ok(())
}

/// One action of an experiment trace: the action, and the substeps it produced.
#[derive(Clone, Debug, Serialize)]
pub struct ActionTrace {
    /// Action index since reset.
    pub t: usize,
    /// The executed action.
    pub action: [f64; 7],
    /// Box height above its initial centre after the action (m).
    pub cube_height_m: f64,
    /// Grip-site height (m, world z).
    pub site_z_m: f64,
    /// Finger joint positions (m).
    pub finger_q_m: [f64; 2],
    /// Per-substep tactile readings `[F1n, F1t1, F1t2, F2n, F2t1, F2t2]` (N).
    pub substep_tactile_n: Vec<[f64; 6]>,
    /// Per-substep table support force (N).
    pub substep_support_n: Vec<f64>,
}

fn record(sim: &mut Sim, t: usize, action: [f64; 7], out: &mut Vec<ActionTrace>) -> Result<()> {
    let mut tac = Vec::with_capacity(25);
    let mut sup = Vec::with_capacity(25);
    sim.step_action(&action, |s: &Substep| {
        tac.push(s.tactile.values);
        sup.push(s.tactile.support_force);
    })?;
    let q = sim.backend().qpos();
    out.push(ActionTrace {
        t,
        action,
        cube_height_m: sim.cube_height(),
        site_z_m: sim.grip_site_pose().translation.vector.z,
        finger_q_m: [q[7], q[8]],
        substep_tactile_n: tac,
        substep_support_n: sup,
    });
    Ok(())
}

/// Approach, then close at gripper rate `rate` for `actions` actions while holding the arm
/// at the grasp target. Returns the closing phase's trace.
pub fn hold(
    sim: &mut Sim,
    condition: &Condition,
    rate: f64,
    actions: usize,
) -> Result<Vec<ActionTrace>> {
    approach(sim, condition)?;
    let g = condition.grasp_target();
    let mut out = Vec::with_capacity(actions);
    for k in 0..actions {
        let a = track(sim, g, rate);
        record(sim, APPROACH_ACTIONS + k, a, &mut out)?;
    }
    Ok(out)
}

/// Approach, close at full rate for `close` actions, lift the grip-site target by `lift_m`
/// over 20 actions, then hold for `hold` actions. Returns the trace after the approach.
pub fn lift(
    sim: &mut Sim,
    condition: &Condition,
    close: usize,
    lift_m: f64,
    hold: usize,
) -> Result<Vec<ActionTrace>> {
    approach(sim, condition)?;
    let g = condition.grasp_target();
    let mut out = Vec::new();
    let mut t = APPROACH_ACTIONS;
    for _ in 0..close {
        let a = track(sim, g, 1.0);
        record(sim, t, a, &mut out)?;
        t += 1;
    }
    for k in 0..20 + hold {
        let frac = ((k + 1) as f64 / 20.0).min(1.0);
        let a = track(sim, [g[0], g[1], g[2] + lift_m * frac], 1.0);
        record(sim, t, a, &mut out)?;
        t += 1;
    }
    Ok(out)
}
