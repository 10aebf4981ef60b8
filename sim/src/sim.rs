//! [`Sim`]: one robot in one scene, stepped one 20 Hz action at a time.
//!
//! It composes a [`Backend`] (the physics) with everything that must be identical across
//! engines: the robot model, the operational-space controller (torques recomputed at every
//! 0.002 s substep from fresh kinematics and dynamics), the gripper-rate interface (updated once
//! per action) and the tactile extraction (after every substep, with the per-finger substep
//! peak of the normal force over each action).
use crate::backend::{self, Backend, CubeContact, Engine};
use crate::condition::Condition;
use crate::control::{GripperRate, Osc, OscParams};
use crate::error::{check_finite, Result, SimError};
use crate::robot::description::RobotDescription;
use crate::robot::{Kinematics, RobotModel};
use crate::scene;
use crate::tactile::{self, Tactile};
use nalgebra::{Isometry3, Point3, Vector3};

/// What the simulator saw after one 0.002 s substep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Substep {
    /// Substep index within the action (0–24).
    pub index: usize,
    /// Simulated time (s).
    pub time_s: f64,
    /// The tactile reading after this substep.
    pub tactile: Tactile,
    /// Finger actuator forces applied during the substep (N).
    pub finger_forces_n: [f64; 2],
    /// Box centre height (m, world z).
    pub cube_z_m: f64,
}

/// The state an engine's positions and velocities had at one instant: what robosuite's
/// `lite_physics` observations read after an action (see [`Sim::before_last_substep`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snapshot {
    /// Joint positions (rad, m) in dof order.
    pub qpos: [f64; 9],
    /// Box pose (world).
    pub cube_pose: Isometry3<f64>,
    /// Box (angular rad/s, linear m/s) velocity, world.
    pub cube_velocity: (Vector3<f64>, Vector3<f64>),
}

/// The robot, its controller and a physics backend.
pub struct Sim {
    backend: Box<dyn Backend>,
    model: RobotModel,
    osc: Osc,
    gripper: GripperRate,
    site: usize,
    pads: [(usize, Isometry3<f64>); 2],
    gravity: Vector3<f64>,
    contacts: Vec<CubeContact>,
    tactile: Tactile,
    peak: [f64; 2],
    condition: Option<Condition>,
    actions: usize,
    before_last: Option<Snapshot>,
}

impl Sim {
    /// A simulator on the given engine (a [`BackendKind`](crate::backend::BackendKind) or an [`Engine`] with settings)
    /// with the built-in Panda.
    pub fn new(engine: impl Into<Engine>) -> Result<Self> {
        let robot = crate::assets::panda();
        Self::with_backend(backend::create_with(engine, robot.clone())?, robot)
    }

    /// A simulator around an existing backend built for `robot`.
    pub fn with_backend(backend: Box<dyn Backend>, robot: RobotDescription) -> Result<Self> {
        backend::collision::check_robot(&robot)?;
        let model = RobotModel::new(robot, scene::robot_base());
        let link = |name: &str| {
            model
                .link_index(name)
                .ok_or_else(|| SimError::MissingLink(name.into()))
        };
        let site = link(scene::GRIP_SITE_LINK)?;
        let mut pads = [(0, Isometry3::identity()); 2];
        for (k, name) in scene::PAD_LINKS.iter().enumerate() {
            let l = link(name)?;
            let geom = model.description().links[l]
                .collisions
                .first()
                .ok_or_else(|| SimError::UrdfInvalid {
                    origin: model.description().name.clone(),
                    message: format!("pad link `{name}` has no collision geometry"),
                })?;
            pads[k] = (l, geom.origin);
        }
        let mut q_null = [0.0; 7];
        q_null.copy_from_slice(&scene::RESET_ARM_QPOS);
        let osc = Osc::new(&model, site, q_null, OscParams::default());
        let ranges = [0, 1].map(|k| {
            model
                .description()
                .actuators
                .iter()
                .find(|a| a.joint == scene::FINGER_JOINTS[k])
                .map(|a| a.ctrl_range)
                .expect("checked by check_robot")
        });
        Ok(Sim {
            backend,
            model,
            osc,
            gripper: GripperRate::new(ranges),
            site,
            pads,
            gravity: Vector3::from(scene::GRAVITY),
            contacts: Vec::new(),
            tactile: Tactile::default(),
            peak: [0.0; 2],
            condition: None,
            actions: 0,
            before_last: None,
        })
    }

