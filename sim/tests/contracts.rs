//! Physics contracts of the simulator core, each an analytic expectation with its tolerance.
//!
//! rapier ≥ 0.35.2 reports contact impulses as step totals (CHANGELOG 0.35.2: "the impulses
//! reported on contacts … are now the total impulse applied during the step"), so force =
//! impulse / 0.002 s; the resting-box test pins that.
//!
//! Every contract is one function of the backend kind, stamped out per engine by
//! `for_each_backend!`: `<contract>::rapier` always runs, `<contract>::mujoco` needs
//! `--features mujoco` (after `eval "$(bash scripts/get_mujoco.sh)"`) and is listed as ignored
//! with that reason otherwise.
use nalgebra::{DVector, Vector3};
use vtlift_sim::backend::{self, rapier::RapierBackend, BackendKind, Partner};
use vtlift_sim::condition::{study_test_conditions, Condition};
use vtlift_sim::experiments;
use vtlift_sim::robot::RobotModel;
use vtlift_sim::{scene, Sim};

fn base_condition() -> Condition {
    study_test_conditions()[0].clone()
}

/// A condition with another box geometry, mass, friction and cap (still screen-feasible).
fn condition(half: [f64; 3], mass: f64, friction: f64, cap: f64) -> Condition {
    let mut c = base_condition();
    c.half_size = half;
    c.mass = mass;
    c.friction = friction;
    c.actuator_cap = cap;
    c.cube_init = [0.0, 0.0, scene::TABLE_TOP_Z + half[2] + 0.001];
    c.grasp_offset = [0.0, 0.0];
    c.validate().expect("test condition is feasible");
    c
}

const LEGACY: [f64; 3] = [
    0.021184340710261363,
    0.021703098901018705,
    0.020551336861558217,
];

macro_rules! for_each_backend {
    ($($name:ident),* $(,)?) => {$(
        mod $name {
            #[test]
            fn rapier() {
                super::$name(vtlift_sim::backend::BackendKind::Rapier)
            }
            #[test]
            #[cfg_attr(not(feature = "mujoco"), ignore = "needs --features mujoco: eval \"$(bash scripts/get_mujoco.sh)\"")]
            fn mujoco() {
                #[cfg(feature = "mujoco")]
                super::$name(vtlift_sim::backend::BackendKind::Mujoco)
            }
        }
    )*};
}

for_each_backend!(
    resting_box_support_force_equals_weight,
    joint_torque_gives_the_acceleration_the_mass_matrix_predicts,
    osc_holds_the_reset_pose_and_tracks_a_vertical_step,
    squeeze_normal_force_equals_the_actuator_force,
    a_lifted_box_hangs_on_finger_friction_and_rises_with_the_gripper,
    same_condition_gives_byte_identical_substep_traces,
    bad_input_is_a_clear_error,
    a_blown_up_simulation_is_reported,
    an_engine_builds_a_scene_of_its_own_without_a_study_condition,
);

fn resting_box_support_force_equals_weight(kind: BackendKind) {
    // Σ table normal force on a resting box = m g within 1% (quasi-static, 0.5 s after a 1 mm drop).
    let mut sim = Sim::new(kind).unwrap();
    for (half, mass) in [
        (LEGACY, 0.06),
        ([0.026, 0.020, 0.014], 0.25),
        ([0.018, 0.018, 0.030], 0.5),
        ([0.030, 0.015, 0.018], 0.12),
    ] {
        let c = condition(half, mass, 0.6, 20.0);
        sim.reset(&c).unwrap();
        for _ in 0..10 {
            sim.step_action(&[0.0; 7], |_| {}).unwrap();
        }
        let support: f64 = sim
            .contacts()
            .iter()
            .filter(|k| k.partner == Partner::Table)
            .map(|k| k.force.z)
            .sum();
        let w = mass * 9.81;
        assert!(
            (support - w).abs() < 0.01 * w,
            "mass {mass}: support {support} vs weight {w}"
        );
        assert!((sim.tactile().support_force - w).abs() < 0.01 * w);
    }
}

