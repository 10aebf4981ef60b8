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

/// Side of the square teaching view (pixels).
pub const TEACHING_SIZE: usize = 144;
/// Normal-force arrow length per newton in the teaching view (m/N): the 8 N budget is 4 cm.
pub const ARROW_M_PER_N: f64 = 0.005;
/// Friction-force arrow length per newton (m/N): four times the normal scale, since the
/// friction that carries a 0.06–0.5 kg box is 0.3–2.5 N per finger.
pub const FRICTION_ARROW_M_PER_N: f64 = 0.02;

/// The teaching close-up for one episode: 0.32 m from a point 7 cm above the box's start,
/// looking across the fingers' closing axis `n` (world) from 10° above, on the side of the
/// study's camera; 144 × 144 pixels, fovy 36° (about 0.2 m tall at the box). Fixed for the
/// episode so the lift shows.
pub fn teaching_camera(box_start: &Vector3<f64>, n: &Vector3<f64>) -> Camera {
    let target = box_start + Vector3::new(0.0, 0.0, 0.07);
    let mut side = Vector3::new(-n.y, n.x, 0.0);
    if side.norm() < 1e-6 {
        side = Vector3::x();
    }
    let mut side = side.normalize();
    let study = Vector3::new(0.48, -0.48, 0.0);
    if side.dot(&study) < 0.0 {
        side = -side;
    }
    let (c, s) = (10f64.to_radians().cos(), 10f64.to_radians().sin());
    let eye = target + 0.32 * (side * c + Vector3::z() * s);
    Camera::look_at(
        eye.into(),
        target.into(),
        36.0,
        TEACHING_SIZE,
        TEACHING_SIZE,
    )
}

/// Finger colours of the teaching view's arrows, as the explorer's charts draw them:
/// normal force, then friction force on the box.
pub const ARROW_RGB: [[[u8; 3]; 2]; 2] = [
    [[214, 39, 40], [255, 127, 14]],
    [[31, 119, 180], [23, 190, 207]],
];

/// Draws each finger's force on the box over `img` (rendered by `renderer`): the normal force
/// along the closing axis, ending at the pad centre `pads[k]`, and from there the friction
/// force (t1, t2 components of `tactile`) at [`ARROW_M_PER_N`] and
/// [`FRICTION_ARROW_M_PER_N`].
pub fn draw_force_arrows(
    img: &mut crate::render::Image,
    renderer: &crate::render::Renderer,
    pads: &[Vector3<f64>; 2],
    tactile: &[f64; 6],
) {
    use crate::render::overlay::arrow;
    let [n, t1, t2] = crate::tactile::basis(&pads[0], &pads[1]);
    let px = |p: Vector3<f64>| renderer.project(p.into()).map(|(x, y, _)| (x, y));
    for k in 0..2 {
        let f = &tactile[3 * k..3 * k + 3];
        let inward = if k == 0 { n } else { -n };
        let normal = inward * f[0];
        let shear = t1 * f[1] + t2 * f[2];
        // The push ends at the pad (as a force is drawn at its point of application); the
        // friction starts there.
        let push = normal * ARROW_M_PER_N;
        for (from, to, rgb) in [
            (pads[k] - push, pads[k], ARROW_RGB[k][0]),
            (
                pads[k],
                pads[k] + shear * FRICTION_ARROW_M_PER_N,
                ARROW_RGB[k][1],
            ),
        ] {
            if let (Some(a), Some(b)) = (px(from), px(to)) {
                arrow(img, a, b, rgb, 2.0, 6.0);
            }
        }
    }
}