    /// Resets to `condition`: robot at the reset posture, gripper state zero, OSC goal at the
    /// current grip-site pose, substep peak zero.
    pub fn reset(&mut self, condition: &Condition) -> Result<()> {
        condition.validate()?;
        self.backend.reset(&crate::scene::Scene::of(condition))?;
        self.gripper.reset();
        self.backend.set_finger_targets(self.gripper.targets())?;
        self.backend.set_arm_torques(&[0.0; 7])?;
        let site = self.grip_site_pose();
        self.osc.set_goal_pose(
            site.translation.vector,
            *site.rotation.to_rotation_matrix().matrix(),
        );
        self.contacts.clear();
        self.tactile = Tactile::default();
        self.peak = [0.0; 2];
        self.condition = Some(condition.clone());
        self.actions = 0;
        self.before_last = None;
        Ok(())
    }

    /// Executes one 7-D action (clipped to [−1, 1]): OSC goal update from dims 0–5, gripper
    /// rate from dim 6, then 25 substeps; `on_substep` sees every substep. A non-finite action
    /// is rejected before anything moves.
    pub fn step_action(
        &mut self,
        action: &[f64; 7],
        mut on_substep: impl FnMut(&Substep),
    ) -> Result<()> {
        self.begin_action(action)?;
        for index in 0..scene::SUBSTEPS {
            if index + 1 == scene::SUBSTEPS {
                self.before_last = Some(self.snapshot());
            }
            let s = self.substep(index)?;
            on_substep(&s);
        }
        self.actions += 1;
        Ok(())
    }

    /// Takes `action` as the goal of the next [`scene::SUBSTEPS`] substeps (clipped to
    /// [-1, 1]: OSC goal from the grip site's pose now, gripper rate, finger targets) without
    /// stepping; [`Sim::step_action`] then runs them. For replays that look at the engine
    /// between substeps.
    pub fn begin_action(&mut self, action: &[f64; 7]) -> Result<()> {
        check_finite("action", action)?;
        let a: [f64; 7] = action.map(|v| v.clamp(-1.0, 1.0));
        let site = self.grip_site_pose();
        self.osc
            .set_goal_delta(&[a[0], a[1], a[2], a[3], a[4], a[5]], &site);
        self.gripper.apply(a[6]);
        self.backend.set_finger_targets(self.gripper.targets())?;
        self.peak = [0.0; 2];
        Ok(())
    }

    /// One 0.002 s substep with the current goal and finger targets: OSC torques, physics,
    /// tactile (and the running substep peak). `index` only labels the returned sample.
    pub fn substep(&mut self, index: usize) -> Result<Substep> {
        self.control_substep()?;
        self.backend.step()?;
        self.update_tactile();
        Ok(Substep {
            index,
            time_s: self.backend.time(),
            tactile: self.tactile,
            finger_forces_n: self.backend.finger_forces(),
            cube_z_m: self.backend.cube_pose().translation.vector.z,
        })
    }

    /// Computes and applies the arm torques for the current state (one substep's control).
    pub fn control_substep(&mut self) -> Result<()> {
        let tau = self.arm_torques();
        self.backend.set_arm_torques(&tau)
    }

    /// The OSC torques (N m) for the current state and goal.
    pub fn arm_torques(&self) -> [f64; 7] {
        let q = self.backend.qpos();
        let qd = self.backend.qvel();
        let kin = self.model.kinematics(&q);
        let mass = self.model.mass_matrix(&kin);
        let bias = self.model.bias(&kin, &qd, &self.gravity);
        self.osc.torques(&self.model, &kin, &q, &qd, &mass, &bias)
    }

    fn update_tactile(&mut self) {
        self.backend.cube_contacts(&mut self.contacts);
        let [p1, p2] = self.pad_centres();
        self.tactile = tactile::compute(&self.contacts, &p1, &p2);
        for k in 0..2 {
            self.peak[k] = self.peak[k].max(self.tactile.normal(k));
        }
    }

