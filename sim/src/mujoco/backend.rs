//! `MujocoBackend`: the MuJoCo 3.3.7 reference engine behind the [`Backend`] trait.
//!
//! The scene is generated per condition by [`crate::mjcf::scene_xml`] from the same robot
//! description and scene constants as the rapier backend, and compiled fresh at every reset
//! (as robosuite recompiles on a geometry change). The arm torques go to `qfrc_applied`; the
//! fingers are MuJoCo position actuators (kp 1000, force range ±cap). Contacts on the box are
//! read with `mj_contactForce` after every `mj_step`, exactly as the study did.
use super::{MjError, MjSim, MjWarning, ObjKind};
use crate::backend::{collision, Backend, CubeContact, Partner};
use crate::error::{check_finite, Result, SimError};
use crate::mjcf;
use crate::robot::description::RobotDescription;
use crate::scene;
use crate::scene::Scene;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

fn engine(e: MjError) -> SimError {
    SimError::Engine {
        engine: "mujoco",
        message: e.to_string(),
    }
}

struct Model {
    sim: MjSim,
    qpos_adr: [usize; 9],
    dof_adr: [usize; 9],
    cube_qpos: usize,
    cube_dof: usize,
    actuators: [usize; 2],
    cube_geom: usize,
    /// Partner of each geom id.
    partners: Vec<(Partner, collision::Class)>,
}

/// The MuJoCo backend.
pub struct MujocoBackend {
    robot: RobotDescription,
    model: Option<Model>,
}

impl MujocoBackend {
    /// A backend for `robot`.
    pub fn new(robot: RobotDescription) -> Result<Self> {
        collision::check_robot(&robot)?;
        Ok(MujocoBackend { robot, model: None })
    }

    fn m(&self) -> &Model {
        self.model
            .as_ref()
            .expect("MujocoBackend used before reset()")
    }

    fn m_mut(&mut self) -> &mut Model {
        self.model
            .as_mut()
            .expect("MujocoBackend used before reset()")
    }

    /// The underlying MuJoCo simulation (for cross-checks of the robot model).
    pub fn mj(&self) -> Option<&MjSim> {
        self.model.as_ref().map(|m| &m.sim)
    }

    /// Mutable access to the MuJoCo simulation.
    pub fn mj_mut(&mut self) -> Option<&mut MjSim> {
        self.model.as_mut().map(|m| &mut m.sim)
    }

    fn build(&self, scene: &Scene) -> Result<Model> {
        scene.validate()?;
        let xml = mjcf::scene_xml(&self.robot, scene);
        let mut sim = MjSim::from_xml_str(&xml).map_err(engine)?;
        let id = |sim: &MjSim, kind, name: &str| {
            sim.name_to_id(kind, name).ok_or_else(|| SimError::Engine {
                engine: "mujoco",
                message: format!("generated model has no {kind:?} `{name}`"),
            })
        };
        let mut qpos_adr = [0; 9];
        let mut dof_adr = [0; 9];
        for (d, name) in scene::ARM_JOINTS
            .iter()
            .chain(scene::FINGER_JOINTS.iter())
            .enumerate()
        {
            let j = id(&sim, ObjKind::Joint, name)?;
            qpos_adr[d] = sim.jnt_qposadr(j).map_err(engine)?;
            dof_adr[d] = sim.jnt_dofadr(j).map_err(engine)?;
        }
        let cj = id(&sim, ObjKind::Joint, "cube_joint")?;
        let cube_qpos = sim.jnt_qposadr(cj).map_err(engine)?;
        let cube_dof = sim.jnt_dofadr(cj).map_err(engine)?;
        let actuators = [
            id(
                &sim,
                ObjKind::Actuator,
                &mjcf::actuator_name(scene::FINGER_JOINTS[0]),
            )?,
            id(
                &sim,
                ObjKind::Actuator,
                &mjcf::actuator_name(scene::FINGER_JOINTS[1]),
            )?,
        ];
        let cube_geom = id(&sim, ObjKind::Geom, mjcf::CUBE_GEOM)?;
        let mut partners = vec![(Partner::Other, collision::Class::Arm); sim.ngeom()];
        partners[id(&sim, ObjKind::Geom, mjcf::TABLE_GEOM)?] =
            (Partner::Table, collision::Class::Table);
        partners[id(&sim, ObjKind::Geom, mjcf::FLOOR_GEOM)?] =
            (Partner::Floor, collision::Class::Floor);
        for link in &self.robot.links {
            let class = collision::link_class(&link.name);
            let p = match class.finger() {
                Some(k) => Partner::Finger(k),
                None if class == collision::Class::Hand => Partner::Hand,
                None => continue,
            };
            for k in 0..link.collisions.len() {
                partners[id(&sim, ObjKind::Geom, &mjcf::link_geom_name(&link.name, k))?] =
                    (p, class);
            }
        }
        let q0 = scene::reset_qpos();
        {
            let qpos = sim.qpos_mut();
            for d in 0..9 {
                qpos[qpos_adr[d]] = q0[d];
            }
        }
        sim.ctrl_mut()[actuators[0]] = q0[7];
        sim.ctrl_mut()[actuators[1]] = q0[8];
        sim.forward().map_err(engine)?;
        Ok(Model {
            sim,
            qpos_adr,
            dof_adr,
            cube_qpos,
            cube_dof,
            actuators,
            cube_geom,
            partners,
        })
    }
}

