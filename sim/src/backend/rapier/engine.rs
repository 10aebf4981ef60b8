//! [`RapierBackend`]: the scene as one rapier multibody, stepped at 0.002 s (see the parent
//! module for the model).
use super::super::collision::{self, Class};
use super::super::{Backend, CubeContact, Partner};
use super::{HullMount, PadJoint, RapierParams};
use crate::error::{check_finite, Result, SimError};
use crate::robot::description::{GeomShape, JointKind, RobotDescription};
use crate::robot::RobotModel;
use crate::scene;
use crate::scene::Scene;
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;
use rapier3d::utils::OrthonormalBasis;

mod build;

fn v3(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

fn nv3(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

fn rot(q: &UnitQuaternion<f64>) -> Rotation {
    let c = q.coords;
    Rotation::from_xyzw(c.x as f32, c.y as f32, c.z as f32, c.w as f32).normalize()
}

fn pose(p: &Isometry3<f64>) -> Pose {
    Pose::from_parts(v3(&p.translation.vector), rot(&p.rotation))
}

fn npose(p: &Pose) -> Isometry3<f64> {
    let q = p.rotation;
    Isometry3::from_parts(
        Translation3::from(nv3(p.translation)),
        UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
            q.w as f64, q.x as f64, q.y as f64, q.z as f64,
        )),
    )
}

fn mat3(m: &Matrix3<f64>) -> Matrix {
    Matrix::from_cols(
        Vector::new(m[(0, 0)] as f32, m[(1, 0)] as f32, m[(2, 0)] as f32),
        Vector::new(m[(0, 1)] as f32, m[(1, 1)] as f32, m[(2, 1)] as f32),
        Vector::new(m[(0, 2)] as f32, m[(1, 2)] as f32, m[(2, 2)] as f32),
    )
}

fn groups(class: Class) -> InteractionGroups {
    InteractionGroups::new(
        Group::from_bits_truncate(class.bit()),
        Group::from_bits_truncate(class.filter()),
        InteractionTestMode::And,
    )
}

/// One movable dof as rapier sees it.
#[derive(Clone, Debug)]
struct Dof {
    kind: JointKind,
    child: RigidBodyHandle,
    parent: RigidBodyHandle,
    /// Joint axis in the child body frame.
    axis_local: Vector3<f64>,
    /// Offset of this dof in the multibody's generalised vectors.
    assembly: usize,
    /// Dry friction (N m or N).
    friction_loss: f64,
}

/// The rapier world of one episode.
struct World {
    pw: PhysicsWorld,
    robot_bodies: Vec<RigidBodyHandle>,
    dofs: Vec<Dof>,
    multibody_of: RigidBodyHandle,
    cube: RigidBodyHandle,
    cube_collider: ColliderHandle,
    /// Partner of every collider, indexed by the collider handle's index.
    partners: Vec<(ColliderHandle, Partner, Class)>,
    torques: [f64; 7],
    targets: [f64; 2],
    forces: [f64; 2],
    cap: f64,
    time: f64,
}

/// The rapier3d backend.
pub struct RapierBackend {
    robot: RobotDescription,
    model: RobotModel,
    params: RapierParams,
    kp: [f64; 2],
    ctrl_range: [[f64; 2]; 2],
    world: Option<World>,
}

impl RapierBackend {
    /// A backend for `robot` with the default solver settings.
    pub fn new(robot: RobotDescription) -> Result<Self> {
        Self::with_params(robot, RapierParams::default())
    }