fn joint_torque_gives_the_acceleration_the_mass_matrix_predicts(kind: BackendKind) {
    // One 2 ms step from rest: Δq̇ / dt = (M + dt D)⁻¹ (τ − g(q)); damping is implicit in both
    // MuJoCo's Euler integrator and rapier. Dry friction is removed so the relation is linear.
    let mut robot = vtlift_sim::assets::panda();
    for j in &mut robot.joints {
        j.friction = 0.0;
    }
    let model = RobotModel::new(robot.clone(), scene::robot_base());
    let mut be = backend::create_with(kind, robot).unwrap();
    let c = base_condition();
    let g = Vector3::from(scene::GRAVITY);
    let mut rng = vtlift_rng::Rng::for_purpose(5, "torque-test");
    for trial in 0..4 {
        be.reset(&vtlift_sim::scene::Scene::of(&c)).unwrap();
        let q = be.qpos();
        let kin = model.kinematics(&q);
        let bias = model.bias(&kin, &[0.0; 9], &g);
        let delta: Vec<f64> = (0..7).map(|_| rng.uniform(-3.0, 3.0)).collect();
        let mut tau = [0.0; 7];
        for i in 0..7 {
            tau[i] = bias[i] + delta[i];
        }
        be.set_arm_torques(&tau).unwrap();
        // Hold the fingers where they are so their actuators add nothing but their own bias.
        be.set_finger_targets([q[7], q[8]]).unwrap();
        be.step().unwrap();
        let qd = be.qvel();
        let dt = scene::TIMESTEP_S;
        let mut m = model.mass_matrix(&kin);
        for d in 0..9 {
            m[(d, d)] += dt * model.dof_joint(d).damping;
        }
        let mut rhs = DVector::zeros(9);
        for i in 0..7 {
            rhs[i] = delta[i];
        }
        for k in 0..2 {
            rhs[7 + k] = -bias[7 + k];
        }
        let pred = m.lu().solve(&rhs).unwrap();
        let meas = DVector::from_iterator(9, qd.iter().map(|v| v / dt));
        let rel = (&meas - &pred).norm() / pred.norm();
        assert!(
            rel < 1e-3,
            "trial {trial}: relative error {rel}\nmeasured {meas}\npredicted {pred}"
        );
    }
}

fn osc_holds_the_reset_pose_and_tracks_a_vertical_step(kind: BackendKind) {
    let mut sim = Sim::new(kind).unwrap();
    sim.reset(&base_condition()).unwrap();
    let p0 = sim.grip_site_pose().translation.vector;
    // 2 s of zero actions (each re-targets the current pose, as robosuite's "achieved" goals).
    let mut worst: f64 = 0.0;
    for _ in 0..40 {
        sim.step_action(&[0.0; 7], |_| {}).unwrap();
        worst = worst.max((sim.grip_site_pose().translation.vector - p0).norm());
    }
    assert!(worst < 1e-3, "drift {worst} m");
    // A fixed goal 5 cm above: within 3 mm after 1 s (500 substeps of OSC torques).
    let site = sim.grip_site_pose();
    let goal = site.translation.vector + Vector3::new(0.0, 0.0, 0.05);
    sim.osc_mut()
        .set_goal_pose(goal, *site.rotation.to_rotation_matrix().matrix());
    for _ in 0..500 {
        sim.control_substep().unwrap();
        sim.backend_mut().step().unwrap();
    }
    let err = (sim.grip_site_pose().translation.vector - goal).norm();
    assert!(err < 3e-3, "tracking error after 1 s: {err} m");
}

fn squeeze_normal_force_equals_the_actuator_force(kind: BackendKind) {
    // A finger pressing a box at rest: per-finger normal = min(cap, kp (q − target)) within 2%.
    let mut sim = Sim::new(kind).unwrap();
    for cap in [6.0, 12.0, 20.0] {
        let c = condition(LEGACY, 0.12, 0.75, cap);
        experiments::approach(&mut sim, &c).unwrap();
        let g = c.grasp_target();
        // Close until both fingers touch, then aim 3 mm and then 30 mm past the contact.
        for _ in 0..15 {
            let a = experiments::track(&sim, g, 1.0);
            sim.step_action(&a, |_| {}).unwrap();
        }
        let q_touch = sim.backend().qpos();
        for past in [0.003, 0.03] {
            let targets = [q_touch[7] - past, q_touch[8] + past];
            sim.backend_mut().set_finger_targets(targets).unwrap();
            let mut seen = [0.0; 2];
            for i in 0..20 * 25 {
                seen = sim.substep(i).unwrap().tactile.normals();
            }
            let q = sim.backend().qpos();
            for k in 0..2 {
                let kp = 1000.0;
                let stretch = (q[7 + k] - targets[k]).abs();
                let expect = (kp * stretch).min(cap);
                assert!(
                    (seen[k] - expect).abs() < 0.02 * expect,
                    "cap {cap} past {past} finger {k}: normal {} vs {expect}",
                    seen[k]
                );
            }
        }
    }
}

