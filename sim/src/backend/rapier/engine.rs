//! [`RapierBackend`]: the scene as one rapier multibody, stepped at 0.002 s (see the parent
//! module for the model).
use super::super::collision::{self, Class};
use super::super::{Backend, CubeContact, Partner};
use super::{HullMount, RapierParams};
use crate::condition::Condition;
use crate::error::{check_finite, Result, SimError};
use crate::robot::description::{GeomShape, JointKind, RobotDescription};
use crate::robot::RobotModel;
use crate::scene;
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;
use rapier3d::utils::OrthonormalBasis;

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

    fn build(&self, cond: &Condition) -> Result<World> {
        cond.validate()?;
        let mut pw = PhysicsWorld::new();
        pw.gravity = Vector::new(0.0, 0.0, scene::GRAVITY[2] as f32);
        let ip = &mut pw.integration_parameters;
        ip.dt = scene::TIMESTEP_S as f32;
        ip.num_solver_iterations = self.params.solver_iterations;
        ip.num_internal_pgs_iterations = self.params.pgs_iterations.max(1);
        ip.friction_in_bias_pass = self.params.friction_in_bias_pass;
        ip.normalized_prediction_distance = self.params.prediction_distance as f32;
        ip.friction_model = FrictionModel::Coulomb;
        ip.contact_softness = SpringCoefficients {
            natural_frequency: self.params.contact_hz as f32,
            damping_ratio: self.params.contact_damping_ratio as f32,
        };
        ip.static_contact_softness = SpringCoefficients {
            natural_frequency: self.params.static_contact_hz as f32,
            damping_ratio: self.params.static_contact_damping_ratio as f32,
        };
        // Keep contact points fresh every step: recycled manifolds would hide small motions
        // from the per-substep force trace.
        ip.contact_recycling = false;

        let mut partners = Vec::new();
        let material = |collider: ColliderBuilder, friction: f64| {
            collider
                .density(0.0)
                .friction(friction as f32)
                .friction_combine_rule(CoefficientCombineRule::Max)
                .restitution(0.0)
        };

        // Table and floor.
        let table = pw
            .bodies
            .insert(RigidBodyBuilder::fixed().translation(v3(&scene::table_center())));
        let [tx, ty, tz] = scene::TABLE_HALF;
        let h = pw.colliders.insert_with_parent(
            material(
                ColliderBuilder::cuboid(tx as f32, ty as f32, tz as f32),
                scene::TABLE_FRICTION[0],
            )
            .collision_groups(groups(Class::Table)),
            table,
            &mut pw.bodies,
        );
        partners.push((h, Partner::Table, Class::Table));
        let floor = pw
            .bodies
            .insert(RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.05)));
        let h = pw.colliders.insert_with_parent(
            material(ColliderBuilder::cuboid(3.0, 3.0, 0.05), 1.0)
                .collision_groups(groups(Class::Floor)),
            floor,
            &mut pw.bodies,
        );
        partners.push((h, Partner::Floor, Class::Floor));

        // The box.
        let inertia = scene::box_inertia(cond.mass, cond.half_size);
        let cube = pw.bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(v3(&Vector3::from(cond.cube_init)))
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    cond.mass as f32,
                    Vector::new(inertia[0] as f32, inertia[1] as f32, inertia[2] as f32),
                ))
                .can_sleep(false),
        );
        let [hx, hy, hz] = cond.half_size;
        let cube_collider = pw.colliders.insert_with_parent(
            material(
                ColliderBuilder::cuboid(hx as f32, hy as f32, hz as f32),
                cond.friction,
            )
            .collision_groups(groups(Class::Cube)),
            cube,
            &mut pw.bodies,
        );

        // The robot: group every link with its welded descendants.
        let desc = &self.robot;
        let q0 = scene::reset_qpos();
        let kin = self.model.kinematics(&q0);
        let n = desc.links.len();
        // group[i] = the link whose rapier body carries link i.
        let mut group = vec![0usize; n];
        let compliant = |i: usize| {
            self.params.pad_stiffness > 0.0
                && scene::PAD_LINKS.contains(&desc.links[i].name.as_str())
        };
        for i in 1..n {
            let j = &desc.joints[desc.links[i]
                .parent_joint
                .expect("non-root link has a joint")];
            group[i] = if j.kind == JointKind::Fixed && !compliant(i) {
                group[j.parent]
            } else {
                i
            };
        }
        let mut handles: Vec<Option<RigidBodyHandle>> = vec![None; n];
        let mut robot_bodies = Vec::new();
        for g in 0..n {
            if group[g] != g {
                continue;
            }
            let frame = kin.pose(g);
            // Mass properties of the group in the frame of link g (f64, then one conversion).
            let (mut mass, mut first) = (0.0, Vector3::zeros());
            let mut members = Vec::new();
            for i in 0..n {
                if group[i] == g {
                    let rel = frame.inverse() * kin.pose(i);
                    if let Some(inr) = &desc.links[i].inertial {
                        let c = rel * Point3::from(inr.com());
                        let r = rel.rotation.to_rotation_matrix();
                        let ic = r.matrix() * inr.inertia_in_link() * r.matrix().transpose();
                        mass += inr.mass;
                        first += inr.mass * c.coords;
                        members.push((inr.mass, c.coords, ic));
                    }
                }
            }
            let builder = if g == 0 {
                RigidBodyBuilder::fixed()
            } else {
                if mass <= 0.0 {
                    return Err(SimError::UrdfInvalid {
                        origin: desc.name.clone(),
                        message: format!(
                            "link `{}` and its welded children have no mass",
                            desc.links[g].name
                        ),
                    });
                }
                let com = first / mass;
                let mut inertia = Matrix3::zeros();
                for (m, c, ic) in &members {
                    let d = c - com;
                    inertia += ic + *m * (Matrix3::identity() * d.dot(&d) - d * d.transpose());
                }
                RigidBodyBuilder::dynamic()
                    .additional_mass_properties(MassProperties::with_inertia_matrix(
                        v3(&com),
                        mass as f32,
                        mat3(&inertia),
                    ))
                    .can_sleep(false)
            };
            let handle = pw.bodies.insert(builder.pose(pose(frame)));
            handles[g] = Some(handle);
            robot_bodies.push(handle);
        }

        // Collision geometry. A finger hull rides on its finger, or with
        // `HullMount::Pad` on the sprung pad body (see `RapierParams::hull_mount`).
        let pad_group = |k: usize| {
            desc.link_index(scene::PAD_LINKS[k])
                .map(|l| group[l])
                .filter(|_| self.params.pad_stiffness > 0.0)
        };
        for (i, link) in desc.links.iter().enumerate() {
            let class = collision::link_class(&link.name);
            if class == Class::Arm {
                continue;
            }
            let partner = match class.finger() {
                Some(k) => Partner::Finger(k),
                None if class == Class::Hand => Partner::Hand,
                None => Partner::Other,
            };
            let friction = if class.finger().is_some() {
                cond.friction
            } else {
                link.material.friction[0]
            };
            let hull = matches!(class, Class::Hull1 | Class::Hull2);
            let carrier = match (hull, self.params.hull_mount, class.finger()) {
                (true, HullMount::Pad, Some(k)) => pad_group(k as usize).unwrap_or(group[i]),
                _ => group[i],
            };
            let handle = handles[carrier].expect("every group has a body");
            let rel = kin.pose(carrier).inverse() * kin.pose(i);
            for geom in &link.collisions {
                let local = pose(&(rel * geom.origin));
                let builder = match &geom.shape {
                    GeomShape::Box { half } => {
                        ColliderBuilder::cuboid(half.x as f32, half.y as f32, half.z as f32)
                            .position(local)
                    }
                    GeomShape::Cylinder {
                        radius,
                        half_length,
                    } => {
                        // rapier cylinders run along y; compose the turn to our z convention.
                        let r = Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2);
                        ColliderBuilder::cylinder(*half_length as f32, *radius as f32)
                            .position(Pose::from_parts(local.translation, local.rotation * r))
                    }
                    GeomShape::Capsule {
                        radius,
                        half_length,
                    } => ColliderBuilder::capsule_z(*half_length as f32, *radius as f32)
                        .position(local),
                    GeomShape::Sphere { radius } => {
                        ColliderBuilder::ball(*radius as f32).position(local)
                    }
                    GeomShape::ConvexMesh { vertices, file } => {
                        let pts: Vec<Vector> = vertices.iter().map(v3).collect();
                        ColliderBuilder::convex_hull(&pts)
                            .ok_or_else(|| SimError::UrdfInvalid {
                                origin: desc.name.clone(),
                                message: format!(
                                    "link `{}`: mesh `{file}` has no convex hull in rapier",
                                    link.name
                                ),
                            })?
                            .position(local)
                    }
                };
                let builder = material(builder, friction).collision_groups(groups(class));
                let h = pw
                    .colliders
                    .insert_with_parent(builder, handle, &mut pw.bodies);
                partners.push((h, partner, class));
            }
        }

        // Movable joints.
        let mut dofs = Vec::new();
        let mut pads = Vec::new();
        let mut joint_handles = Vec::new();
        for (ji, j) in desc.joints.iter().enumerate() {
            let pad = j.kind == JointKind::Fixed && compliant(j.child);
            if j.kind == JointKind::Fixed && !pad {
                continue;
            }
            let g_parent = group[j.parent];
            let parent_in_group = kin.pose(g_parent).inverse() * kin.pose(j.parent);
            // A compliant pad slides along its finger's closing axis, expressed in the pad frame.
            let axis = if pad {
                let finger_joint = &desc.joints[desc.links[j.parent]
                    .parent_joint
                    .expect("pad's finger has a joint")];
                j.origin.rotation.inverse() * finger_joint.axis.into_inner()
            } else {
                j.axis.into_inner()
            };
            let kind = if pad { JointKind::Prismatic } else { j.kind };
            let limits = if pad { [-0.004, 0.004] } else { j.limits };
            let align = Rotation::from_rotation_arc(Vector::X, v3(&axis).normalize());
            let frame1 = pose(&(parent_in_group * j.origin));
            let frame1 = Pose::from_parts(frame1.translation, frame1.rotation * align);
            let frame2 = Pose::from_rotation(align);
            let (mask, axis_id) = match kind {
                JointKind::Revolute => (JointAxesMask::LOCKED_REVOLUTE_AXES, JointAxis::AngX),
                _ => (JointAxesMask::LOCKED_PRISMATIC_AXES, JointAxis::LinX),
            };
            let mut b = GenericJointBuilder::new(mask)
                .local_frame1(frame1)
                .local_frame2(frame2)
                .contacts_enabled(false);
            if limits[0].is_finite() && limits[1].is_finite() {
                b = b.limits(axis_id, [limits[0] as f32, limits[1] as f32]);
            }
            let parent = handles[g_parent].expect("group root has a body");
            let child = handles[j.child].expect("movable-joint child is a group root");
            let jh = pw
                .multibody_joints
                .insert(parent, child, b.build(), true)
                .ok_or_else(|| SimError::Engine {
                    engine: "rapier",
                    message: format!("joint `{}` would close a loop", j.name),
                })?;
            if pad {
                pads.push(child);
            } else {
                joint_handles.push((ji, jh));
                dofs.push(Dof {
                    kind: j.kind,
                    child,
                    parent,
                    axis_local: axis,
                    assembly: 0,
                    friction_loss: j.friction,
                });
            }
        }
        let multibody_of = dofs[0].child;
        // rapier settles multibody topology (dof layout, link masses) inside a step; a step of
        // zero length applies the insertions without moving anything.
        pw.integration_parameters.dt = 0.0;
        pw.step();
        pw.integration_parameters.dt = scene::TIMESTEP_S as f32;
        // Dof offsets, damping, armature, dry friction and the reset configuration.
        {
            let link_id = *pw
                .multibody_joints
                .rigid_body_link(multibody_of)
                .expect("robot is a multibody");
            let mb = pw
                .multibody_joints
                .get_multibody_mut(link_id.multibody)
                .expect("multibody exists");
            for (d, (ji, _)) in joint_handles.iter().enumerate() {
                let child = dofs[d].child;
                let lid = mb
                    .links()
                    .position(|l| l.rigid_body_handle() == child)
                    .expect("child link in multibody");
                dofs[d].assembly = mb.link(lid).expect("link").assembly_id();
                let j = &desc.joints[*ji];
                let a = dofs[d].assembly;
                mb.damping_mut()[a] = j.damping as f32;
                mb.armature_mut()[a] = j.armature as f32;
            }
            for &child in &pads {
                let lid = mb
                    .links()
                    .position(|l| l.rigid_body_handle() == child)
                    .expect("pad link in multibody");
                let a = mb.link(lid).expect("link").assembly_id();
                mb.damping_mut()[a] = self.params.pad_damping as f32;
                // Implicit spring on the pad's linear X coordinate, rest at the welded pose.
                mb.link_mut(lid).expect("link").joint.set_spring(
                    0,
                    self.params.pad_stiffness as f32,
                    0.0,
                );
            }
            if mb.ndofs() != dofs.len() + pads.len() {
                return Err(SimError::Engine {
                    engine: "rapier",
                    message: format!(
                        "multibody has {} dofs, expected {}",
                        mb.ndofs(),
                        dofs.len() + pads.len()
                    ),
                });
            }
            let mut disp = vec![0.0f32; mb.ndofs()];
            for (d, dof) in dofs.iter().enumerate() {
                disp[dof.assembly] = q0[d] as f32;
            }
            mb.apply_displacements(&disp);
            mb.forward_kinematics(&pw.bodies, false);
            mb.update_rigid_bodies(&mut pw.bodies, true);
        }

        Ok(World {
            pw,
            robot_bodies,
            dofs,
            multibody_of,
            cube,
            cube_collider,
            partners,
            torques: [0.0; 7],
            targets: [q0[7], q0[8]],
            forces: [0.0; 2],
            cap: cond.actuator_cap,
            time: 0.0,
        })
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

    fn reset(&mut self, condition: &Condition) -> Result<()> {
        self.world = Some(self.build(condition)?);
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
}
