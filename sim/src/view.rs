//! What the camera sees: the scene as render primitives, and the study's agentview camera.
use crate::condition::Condition;
use crate::render::{Camera, Primitive, Shape};
use crate::robot::description::GeomShape;
use crate::robot::{Kinematics, RobotModel};
use crate::scene;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// Colour of the box (robosuite's red WoodRed, approximately).
pub const CUBE_RGB: [u8; 3] = [190, 38, 30];
const TABLE_RGB: [u8; 3] = [205, 198, 186];
const LEG_RGB: [u8; 3] = [120, 120, 125];
const FLOOR_RGB: [u8; 3] = [92, 96, 104];
const MOUNT_RGB: [u8; 3] = [45, 45, 50];

/// The study's camera: agentview re-posed to eye (0.48, −0.48, 1.24), look-at (0, 0, 0.90),
/// fovy 45°, 64 × 64, upright (the study's vertical flip of MuJoCo's image already applied).
pub fn study_camera() -> Camera {
    Camera::agentview_64()
}

fn rgb(rgba: &[f64; 4]) -> [u8; 3] {
    [0, 1, 2].map(|k| (rgba[k].clamp(0.0, 1.0) * 255.0).round() as u8)
}

/// The render shape and its offset in the geometry frame (a mesh draws as its bounding box;
/// the URDF loader admits meshes as collision geometry only).
fn shape(s: &GeomShape) -> (Shape, Isometry3<f64>) {
    let here = Isometry3::identity();
    (
        match *s {
            GeomShape::Box { half } => Shape::Box { half },
            GeomShape::Cylinder {
                radius,
                half_length,
            } => Shape::Cylinder {
                radius,
                half_length,
            },
            GeomShape::Capsule {
                radius,
                half_length,
            } => Shape::Capsule {
                radius,
                half_length,
            },
            GeomShape::Sphere { radius } => Shape::Sphere { radius },
            GeomShape::ConvexMesh { .. } => {
                let (centre, half) = s.bounding_box();
                return (Shape::Box { half }, at(centre.x, centre.y, centre.z));
            }
        },
        here,
    )
}

fn at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity())
}

/// The static part of the scene: floor, table with legs, the robot's mount.
pub fn static_primitives() -> Vec<Primitive> {
    let mut out = vec![
        Primitive::new(
            Shape::Plane {
                half_x: 3.0,
                half_y: 3.0,
            },
            at(0.0, 0.0, 0.0),
            FLOOR_RGB,
        ),
        Primitive::new(
            Shape::Box {
                half: Vector3::from(scene::TABLE_HALF),
            },
            Isometry3::from_parts(
                Translation3::from(scene::table_center()),
                UnitQuaternion::identity(),
            ),
            TABLE_RGB,
        ),
    ];
    for (x, y) in [(0.35, 0.35), (0.35, -0.35), (-0.35, 0.35), (-0.35, -0.35)] {
        out.push(Primitive::new(
            Shape::Cylinder {
                radius: 0.025,
                half_length: 0.375,
            },
            at(x, y, 0.375),
            LEG_RGB,
        ));
    }
    out.push(Primitive::new(
        Shape::Cylinder {
            radius: 0.18,
            half_length: 0.31,
        },
        at(-0.58, 0.0, 0.632),
        MOUNT_RGB,
    ));
    out.push(Primitive::new(
        Shape::Box {
            half: Vector3::new(0.385, 0.35, 0.155),
        },
        at(-0.6825, 0.0, 0.164),
        MOUNT_RGB,
    ));
    out
}

/// Appends the robot's visual geometry at kinematics `kin`.
pub fn push_robot(model: &RobotModel, kin: &Kinematics, out: &mut Vec<Primitive>) {
    for (i, link) in model.description().links.iter().enumerate() {
        for v in &link.visuals {
            let (shape, offset) = shape(&v.shape);
            out.push(Primitive::new(
                shape,
                kin.pose(i) * v.origin * offset,
                rgb(&v.rgba),
            ));
        }
    }
}

/// The box of `condition` at `pose`.
pub fn cube_primitive(condition: &Condition, pose: Isometry3<f64>) -> Primitive {
    Primitive::new(
        Shape::Box {
            half: Vector3::from(condition.half_size),
        },
        pose,
        CUBE_RGB,
    )
}