/// The lift contract with the pads as impulse-jointed bodies (issue 21's rejected speed-up,
/// kept reproducible: `sim/PROFILE.md`): the same physics within the same tolerances.
#[test]
fn impulse_jointed_pads_keep_the_lift_contract() {
    use vtlift_sim::backend::rapier::{PadJoint, RapierParams};
    a_lifted_box_hangs_on_finger_friction_and_rises_with_the_gripper(backend::Engine {
        kind: BackendKind::Rapier,
        rapier: RapierParams {
            pad_joint: PadJoint::Impulse,
            ..RapierParams::default()
        },
    });
}

fn a_lifted_box_hangs_on_finger_friction_and_rises_with_the_gripper(
    engine: impl Into<backend::Engine>,
) {
    // Legacy cube, μ = 0.75, cap 12 N, lifted 0.10 m: Σ t1 shear of both fingers = m g within 2%
    // (t1 is world up made perpendicular to the closing axis), and the box rises with the grip
    // site within 2 mm.
    let mut sim = Sim::new(engine).unwrap();
    let c = condition(LEGACY, 0.12, 0.75, 12.0);
    let trace = experiments::lift(&mut sim, &c, 15, 0.10, 30).unwrap();
    let before = &trace[14];
    let last = trace.last().unwrap();
    let tac = last.substep_tactile_n.last().unwrap();
    let w = c.mass * 9.81;
    let shear = tac[1] + tac[4];
    assert!(
        (shear - w).abs() < 0.02 * w,
        "Σ t1 = {shear} N vs m g = {w} N"
    );
    assert!(
        last.substep_support_n.iter().all(|s| *s == 0.0),
        "box still on the table"
    );
    let site_rise = last.site_z_m - before.site_z_m;
    let box_rise = last.cube_height_m - before.cube_height_m;
    assert!(
        (site_rise - 0.10).abs() < 3e-3,
        "grip site rose {site_rise} m"
    );
    assert!(
        (box_rise - site_rise).abs() < 2e-3,
        "box rose {box_rise} m, gripper {site_rise} m"
    );
    assert!(
        tac[0] > 0.98 * 12.0 && tac[3] > 0.98 * 12.0,
        "squeeze at the cap: {tac:?}"
    );
}

fn same_condition_gives_byte_identical_substep_traces(kind: BackendKind) {
    let run = || {
        let mut sim = Sim::new(kind).unwrap();
        let c = condition(LEGACY, 0.06, 0.6, 20.0);
        let trace = experiments::lift(&mut sim, &c, 12, 0.05, 5).unwrap();
        let mut bytes = Vec::new();
        for a in &trace {
            for s in &a.substep_tactile_n {
                for v in s {
                    bytes.extend_from_slice(&v.to_le_bytes());
                }
            }
            bytes.extend_from_slice(&a.cube_height_m.to_le_bytes());
        }
        bytes
    };
    let (a, b) = (run(), run());
    assert!(!a.is_empty());
    assert!(a == b, "two runs of one condition differ");
}

