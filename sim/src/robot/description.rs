//! An engine-independent description of an articulated robot: links, joints, inertials,
//! geometry (primitives and convex meshes) and the dynamics fields MuJoCo has and URDF lacks.
//!
//! Built from a URDF by [`crate::urdf`]; consumed by the robot model (kinematics and
//! dynamics), the rapier and MuJoCo backends and the renderer, so all of them see one robot.
use nalgebra::{Isometry3, Matrix3, Unit, Vector3};

/// A shape in its own frame: a primitive or a convex mesh. Cylinders and capsules run along local z.
#[derive(Clone, Debug, PartialEq)]
pub enum GeomShape {
    /// Box with half extents (m).
    Box {
        /// Half extents along x, y, z (m).
        half: Vector3<f64>,
    },
    /// Cylinder along local z.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half length (m).
        half_length: f64,
    },
    /// Capsule along local z: a cylinder of `half_length` capped by hemispheres.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Half length of the cylindrical part (m).
        half_length: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A convex polyhedron: the convex hull of a mesh file's vertices (collision only).
    ConvexMesh {
        /// The hull's vertices in the geometry frame (m).
        vertices: Vec<Vector3<f64>>,
        /// The mesh file as the URDF names it.
        file: String,
    },
}

impl GeomShape {
    /// The axis-aligned bounding box in the shape's frame as `(centre, half extents)` (m).
    pub fn bounding_box(&self) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            GeomShape::Box { half } => (Vector3::zeros(), *half),
            GeomShape::Cylinder {
                radius,
                half_length,
            } => (
                Vector3::zeros(),
                Vector3::new(*radius, *radius, *half_length),
            ),
            GeomShape::Capsule {
                radius,
                half_length,
            } => (
                Vector3::zeros(),
                Vector3::new(*radius, *radius, half_length + radius),
            ),
            GeomShape::Sphere { radius } => (Vector3::zeros(), Vector3::repeat(*radius)),
            GeomShape::ConvexMesh { vertices, .. } => {
                let lo = vertices
                    .iter()
                    .fold(Vector3::repeat(f64::INFINITY), |a, v| a.inf(v));
                let hi = vertices
                    .iter()
                    .fold(Vector3::repeat(f64::NEG_INFINITY), |a, v| a.sup(v));
                ((lo + hi) / 2.0, (hi - lo) / 2.0)
            }
        }
    }
}

/// One visual or collision geometry attached to a link.
#[derive(Clone, Debug)]
pub struct Geom {
    /// Optional name from the URDF.
    pub name: Option<String>,
    /// Pose of the geometry in the link frame.
    pub origin: Isometry3<f64>,
    /// The shape.
    pub shape: GeomShape,
    /// Colour, RGBA in [0, 1] (visuals; collisions carry the link's first visual colour).
    pub rgba: [f64; 4],
}

/// Mass properties of a link.
#[derive(Clone, Debug)]
pub struct Inertial {
    /// Mass (kg).
    pub mass: f64,
    /// Pose of the inertial frame in the link frame (origin = centre of mass).
    pub origin: Isometry3<f64>,
    /// Rotational inertia about the centre of mass in the inertial frame (kg m²).
    pub inertia: Matrix3<f64>,
}

impl Inertial {
    /// Centre of mass in the link frame (m).
    pub fn com(&self) -> Vector3<f64> {
        self.origin.translation.vector
    }

    /// Rotational inertia about the centre of mass, expressed in the link frame (kg m²).
    pub fn inertia_in_link(&self) -> Matrix3<f64> {
        let r = self.origin.rotation.to_rotation_matrix();
        r.matrix() * self.inertia * r.matrix().transpose()
    }
}

/// Contact material of a link's collision geometry, in MuJoCo's terms.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactMaterial {
    /// Sliding, torsional and rolling friction coefficients.
    pub friction: [f64; 3],
    /// MuJoCo solref: (time constant (s), damping ratio).
    pub solref: [f64; 2],
    /// MuJoCo contact dimensionality (3: sliding friction, 4: + torsion, 6: + rolling).
    pub condim: u32,
}

impl Default for ContactMaterial {
    /// MuJoCo's defaults: friction (1, 0.005, 0.0001), solref (0.02, 1), condim 3.
    fn default() -> Self {
        ContactMaterial {
            friction: [1.0, 0.005, 0.0001],
            solref: [0.02, 1.0],
            condim: 3,
        }
    }
}

/// A link of the tree.
#[derive(Clone, Debug)]
pub struct Link {
    /// Unique name.
    pub name: String,
    /// Index of the joint whose child this link is; `None` for the root.
    pub parent_joint: Option<usize>,
    /// Mass properties (`None`: massless).
    pub inertial: Option<Inertial>,
    /// Visual geometry (drawn by the renderer).
    pub visuals: Vec<Geom>,
    /// Collision geometry.
    pub collisions: Vec<Geom>,
    /// Contact material of the collision geometry.
    pub material: ContactMaterial,
}

/// Joint type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Welded.
    Fixed,
    /// Rotation about `axis` (rad).
    Revolute,
    /// Translation along `axis` (m).
    Prismatic,
}

/// A joint between a parent and a child link.
#[derive(Clone, Debug)]
pub struct Joint {
    /// Unique name.
    pub name: String,
    /// Joint type.
    pub kind: JointKind,
    /// Parent link index.
    pub parent: usize,
    /// Child link index.
    pub child: usize,
    /// Pose of the joint (= child link) frame in the parent frame at q = 0.
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Lower and upper position limits (rad or m).
    pub limits: [f64; 2],
    /// Actuator effort limit (N m or N).
    pub effort: f64,
    /// Viscous damping (N m s/rad or N s/m), MuJoCo `damping`.
    pub damping: f64,
    /// Dry friction (N m or N), MuJoCo `frictionloss`.
    pub friction: f64,
    /// Reflected rotor inertia added to the mass-matrix diagonal (kg m² or kg), MuJoCo `armature`.
    pub armature: f64,
}

/// A MuJoCo-style position actuator on a prismatic or revolute joint:
/// force = clip(kp (ctrl − q), −cap, cap), ctrl clipped to `ctrl_range`.
#[derive(Clone, Debug, PartialEq)]
pub struct PositionActuator {
    /// Name of the driven joint.
    pub joint: String,
    /// Position gain (N/m or N m/rad).
    pub kp: f64,
    /// Control range (m or rad).
    pub ctrl_range: [f64; 2],
}

/// A whole robot.
#[derive(Clone, Debug)]
pub struct RobotDescription {
    /// Robot name.
    pub name: String,
    /// Links, parents before children; `links[0]` is the root.
    pub links: Vec<Link>,
    /// Joints; `joints[i].child` has `parent_joint == Some(i)`.
    pub joints: Vec<Joint>,
    /// Position actuators from the extension block.
    pub actuators: Vec<PositionActuator>,
}

impl RobotDescription {
    /// Index of the link with this name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Index of the joint with this name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Total mass of all links (kg).
    pub fn total_mass(&self) -> f64 {
        self.links
            .iter()
            .filter_map(|l| l.inertial.as_ref())
            .map(|i| i.mass)
            .sum()
    }
}