    /// World centres of the two pads (m), the points the tactile basis is built from.
    pub fn pad_centres(&self) -> [Vector3<f64>; 2] {
        let kin = self.kinematics();
        self.pads
            .map(|(l, off)| (kin.pose(l) * off).translation.vector)
    }

    /// The engine's state now.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            qpos: self.backend.qpos(),
            cube_pose: self.backend.cube_pose(),
            cube_velocity: self.backend.cube_velocity(),
        }
    }

    /// The state before the last substep of the last action (`None` before the first
    /// action): where robosuite's observations are after an action with `lite_physics` (its
    /// default), which calls no `mj_forward` after the last `mj_step2`: body positions come
    /// from the kinematics `mj_step1` computed before the last integration (one 0.002 s
    /// substep stale) and velocities from before it too; joint positions read `qpos`, which
    /// is current.
    pub fn before_last_substep(&self) -> Option<&Snapshot> {
        self.before_last.as_ref()
    }

    /// The latest tactile reading (after the last substep).
    pub fn tactile(&self) -> &Tactile {
        &self.tactile
    }

    /// Per-finger maximum normal force over the last action's substeps (N; zero after reset).
    pub fn substep_peak(&self) -> [f64; 2] {
        self.peak
    }

    /// The contacts on the box after the last substep.
    pub fn contacts(&self) -> &[CubeContact] {
        &self.contacts
    }

    /// Robot kinematics at the current joint positions.
    pub fn kinematics(&self) -> Kinematics {
        self.model.kinematics(&self.backend.qpos())
    }

    /// World pose of the grip site (robosuite `robot0_eef_pos` and the site frame).
    pub fn grip_site_pose(&self) -> Isometry3<f64> {
        self.grip_site_pose_at(&self.backend.qpos())
    }

    /// World pose of the grip site at joint positions `q` (e.g. an earlier [`Snapshot`]'s).
    pub fn grip_site_pose_at(&self, q: &[f64; 9]) -> Isometry3<f64> {
        *self.model.kinematics(q).pose(self.site)
    }

    /// Linear velocity of the grip site (m/s, world).
    pub fn grip_site_velocity(&self) -> Vector3<f64> {
        let kin = self.kinematics();
        let p = Point3::from(kin.pose(self.site).translation.vector);
        let j = self.model.jacobian(&kin, self.site, &p);
        let qd = nalgebra::DVector::from_column_slice(&self.backend.qvel());
        (j * qd).fixed_rows::<3>(0).into_owned()
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The physics backend.
    pub fn backend(&self) -> &dyn Backend {
        self.backend.as_ref()
    }

    /// SHA-256 of everything that fixes this simulator's physics besides the condition and the
    /// code: the engine and its parameters ([`Backend::parameters`]) and the robot description
    /// (geometry, inertias, actuators, contact materials).
    pub fn physics_sha256(&self) -> String {
        let text = format!(
            "{}\n{}\n{:?}",
            self.backend.name(),
            self.backend.parameters(),
            self.model.description()
        );
        vtlift_files::sha256_hex(text.as_bytes())
    }

    /// Mutable access to the backend (for tests and experiments that drive it directly).
    pub fn backend_mut(&mut self) -> &mut dyn Backend {
        self.backend.as_mut()
    }

    /// The controller.
    pub fn osc_mut(&mut self) -> &mut Osc {
        &mut self.osc
    }

    /// The gripper-rate state.
    pub fn gripper(&self) -> &GripperRate {
        &self.gripper
    }

    /// The gripper-rate state, mutable (for restoring a saved state).
    pub fn gripper_mut(&mut self) -> &mut GripperRate {
        &mut self.gripper
    }

    /// The condition of the current episode.
    pub fn condition(&self) -> Option<&Condition> {
        self.condition.as_ref()
    }

    /// Actions executed since reset.
    pub fn actions_done(&self) -> usize {
        self.actions
    }

    /// Box height above its initial centre (m).
    pub fn cube_height(&self) -> f64 {
        let z0 = self
            .condition
            .as_ref()
            .map(|c| c.cube_init[2])
            .unwrap_or(0.0);
        self.backend.cube_pose().translation.vector.z - z0
    }
}