    /// A backend with explicit solver settings.
    pub fn with_params(robot: RobotDescription, params: RapierParams) -> Result<Self> {
        collision::check_robot(&robot)?;
        if params.solver_iterations == 0
            || !(params.contact_hz > 0.0)
            || !(params.static_contact_hz > 0.0)
        {
            return Err(SimError::InvalidParameter {
                name: "rapier solver settings".into(),
                value: params.contact_hz,
                why: "solver_iterations >= 1 and positive contact frequencies required".into(),
            });
        }
        let model = RobotModel::new(robot.clone(), scene::robot_base());
        for (d, name) in scene::ARM_JOINTS
            .iter()
            .chain(scene::FINGER_JOINTS.iter())
            .enumerate()
        {
            if model.dof_index(name) != Some(d) {
                return Err(SimError::UrdfInvalid {
                    origin: robot.name.clone(),
                    message: format!("movable joints must be the 7 arm joints then the 2 fingers; `{name}` is not dof {d}"),
                });
            }
        }
        let mut kp = [0.0; 2];
        let mut ctrl_range = [[0.0; 2]; 2];
        for (k, j) in scene::FINGER_JOINTS.iter().enumerate() {
            let a = robot
                .actuators
                .iter()
                .find(|a| a.joint == *j)
                .expect("checked by check_robot");
            kp[k] = a.kp;
            ctrl_range[k] = a.ctrl_range;
        }
        Ok(RapierBackend {
            robot,
            model,
            params,
            kp,
            ctrl_range,
            world: None,
        })
    }

    /// The solver settings.
    pub fn params(&self) -> &RapierParams {
        &self.params
    }

    fn world(&self) -> &World {
        self.world
            .as_ref()
            .expect("RapierBackend used before reset()")
    }

    fn multibody(w: &World) -> &Multibody {
        let id =
            w.pw.multibody_joints
                .rigid_body_link(w.multibody_of)
                .expect("robot is a multibody");
        w.pw.multibody_joints
            .get_multibody(id.multibody)
            .expect("multibody exists")
    }

    fn apply_joint_forces(&mut self) {
        let q = self.qpos();
        let qd = self.qvel();
        let v0 = self.params.friction_loss_velocity;
        let w = self.world.as_mut().expect("reset first");
        let mut gen = [0.0f64; 9];
        gen[..7].copy_from_slice(&w.torques);
        for k in 0..2 {
            let lo = self.ctrl_range[k][0];
            let hi = self.ctrl_range[k][1];
            let target = w.targets[k].clamp(lo, hi);
            let f = (self.kp[k] * (target - q[7 + k])).clamp(-w.cap, w.cap);
            w.forces[k] = f;
            gen[7 + k] = f;
        }
        for &b in &w.robot_bodies {
            let rb = &mut w.pw.bodies[b];
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        for (d, dof) in w.dofs.iter().enumerate() {
            let tau = (gen[d] - dof.friction_loss * (qd[d] / v0).tanh()) as f32;
            if tau == 0.0 {
                continue;
            }
            let child_pose = *w.pw.bodies[dof.child].position();
            let axis = child_pose.rotation * v3(&dof.axis_local);
            match dof.kind {
                JointKind::Revolute => {
                    w.pw.bodies[dof.child].add_torque(axis * tau, false);
                    w.pw.bodies[dof.parent].add_torque(-axis * tau, false);
                }
                _ => {
                    let p = w.pw.bodies[dof.child].center_of_mass();
                    w.pw.bodies[dof.child].add_force_at_point(axis * tau, p, false);
                    w.pw.bodies[dof.parent].add_force_at_point(-axis * tau, p, false);
                }
            }
        }
    }

    fn check_state(&self) -> Result<()> {
        let w = self.world();
        let c = w.pw.bodies[w.cube].translation();
        let q = self.qpos();
        let qd = self.qvel();
        let bad =
            if !(c.is_finite() && c.x.abs() < 5.0 && c.y.abs() < 5.0 && c.z > -1.0 && c.z < 5.0) {
                Some(format!("box centre at ({}, {}, {}) m", c.x, c.y, c.z))
            } else if let Some(d) = q.iter().chain(qd.iter()).position(|v| !v.is_finite()) {
                Some(format!("joint state component {d} is not finite"))
            } else {
                qd.iter()
                    .position(|v| v.abs() > 100.0)
                    .map(|d| format!("joint {d} velocity {} exceeds 100", qd[d]))
            };
        match bad {
            Some(detail) => Err(SimError::Diverged {
                time_s: w.time,
                detail,
            }),
            None => Ok(()),
        }
    }
}

impl Backend for RapierBackend {
    fn name(&self) -> &'static str {
        "rapier"
    }

    fn parameters(&self) -> String {
        format!(
            "rapier3d 0.36.1 {}",
            serde_json::to_string(&self.params).expect("parameters serialise")
        )
    }