fn bad_input_is_a_clear_error(kind: BackendKind) {
    // Malformed URDF.
    let e =
        vtlift_sim::urdf::load_urdf_str("<robot name='x'><link name='a'>", "<bad>").unwrap_err();
    assert!(e.to_string().contains("malformed URDF"), "{e}");
    // A robot without the right finger.
    let mut robot = vtlift_sim::assets::panda();
    robot.links.retain(|l| l.name != "panda_rightfinger_tip");
    let e = backend::create_with(kind, robot)
        .err()
        .expect("missing link rejected");
    let _ = RapierBackend::new;
    assert!(e.to_string().contains("panda_rightfinger_tip"), "{e}");
    // A negative mass in a condition.
    let mut sim = Sim::new(kind).unwrap();
    let mut c = base_condition();
    c.mass = -0.1;
    let e = sim.reset(&c).unwrap_err();
    assert!(
        e.to_string().contains("mass") && e.to_string().contains("-0.1"),
        "{e}"
    );
    // NaN torques and actions.
    sim.reset(&base_condition()).unwrap();
    let e = sim
        .backend_mut()
        .set_arm_torques(&[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0])
        .unwrap_err();
    assert!(
        e.to_string().contains("non-finite arm torque at index 1"),
        "{e}"
    );
    let e = sim
        .step_action(&[0.0, 0.0, f64::INFINITY, 0.0, 0.0, 0.0, 0.0], |_| {})
        .unwrap_err();
    assert!(
        e.to_string().contains("non-finite action at index 2"),
        "{e}"
    );
    assert_eq!(sim.actions_done(), 0, "a rejected action moves nothing");
}

fn a_blown_up_simulation_is_reported(kind: BackendKind) {
    // Absurd torques throw the arm; the backend must say so instead of returning NaNs.
    let mut sim = Sim::new(kind).unwrap();
    sim.reset(&base_condition()).unwrap();
    let mut err = None;
    for _ in 0..2000 {
        sim.backend_mut().set_arm_torques(&[1e9; 7]).unwrap();
        if let Err(e) = sim.backend_mut().step() {
            err = Some(e);
            break;
        }
    }
    let e = err.expect("divergence detected");
    assert!(e.to_string().contains("blew up"), "{e}");
}

fn an_engine_builds_a_scene_of_its_own_without_a_study_condition(kind: BackendKind) {
    // A box no study geometry has (tall and thin, heavy, off-centre), from a scene
    // description alone: it rests where it was put and the table carries its weight.
    let spec = scene::Scene {
        box_half_size: [0.012, 0.04, 0.05],
        box_mass: 0.8,
        box_start: [0.05, 0.02, scene::TABLE_TOP_Z + 0.05 + 0.001],
        friction: 1.2,
        finger_force_cap: 5.0,
    };
    let robot = vtlift_sim::assets::panda();
    let model = RobotModel::new(robot.clone(), scene::robot_base());
    let mut be = backend::create_with(kind, robot).unwrap();
    be.reset(&spec).unwrap();
    let g = Vector3::from(scene::GRAVITY);
    let mut contacts = Vec::new();
    for _ in 0..250 {
        // Hold the arm still at its reset posture (gravity and Coriolis compensated).
        let (q, v) = (be.qpos(), be.qvel());
        let bias = model.bias(&model.kinematics(&q), &v, &g);
        let tau: [f64; 7] = std::array::from_fn(|i| bias[i]);
        be.set_arm_torques(&tau).unwrap();
        be.step().unwrap();
    }
    let p = be.cube_pose().translation.vector;
    let rest = [
        spec.box_start[0],
        spec.box_start[1],
        scene::TABLE_TOP_Z + 0.05,
    ];
    for k in 0..3 {
        assert!(
            (p[k] - rest[k]).abs() < 1e-3,
            "{kind:?}: box at {p:?}, expected {rest:?}"
        );
    }
    be.cube_contacts(&mut contacts);
    let support: f64 = contacts
        .iter()
        .filter(|c| c.partner == Partner::Table)
        .map(|c| c.force.z)
        .sum();
    let w = spec.box_mass * 9.81;
    assert!(
        (support - w).abs() < 0.01 * w,
        "{kind:?}: support {support} vs weight {w}"
    );
    assert!(be
        .finger_forces()
        .iter()
        .all(|f| f.abs() <= spec.finger_force_cap + 1e-9));
    // A scene that is not physical is refused, naming what is wrong.
    let e = be
        .reset(&scene::Scene {
            box_mass: -1.0,
            ..spec
        })
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("box_mass") && e.contains("must be positive"),
        "{e}"
    );
}
