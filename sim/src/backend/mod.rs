//! The `Backend` trait: the contract every physics engine implements, and the place a third
//! engine would plug in.
//!
//! A backend simulates exactly the scene of [`crate::scene`] with the box of a
//! [`Scene`](crate::scene::Scene) (the protocol fills one from a condition): the robot of a
//! [`RobotDescription`](crate::robot::description::RobotDescription) welded at
//! [`crate::scene::robot_base`], the table, the floor and the box.
//! It advances one 0.002 s substep at a time and reports state and contacts. Everything above it
//! (robot model, controller, gripper interface, tactile definition, renderer, outcomes) is
//! engine-independent, so two backends differ only where their physics differs.
//!
//! Conventions: SI units (m, kg, s, N, N m); world frame z up; joint positions and velocities
//! in the robot model's dof order (7 arm joints, then finger 1 and finger 2); contact forces are
//! the force *on the box*, per contact, in the world frame.
//!
//! To add an engine: implement [`Backend`] (build the scene from the description and the
//! condition, apply joint torques and the position actuators' forces, step, read contacts), add
//! it to [`BackendKind`], and run the conformance tests in `tests/` against it.
pub mod collision;
pub mod rapier;

use crate::error::Result;
use nalgebra::{Isometry3, Vector3};

/// What touches the box in a contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Partner {
    /// The table top.
    Table,
    /// The floor.
    Floor,
    /// Finger `k` (0 = left/finger 1, 1 = right/finger 2): its pad or finger body.
    Finger(u8),
    /// The gripper housing (hand).
    Hand,
    /// Anything else.
    Other,
}

/// One contact on the box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubeContact {
    /// The other body.
    pub partner: Partner,
    /// The collision class of the other geometry (tells a finger's pad from its hull).
    pub geom: collision::Class,
    /// Contact point (m, world).
    pub point: Vector3<f64>,
    /// Unit direction of the normal force on the box (world).
    pub normal: Vector3<f64>,
    /// Magnitude of the normal force (N, ≥ 0).
    pub normal_force: f64,
    /// Total contact force on the box, normal plus friction (N, world).
    pub force: Vector3<f64>,
}

impl CubeContact {
    /// The friction (tangential) part of the force on the box (N, world).
    pub fn shear(&self) -> Vector3<f64> {
        self.force - self.normal * self.normal_force
    }
}

/// Which engine to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BackendKind {
    /// rapier3d 0.36 (default, pure Rust).
    Rapier,
    /// MuJoCo 3.3.7 through FFI (cargo feature `mujoco`).
    Mujoco,
}

impl BackendKind {
    /// Parses `rapier` or `mujoco`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "rapier" => Some(BackendKind::Rapier),
            "mujoco" => Some(BackendKind::Mujoco),
            _ => None,
        }
    }

    /// The name.
    pub fn name(self) -> &'static str {
        match self {
            BackendKind::Rapier => "rapier",
            BackendKind::Mujoco => "mujoco",
        }
    }
}

/// An engine with its settings: what `--backend` and `--rapier-params` choose together.
/// A bare [`BackendKind`] converts into one with the default rapier settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Engine {
    /// Which engine.
    pub kind: BackendKind,
    /// rapier's solver and contact settings (unused by MuJoCo, whose scene is robosuite's).
    pub rapier: rapier::RapierParams,
}

impl From<BackendKind> for Engine {
    fn from(kind: BackendKind) -> Self {
        Engine {
            kind,
            rapier: rapier::RapierParams::default(),
        }
    }
}

impl Engine {
    /// The engine's name (`rapier` or `mujoco`).
    pub fn name(&self) -> &'static str {
        self.kind.name()
    }
}

/// A physics engine simulating the lift scene.
pub trait Backend: Send {
    /// Engine name, e.g. `"rapier"`.
    fn name(&self) -> &'static str;

    /// The engine's version and every setting that changes its physics, as text (hashed into
    /// the physics fingerprint of every record, see [`crate::provenance`]).
    fn parameters(&self) -> String;

