//! One episode's rapier world, built in steps from the robot description and a condition:
//! solver settings, the statics, the box, the robot's bodies (each link grouped with its
//! welded children), their colliders, the joints, and the multibody's dof settings at the
//! reset configuration. The insertion order is the engine's handle order, which the solver
//! follows: it is part of the behaviour.
use super::*;
use crate::robot::Kinematics;

/// A collider of `friction` with the scene's common material (no density, no restitution,
/// the larger friction of a pair wins as in MuJoCo).
fn material(collider: ColliderBuilder, friction: f64) -> ColliderBuilder {
    collider
        .density(0.0)
        .friction(friction as f32)
        .friction_combine_rule(CoefficientCombineRule::Max)
        .restitution(0.0)
}

type Partners = Vec<(ColliderHandle, Partner, Class)>;

/// The movable joints as inserted: the arm and finger dofs with their description joint, and
/// the sprung pads' bodies.
struct Joints {
    dofs: Vec<Dof>,
    joint_of_dof: Vec<usize>,
    pads: Vec<RigidBodyHandle>,
}

impl RapierBackend {
    pub(super) fn build(&self, scene: &Scene) -> Result<World> {
        scene.validate()?;
        let mut pw = self.physics_world();
        let mut partners = Vec::new();
        add_table_and_floor(&mut pw, &mut partners);
        let (cube, cube_collider) = add_box(&mut pw, scene);
        let q0 = scene::reset_qpos();
        let kin = self.model.kinematics(&q0);
        let group = self.body_groups();
        let handles = self.add_robot_bodies(&mut pw, &kin, &group)?;
        let robot_bodies = handles.iter().flatten().copied().collect();
        self.add_robot_colliders(&mut pw, scene, &kin, &group, &handles, &mut partners)?;
        let joints = self.add_joints(&mut pw, &kin, &group, &handles)?;
        let multibody_of = joints.dofs[0].child;
        let dofs = self.settle(&mut pw, joints, &q0)?;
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
            cap: scene.finger_force_cap,
            time: 0.0,
        })
    }

    /// An empty world with gravity and the solver settings of [`RapierParams`].
    fn physics_world(&self) -> PhysicsWorld {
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
        ip.normalized_max_corrective_velocity = self.params.max_corrective_velocity as f32;
        pw
    }

    /// Whether link `i` is a sprung pad (its own body on a prismatic spring) rather than
    /// welded to its finger.
    fn compliant(&self, i: usize) -> bool {
        self.params.pad_stiffness > 0.0
            && scene::PAD_LINKS.contains(&self.robot.links[i].name.as_str())
    }

    /// `group[i]`: the link whose rapier body carries link `i` (a link and its welded
    /// descendants share one body).
    fn body_groups(&self) -> Vec<usize> {
        let desc = &self.robot;
        let n = desc.links.len();
        let mut group = vec![0usize; n];
        for i in 1..n {
            let j = &desc.joints[desc.links[i]
                .parent_joint
                .expect("non-root link has a joint")];
            group[i] = if j.kind == JointKind::Fixed && !self.compliant(i) {
                group[j.parent]
            } else {
                i
            };
        }
        group
    }

    /// One body per group at its reset pose, with the group's combined mass properties
    /// (fixed for the base); `handles[g]` is the body of group root `g`.
    fn add_robot_bodies(
        &self,
        pw: &mut PhysicsWorld,
        kin: &Kinematics,
        group: &[usize],
    ) -> Result<Vec<Option<RigidBodyHandle>>> {
        let desc = &self.robot;
        let n = desc.links.len();
        let mut handles: Vec<Option<RigidBodyHandle>> = vec![None; n];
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
            handles[g] = Some(pw.bodies.insert(builder.pose(pose(frame))));
        }
        Ok(handles)
    }

    /// The collision geometry of every link that can touch the box, table or floor. A
    /// finger hull rides on its finger, or with `HullMount::Pad` on the sprung pad body (see
    /// `RapierParams::hull_mount`).
    fn add_robot_colliders(
        &self,
        pw: &mut PhysicsWorld,
        scene: &Scene,
        kin: &Kinematics,
        group: &[usize],
        handles: &[Option<RigidBodyHandle>],
        partners: &mut Partners,
    ) -> Result<()> {
        let desc = &self.robot;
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
                scene.friction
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
        Ok(())
    }

    /// The movable joints as multibody joints (contacts between joined bodies off), and each
    /// sprung pad as a prismatic joint along its finger's closing axis, ±4 mm.
    fn add_joints(
        &self,
        pw: &mut PhysicsWorld,
        kin: &Kinematics,
        group: &[usize],
        handles: &[Option<RigidBodyHandle>],
    ) -> Result<Joints> {
        let desc = &self.robot;
        let mut out = Joints {
            dofs: Vec::new(),
            joint_of_dof: Vec::new(),
            pads: Vec::new(),
        };
        for (ji, j) in desc.joints.iter().enumerate() {
            let pad = j.kind == JointKind::Fixed && self.compliant(j.child);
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
            if pad && self.params.pad_joint == PadJoint::Impulse {
                // The spring as a force-based position motor (N/m, N s/m) toward the welded pose.
                let joint = b
                    .motor_model(JointAxis::LinX, MotorModel::ForceBased)
                    .motor_position(
                        JointAxis::LinX,
                        0.0,
                        self.params.pad_stiffness as f32,
                        self.params.pad_damping as f32,
                    )
                    .build();
                pw.impulse_joints.insert(parent, child, joint, true);
                continue;
            }
            pw.multibody_joints
                .insert(parent, child, b.build(), true)
                .ok_or_else(|| SimError::Engine {
                    engine: "rapier",
                    message: format!("joint `{}` would close a loop", j.name),
                })?;
            if pad {
                out.pads.push(child);
            } else {
                out.joint_of_dof.push(ji);
                out.dofs.push(Dof {
                    kind: j.kind,
                    child,
                    parent,
                    axis_local: axis,
                    assembly: 0,
                    friction_loss: j.friction,
                });
            }
        }
        Ok(out)
    }

    /// Lets rapier settle the multibody's topology, then sets each dof's offset, damping and
    /// armature, the pads' springs, and the reset configuration `q0`; returns the dofs with
    /// their offsets.
    fn settle(&self, pw: &mut PhysicsWorld, joints: Joints, q0: &[f64]) -> Result<Vec<Dof>> {
        let desc = &self.robot;
        let Joints {
            mut dofs,
            joint_of_dof,
            pads,
        } = joints;
        // rapier settles multibody topology (dof layout, link masses) inside a step; a step of
        // zero length applies the insertions without moving anything.
        pw.integration_parameters.dt = 0.0;
        pw.step();
        pw.integration_parameters.dt = scene::TIMESTEP_S as f32;
        let link_id = *pw
            .multibody_joints
            .rigid_body_link(dofs[0].child)
            .expect("robot is a multibody");
        let mb = pw
            .multibody_joints
            .get_multibody_mut(link_id.multibody)
            .expect("multibody exists");
        for (d, &ji) in joint_of_dof.iter().enumerate() {
            let child = dofs[d].child;
            let lid = mb
                .links()
                .position(|l| l.rigid_body_handle() == child)
                .expect("child link in multibody");
            dofs[d].assembly = mb.link(lid).expect("link").assembly_id();
            let j = &desc.joints[ji];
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
        Ok(dofs)
    }
}

/// The table (the box's support, friction from the scene) and a floor under everything.
fn add_table_and_floor(pw: &mut PhysicsWorld, partners: &mut Partners) {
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
}

/// The box of the scene: its mass, inertia, size, friction and start pose.
fn add_box(pw: &mut PhysicsWorld, spec: &Scene) -> (RigidBodyHandle, ColliderHandle) {
    let inertia = scene::box_inertia(spec.box_mass, spec.box_half_size);
    let cube = pw.bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(v3(&Vector3::from(spec.box_start)))
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                spec.box_mass as f32,
                Vector::new(inertia[0] as f32, inertia[1] as f32, inertia[2] as f32),
            ))
            .can_sleep(false),
    );
    let [hx, hy, hz] = spec.box_half_size;
    let collider = pw.colliders.insert_with_parent(
        material(
            ColliderBuilder::cuboid(hx as f32, hy as f32, hz as f32),
            spec.friction,
        )
        .collision_groups(groups(Class::Cube)),
        cube,
        &mut pw.bodies,
    );
    (cube, collider)
}
