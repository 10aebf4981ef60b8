//! The robot model: kinematics and rigid-body dynamics of a [`RobotDescription`], independent
//! of any physics engine.
//!
//! The controller computes torques from this model for every engine, so rapier and MuJoCo
//! receive identical commands for identical states. Quantities follow MuJoCo's conventions:
//! the joint-space mass matrix includes joint armature (MuJoCo `qM`), and [`RobotModel::bias`]
//! is gravity plus Coriolis and centrifugal forces (MuJoCo `qfrc_bias`, no passive forces).
//!
//! Implementation: spatial vectors (angular; linear) in the world frame, referred to the world
//! origin. Inverse dynamics by the recursive Newton–Euler algorithm, the mass matrix by the
//! composite-rigid-body algorithm. All in f64.
pub mod description;

use description::{JointKind, RobotDescription};
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Matrix6, Point3, Vector3, Vector6};

/// Skew-symmetric cross-product matrix: `skew(a) * b == a × b`.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

fn split(v: &Vector6<f64>) -> (Vector3<f64>, Vector3<f64>) {
    (
        v.fixed_rows::<3>(0).into_owned(),
        v.fixed_rows::<3>(3).into_owned(),
    )
}

fn join(a: Vector3<f64>, b: Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// Motion cross product `v ×m m`.
fn cross_motion(v: &Vector6<f64>, m: &Vector6<f64>) -> Vector6<f64> {
    let (w, vo) = split(v);
    let (mw, mv) = split(m);
    join(w.cross(&mw), w.cross(&mv) + vo.cross(&mw))
}

/// Force cross product `v ×f f`.
fn cross_force(v: &Vector6<f64>, f: &Vector6<f64>) -> Vector6<f64> {
    let (w, vo) = split(v);
    let (n, fl) = split(f);
    join(w.cross(&n) + vo.cross(&fl), w.cross(&fl))
}

/// Per-link data the algorithms need, derived from the description once.
#[derive(Clone, Debug)]
struct Body {
    parent: Option<usize>,
    /// Joint pose in the parent frame at q = 0 (identity for the root).
    origin: Isometry3<f64>,
    kind: JointKind,
    axis: Vector3<f64>,
    dof: Option<usize>,
    mass: f64,
    /// Centre of mass in the link frame.
    com: Vector3<f64>,
    /// Inertia about the centre of mass in the link frame.
    inertia: Matrix3<f64>,
}

/// Link poses and joint frames at one configuration.
#[derive(Clone, Debug)]
pub struct Kinematics {
    /// World pose of every link frame, in description order.
    pub poses: Vec<Isometry3<f64>>,
    /// Motion subspace of every dof in world coordinates at the world origin.
    subspace: Vec<Vector6<f64>>,
}

impl Kinematics {
    /// World pose of a link.
    pub fn pose(&self, link: usize) -> &Isometry3<f64> {
        &self.poses[link]
    }
}

/// Kinematics and dynamics of a fixed-base tree of revolute, prismatic and fixed joints.
#[derive(Clone, Debug)]
pub struct RobotModel {
    desc: RobotDescription,
    base: Isometry3<f64>,
    bodies: Vec<Body>,
    /// dof index → joint index.
    dof_joints: Vec<usize>,
    armature: Vec<f64>,
}

impl RobotModel {
    /// Builds the model of `desc` with its root link welded at `base` (world frame).
    pub fn new(desc: RobotDescription, base: Isometry3<f64>) -> Self {
        let mut bodies = Vec::with_capacity(desc.links.len());
        let mut dof_joints = Vec::new();
        for link in &desc.links {
            let (parent, origin, kind, axis, dof) = match link.parent_joint {
                None => (
                    None,
                    Isometry3::identity(),
                    JointKind::Fixed,
                    Vector3::zeros(),
                    None,
                ),
                Some(ji) => {
                    let j = &desc.joints[ji];
                    let dof = (j.kind != JointKind::Fixed).then(|| {
                        dof_joints.push(ji);
                        dof_joints.len() - 1
                    });
                    (Some(j.parent), j.origin, j.kind, j.axis.into_inner(), dof)
                }
            };
            let (mass, com, inertia) = match &link.inertial {
                Some(i) => (i.mass, i.com(), i.inertia_in_link()),
                None => (0.0, Vector3::zeros(), Matrix3::zeros()),
            };
            bodies.push(Body {
                parent,
                origin,
                kind,
                axis,
                dof,
                mass,
                com,
                inertia,
            });
        }
        let armature = dof_joints
            .iter()
            .map(|&j| desc.joints[j].armature)
            .collect();
        RobotModel {
            desc,
            base,
            bodies,
            dof_joints,
            armature,
        }
    }

    /// The description the model was built from.
    pub fn description(&self) -> &RobotDescription {
        &self.desc
    }

    /// World pose of the root link.
    pub fn base(&self) -> &Isometry3<f64> {
        &self.base
    }

    /// Number of degrees of freedom (movable joints).
    pub fn ndof(&self) -> usize {
        self.dof_joints.len()
    }

    /// Joint index of each dof.
    pub fn dof_joint(&self, dof: usize) -> &description::Joint {
        &self.desc.joints[self.dof_joints[dof]]
    }

    /// The dof driven by the named joint.
    pub fn dof_index(&self, joint: &str) -> Option<usize> {
        self.dof_joints
            .iter()
            .position(|&j| self.desc.joints[j].name == joint)
    }

    /// The link with this name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.desc.link_index(name)
    }

    /// The dof of the joint whose child is `link`, if movable.
    pub fn link_dof(&self, link: usize) -> Option<usize> {
        self.bodies[link].dof
    }

    /// Parent link of `link`.
    pub fn parent(&self, link: usize) -> Option<usize> {
        self.bodies[link].parent
    }

    /// Link poses for joint positions `q` (rad or m, dof order).
    pub fn kinematics(&self, q: &[f64]) -> Kinematics {
        assert_eq!(
            q.len(),
            self.ndof(),
            "RobotModel::kinematics: wrong q length"
        );
        let n = self.bodies.len();
        let mut poses = Vec::with_capacity(n);
        let mut subspace = vec![Vector6::zeros(); self.ndof()];
        for (i, b) in self.bodies.iter().enumerate() {
            let pose = match b.parent {
                None => self.base,
                Some(p) => {
                    let joint_frame: Isometry3<f64> = poses[p] * b.origin;
                    let motion = match (b.kind, b.dof) {
                        (JointKind::Revolute, Some(d)) => Isometry3::rotation(b.axis * q[d]),
                        (JointKind::Prismatic, Some(d)) => Isometry3::translation(
                            b.axis.x * q[d],
                            b.axis.y * q[d],
                            b.axis.z * q[d],
                        ),
                        _ => Isometry3::identity(),
                    };
                    if let Some(d) = b.dof {
                        let a = joint_frame.rotation * b.axis;
                        let o = joint_frame.translation.vector;
                        subspace[d] = match b.kind {
                            JointKind::Revolute => join(a, o.cross(&a)),
                            _ => join(Vector3::zeros(), a),
                        };
                    }
                    joint_frame * motion
                }
            };
            debug_assert!(i == poses.len());
            poses.push(pose);
        }
        Kinematics { poses, subspace }
    }

    /// Jacobian of a point fixed to `link` (given in world coordinates) as a 6 × ndof matrix:
    /// rows 0–2 map joint velocities to the point's linear velocity (m/s), rows 3–5 to the
    /// link's angular velocity (rad/s), world frame (MuJoCo `mj_jac` jacp over jacr).
    pub fn jacobian(&self, kin: &Kinematics, link: usize, point: &Point3<f64>) -> DMatrix<f64> {
        let mut j = DMatrix::zeros(6, self.ndof());
        let mut l = Some(link);
        while let Some(i) = l {
            if let Some(d) = self.bodies[i].dof {
                let (w, v_o) = split(&kin.subspace[d]);
                // Velocity of the point = v_O + ω × p.
                let lin = v_o + w.cross(&point.coords);
                j.fixed_view_mut::<3, 1>(0, d).copy_from(&lin);
                j.fixed_view_mut::<3, 1>(3, d).copy_from(&w);
            }
            l = self.bodies[i].parent;
        }
        j
    }

    fn spatial_inertia(&self, kin: &Kinematics, i: usize) -> Matrix6<f64> {
        let b = &self.bodies[i];
        if b.mass == 0.0 {
            return Matrix6::zeros();
        }
        let pose = &kin.poses[i];
        let r = pose.rotation.to_rotation_matrix();
        let c = pose * Point3::from(b.com);
        let ic = r.matrix() * b.inertia * r.matrix().transpose();
        let cx = skew(&c.coords);
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(ic - b.mass * cx * cx));
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(b.mass * cx));
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-b.mass * cx));
        m.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * b.mass));
        m
    }

    /// Joint-space mass matrix at the configuration of `kin`, including armature on the
    /// diagonal (kg m², MuJoCo `mj_fullM`). Composite-rigid-body algorithm.
    pub fn mass_matrix(&self, kin: &Kinematics) -> DMatrix<f64> {
        let n = self.bodies.len();
        let mut composite: Vec<Matrix6<f64>> =
            (0..n).map(|i| self.spatial_inertia(kin, i)).collect();
        for i in (1..n).rev() {
            if let Some(p) = self.bodies[i].parent {
                let ci = composite[i];
                composite[p] += ci;
            }
        }
        let nd = self.ndof();
        let mut m = DMatrix::zeros(nd, nd);
        for i in 0..n {
            let Some(dj) = self.bodies[i].dof else {
                continue;
            };
            let f = composite[i] * kin.subspace[dj];
            let mut l = Some(i);
            while let Some(k) = l {
                if let Some(dk) = self.bodies[k].dof {
                    let v = kin.subspace[dk].dot(&f);
                    m[(dk, dj)] = v;
                    m[(dj, dk)] = v;
                }
                l = self.bodies[k].parent;
            }
        }
        for d in 0..nd {
            m[(d, d)] += self.armature[d];
        }
        m
    }

    /// Inverse dynamics (recursive Newton–Euler): the generalised forces that produce joint
    /// accelerations `qdd` at velocities `qd` under gravity `gravity` (m/s², world), without
    /// armature or passive forces.
    pub fn inverse_dynamics(
        &self,
        kin: &Kinematics,
        qd: &[f64],
        qdd: &[f64],
        gravity: &Vector3<f64>,
    ) -> DVector<f64> {
        let n = self.bodies.len();
        let mut vel = vec![Vector6::zeros(); n];
        let mut acc = vec![Vector6::zeros(); n];
        let mut force = vec![Vector6::zeros(); n];
        for i in 0..n {
            let b = &self.bodies[i];
            let (vp, ap) = match b.parent {
                None => (Vector6::zeros(), join(Vector3::zeros(), -gravity)),
                Some(p) => (vel[p], acc[p]),
            };
            let (v, a) = match b.dof {
                Some(d) => {
                    let sqd = kin.subspace[d] * qd[d];
                    let v = vp + sqd;
                    (v, ap + kin.subspace[d] * qdd[d] + cross_motion(&v, &sqd))
                }
                None => (vp, ap),
            };
            vel[i] = v;
            acc[i] = a;
            let inertia = self.spatial_inertia(kin, i);
            force[i] = inertia * a + cross_force(&v, &(inertia * v));
        }
        let mut tau = DVector::zeros(self.ndof());
        for i in (0..n).rev() {
            if let Some(d) = self.bodies[i].dof {
                tau[d] = kin.subspace[d].dot(&force[i]);
            }
            if let Some(p) = self.bodies[i].parent {
                let fi = force[i];
                force[p] += fi;
            }
        }
        tau
    }

    /// Gravity plus Coriolis and centrifugal generalised forces at velocities `qd`
    /// (N m or N; MuJoCo `qfrc_bias`).
    pub fn bias(&self, kin: &Kinematics, qd: &[f64], gravity: &Vector3<f64>) -> DVector<f64> {
        self.inverse_dynamics(kin, qd, &vec![0.0; self.ndof()], gravity)
    }

    /// World position of the centre of mass of every link with mass, paired with its mass.
    pub fn link_coms(&self, kin: &Kinematics) -> Vec<(f64, Point3<f64>)> {
        self.bodies
            .iter()
            .enumerate()
            .filter(|(_, b)| b.mass > 0.0)
            .map(|(i, b)| (b.mass, kin.poses[i] * Point3::from(b.com)))
            .collect()
    }
}

#[cfg(test)]
mod tests;