    /// Rebuilds the world for `scene`: robot at the reset posture with zero velocity, box at
    /// `box_start` with the scene's size, mass, solid-box inertia and friction (also set on
    /// every finger geometry), finger actuators capped at `finger_force_cap`, time 0.
    fn reset(&mut self, scene: &crate::scene::Scene) -> Result<()>;

    /// Sets the seven arm joint torques (N m) applied during the following substeps.
    fn set_arm_torques(&mut self, torques: &[f64; 7]) -> Result<()>;

    /// Sets the two finger position-actuator targets (m); each actuator produces
    /// clip(kp (target − q), −cap, cap) along its slide axis every substep.
    fn set_finger_targets(&mut self, targets: [f64; 2]) -> Result<()>;

    /// Advances one 0.002 s substep. Fails with [`crate::SimError::Diverged`] if the state
    /// becomes non-finite or leaves the scene.
    fn step(&mut self) -> Result<()>;

    /// Simulated time since reset (s).
    fn time(&self) -> f64;

    /// Joint positions (rad, m) in dof order.
    fn qpos(&self) -> [f64; 9];

    /// Joint velocities (rad/s, m/s) in dof order.
    fn qvel(&self) -> [f64; 9];

    /// Box pose (world; translation = box centre).
    fn cube_pose(&self) -> Isometry3<f64>;

    /// Box velocity: (angular (rad/s), linear velocity of its centre (m/s)), world frame.
    fn cube_velocity(&self) -> (Vector3<f64>, Vector3<f64>);

    /// Every contact on the box during the last substep, appended to `out` (cleared first).
    fn cube_contacts(&self, out: &mut Vec<CubeContact>);

    /// The force each finger actuator applied in the last substep (N).
    fn finger_forces(&self) -> [f64; 2];

    /// The engine itself, for experiments that reach past this interface (e.g. MuJoCo's own
    /// contact list and geom poses through `MujocoBackend::mj`).
    fn as_any(&self) -> &dyn std::any::Any;
}

/// Creates a backend of the given engine for the built-in Panda.
pub fn create(engine: impl Into<Engine>) -> Result<Box<dyn Backend>> {
    create_with(engine, crate::assets::panda())
}

/// Creates a backend of the given engine for a robot description.
pub fn create_with(
    engine: impl Into<Engine>,
    robot: crate::robot::description::RobotDescription,
) -> Result<Box<dyn Backend>> {
    let engine = engine.into();
    match engine.kind {
        BackendKind::Rapier => rapier_backend(robot, engine.rapier),
        BackendKind::Mujoco => mujoco_backend(robot),
    }
}

#[cfg(feature = "rapier")]
fn rapier_backend(
    robot: crate::robot::description::RobotDescription,
    params: rapier::RapierParams,
) -> Result<Box<dyn Backend>> {
    Ok(Box::new(rapier::RapierBackend::with_params(robot, params)?))
}

#[cfg(not(feature = "rapier"))]
fn rapier_backend(
    _robot: crate::robot::description::RobotDescription,
    _params: rapier::RapierParams,
) -> Result<Box<dyn Backend>> {
    Err(crate::SimError::BackendUnavailable(
        "rapier".into(),
        "this build of vtlift-sim has no rapier3d; enable its `rapier` feature".into(),
    ))
}

#[cfg(not(feature = "mujoco"))]
fn mujoco_backend(_robot: crate::robot::description::RobotDescription) -> Result<Box<dyn Backend>> {
    Err(crate::SimError::BackendUnavailable(
        "mujoco".into(),
        "this build has no MuJoCo; rebuild with `--features mujoco` after `eval \"$(bash scripts/get_mujoco.sh)\"`".into(),
    ))
}

#[cfg(feature = "mujoco")]
fn mujoco_backend(robot: crate::robot::description::RobotDescription) -> Result<Box<dyn Backend>> {
    Ok(Box::new(crate::mujoco::MujocoBackend::new(robot)?))
}