impl Backend for MujocoBackend {
    fn name(&self) -> &'static str {
        "mujoco"
    }

    fn parameters(&self) -> String {
        // The scene's MuJoCo settings are all in the MJCF, which is code (behaviour version).
        format!("mujoco {}", super::sim::MUJOCO_VERSION)
    }

    fn reset(&mut self, scene: &Scene) -> Result<()> {
        self.model = Some(self.build(scene)?);
        Ok(())
    }

    fn set_arm_torques(&mut self, torques: &[f64; 7]) -> Result<()> {
        check_finite("arm torque", torques)?;
        let m = self.m_mut();
        let adr = m.dof_adr;
        let f = m.sim.qfrc_applied_mut();
        for i in 0..7 {
            f[adr[i]] = torques[i];
        }
        Ok(())
    }

    fn set_finger_targets(&mut self, targets: [f64; 2]) -> Result<()> {
        check_finite("finger target", &targets)?;
        let m = self.m_mut();
        let a = m.actuators;
        let ctrl = m.sim.ctrl_mut();
        ctrl[a[0]] = targets[0];
        ctrl[a[1]] = targets[1];
        Ok(())
    }

    fn step(&mut self) -> Result<()> {
        let m = self.m_mut();
        let before = [MjWarning::BadQpos, MjWarning::BadQvel, MjWarning::BadQacc]
            .map(|w| m.sim.warning_count(w));
        let t_before = m.sim.time();
        m.sim.step().map_err(|e| SimError::Diverged {
            time_s: m.sim.time(),
            detail: e.to_string(),
        })?;
        // MuJoCo resets the state itself on a NaN or huge qpos/qvel/qacc and only warns.
        let after = [MjWarning::BadQpos, MjWarning::BadQvel, MjWarning::BadQacc]
            .map(|w| m.sim.warning_count(w));
        // (A reset also clears the counters before counting, so time running backwards is the
        // tell-tale when a counter was already non-zero.)
        if let Some(k) =
            (0..3).find(|&k| after[k] > before[k] || (after[k] > 0 && m.sim.time() < t_before))
        {
            let what = ["qpos", "qvel", "qacc"][k];
            return Err(SimError::Diverged {
                time_s: m.sim.time(),
                detail: format!("MuJoCo found a bad {what} and reset the state"),
            });
        }
        let bad = m
            .sim
            .qpos()
            .iter()
            .chain(m.sim.qvel().iter())
            .position(|v| !v.is_finite());
        if let Some(i) = bad {
            return Err(SimError::Diverged {
                time_s: m.sim.time(),
                detail: format!("state component {i} is not finite"),
            });
        }
        let c = self.cube_pose().translation.vector;
        if c.x.abs() > 5.0 || c.y.abs() > 5.0 || c.z < -1.0 || c.z > 5.0 {
            return Err(SimError::Diverged {
                time_s: self.time(),
                detail: format!("box centre at ({}, {}, {}) m", c.x, c.y, c.z),
            });
        }
        Ok(())
    }

    fn time(&self) -> f64 {
        self.m().sim.time()
    }

    fn qpos(&self) -> [f64; 9] {
        let m = self.m();
        let q = m.sim.qpos();
        m.qpos_adr.map(|a| q[a])
    }

    fn qvel(&self) -> [f64; 9] {
        let m = self.m();
        let v = m.sim.qvel();
        m.dof_adr.map(|a| v[a])
    }

    fn cube_pose(&self) -> Isometry3<f64> {
        let m = self.m();
        let q = &m.sim.qpos()[m.cube_qpos..m.cube_qpos + 7];
        Isometry3::from_parts(
            Translation3::new(q[0], q[1], q[2]),
            UnitQuaternion::new_normalize(Quaternion::new(q[3], q[4], q[5], q[6])),
        )
    }

    fn cube_velocity(&self) -> (Vector3<f64>, Vector3<f64>) {
        let m = self.m();
        let v = &m.sim.qvel()[m.cube_dof..m.cube_dof + 6];
        // Free joint: linear velocity in the world frame, angular velocity in the body frame.
        let w_local = Vector3::new(v[3], v[4], v[5]);
        (
            self.cube_pose().rotation * w_local,
            Vector3::new(v[0], v[1], v[2]),
        )
    }

    fn cube_contacts(&self, out: &mut Vec<CubeContact>) {
        out.clear();
        let m = self.m();
        for c in m.sim.contacts() {
            if c.efc_address < 0 {
                continue;
            }
            let (other, s) = if c.geom[1] == m.cube_geom {
                (c.geom[0], 1.0)
            } else if c.geom[0] == m.cube_geom {
                (c.geom[1], -1.0)
            } else {
                continue;
            };
            let f = c.world_force_on_geom1();
            let normal = Vector3::new(c.frame[0], c.frame[1], c.frame[2]) * s;
            let (partner, geom) = m
                .partners
                .get(other)
                .copied()
                .unwrap_or((Partner::Other, collision::Class::Arm));
            out.push(CubeContact {
                partner,
                geom,
                point: Vector3::from(c.pos),
                normal,
                normal_force: c.force[0].abs(),
                force: Vector3::from(f) * s,
            });
        }
    }

    fn finger_forces(&self) -> [f64; 2] {
        let m = self.m();
        let f = m.sim.actuator_force();
        [f[m.actuators[0]], f[m.actuators[1]]]
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