    fn reset(&mut self, scene: &Scene) -> Result<()> {
        self.world = Some(self.build(scene)?);
        Ok(())
    }

    fn set_arm_torques(&mut self, torques: &[f64; 7]) -> Result<()> {
        check_finite("arm torque", torques)?;
        self.world.as_mut().expect("reset first").torques = *torques;
        Ok(())
    }

    fn set_finger_targets(&mut self, targets: [f64; 2]) -> Result<()> {
        check_finite("finger target", &targets)?;
        self.world.as_mut().expect("reset first").targets = targets;
        Ok(())
    }

    fn step(&mut self) -> Result<()> {
        self.apply_joint_forces();
        let w = self.world.as_mut().expect("reset first");
        w.pw.step();
        w.time += scene::TIMESTEP_S;
        self.check_state()
    }

    fn time(&self) -> f64 {
        self.world().time
    }

    fn qpos(&self) -> [f64; 9] {
        let w = self.world();
        let mb = Self::multibody(w);
        let mut q = [0.0; 9];
        for (d, dof) in w.dofs.iter().enumerate() {
            let link = mb
                .links()
                .find(|l| l.rigid_body_handle() == dof.child)
                .expect("dof link");
            let c = link.joint().coords();
            q[d] = match dof.kind {
                JointKind::Revolute => c[3] as f64,
                _ => c[0] as f64,
            };
        }
        q
    }

    fn qvel(&self) -> [f64; 9] {
        let w = self.world();
        let v = Self::multibody(w).generalized_velocity();
        let mut qd = [0.0; 9];
        for (d, dof) in w.dofs.iter().enumerate() {
            qd[d] = v[dof.assembly] as f64;
        }
        qd
    }

    fn cube_pose(&self) -> Isometry3<f64> {
        let w = self.world();
        npose(w.pw.bodies[w.cube].position())
    }

    fn cube_velocity(&self) -> (Vector3<f64>, Vector3<f64>) {
        let w = self.world();
        let rb = &w.pw.bodies[w.cube];
        (nv3(rb.angvel()), nv3(rb.linvel()))
    }

    fn cube_contacts(&self, out: &mut Vec<CubeContact>) {
        out.clear();
        let w = self.world();
        let inv_dt = 1.0 / scene::TIMESTEP_S;
        for pair in w.pw.narrow_phase.contact_pairs_with(w.cube_collider) {
            let (other, s) = if pair.collider1 == w.cube_collider {
                (pair.collider2, 1.0)
            } else {
                (pair.collider1, -1.0)
            };
            let (partner, geom) = w
                .partners
                .iter()
                .find(|(h, _, _)| *h == other)
                .map(|(_, p, c)| (*p, *c))
                .unwrap_or((Partner::Other, Class::Arm));
            for m in pair.solver_manifolds() {
                // Force on collider 1 points along −normal; tangents as rapier's solver builds them.
                let dir1 = -m.data.normal;
                let t1 = dir1.orthonormal_vector();
                let t2 = dir1.cross(t1);
                for sc in m.data.solver_contacts.iter() {
                    let idx = sc.contact_indices()[0] as usize;
                    let Some(pt) = m.points.get(idx) else {
                        continue;
                    };
                    let lam = pt.data.impulse as f64;
                    // Speculative contacts (separated, no impulse) are not contacts; MuJoCo
                    // reports only touching pairs.
                    if lam <= 0.0 && sc.dist > 0.0 {
                        continue;
                    }
                    let ti = pt.data.tangent_impulse;
                    let normal = nv3(dir1) * s;
                    let shear = (nv3(t1) * ti.x as f64 + nv3(t2) * ti.y as f64) * s;
                    let (p1, p2) = m.data.solver_contact_world_points(sc, &w.pw.bodies);
                    out.push(CubeContact {
                        partner,
                        geom,
                        point: (nv3(p1) + nv3(p2)) * 0.5,
                        normal,
                        normal_force: lam * inv_dt,
                        force: (normal * lam + shear) * inv_dt,
                    });
                }
            }
        }
    }

    fn finger_forces(&self) -> [f64; 2] {
        self.world().forces
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
