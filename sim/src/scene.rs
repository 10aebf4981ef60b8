//! The lift scene: robosuite 1.5.1's Panda Lift with the study's edits, as constants.
//!
//! World frame: z up, origin at the floor under the table centre; metres, kilograms, seconds.
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// Physics timestep of one substep (s).
pub const TIMESTEP_S: f64 = 0.002;
/// Substeps per control action.
pub const SUBSTEPS: usize = 25;
/// Control period (s): 20 Hz.
pub const CONTROL_DT_S: f64 = TIMESTEP_S * SUBSTEPS as f64;
/// Gravity (m/s², world).
pub const GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// Height of the table top (m).
pub const TABLE_TOP_Z: f64 = 0.8;
/// Table collision box half extents (m); the box is centred at (0, 0, 0.775).
pub const TABLE_HALF: [f64; 3] = [0.4, 0.4, 0.025];
/// The table's MuJoCo friction triple; conditions never change it.
pub const TABLE_FRICTION: [f64; 3] = [1.0, 0.005, 0.0001];
/// MuJoCo friction triple of the cube before a condition sets its sliding coefficient.
pub const CUBE_FRICTION: [f64; 3] = [1.0, 0.005, 0.0001];

/// The arm joints in dof order.
pub const ARM_JOINTS: [&str; 7] = [
    "panda_joint1",
    "panda_joint2",
    "panda_joint3",
    "panda_joint4",
    "panda_joint5",
    "panda_joint6",
    "panda_joint7",
];
/// The finger slide joints (left = finger 1, right = finger 2).
pub const FINGER_JOINTS: [&str; 2] = ["finger_joint1", "finger_joint2"];
/// The grip site link (robosuite `gripper0_right_grip_site`).
pub const GRIP_SITE_LINK: &str = "grip_site";
/// The hand body whose quaternion robosuite reports as `robot0_eef_quat`.
pub const HAND_LINK: &str = "panda_hand";
/// The gripper body (holds the hand collision box).
pub const GRIPPER_LINK: &str = "panda_gripper";
/// The finger bodies (left = finger 1), which carry robosuite's finger collision hull.
pub const FINGER_BODY_LINKS: [&str; 2] = ["panda_leftfinger", "panda_rightfinger"];
/// The pad links, whose geometry centres define the closing axis of the tactile basis.
pub const PAD_LINKS: [&str; 2] = ["panda_leftfinger_tip", "panda_rightfinger_tip"];

/// World pose of the robot base (robosuite `robot0_base`, on the Rethink mount).
pub fn robot_base() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(-0.56, 0.0, 0.912),
        UnitQuaternion::identity(),
    )
}

/// robosuite's Panda `init_qpos` (rad) for the seven arm joints; the study uses no init noise.
pub const RESET_ARM_QPOS: [f64; 7] = [
    0.0,
    std::f64::consts::PI / 16.0,
    0.0,
    -std::f64::consts::FRAC_PI_2 - std::f64::consts::FRAC_PI_3,
    0.0,
    std::f64::consts::PI - 0.2,
    std::f64::consts::FRAC_PI_4,
];
/// robosuite's gripper `init_qpos` (m).
pub const RESET_FINGER_QPOS: [f64; 2] = [0.020833, -0.020833];

/// The full reset configuration in dof order (7 arm joints, 2 fingers).
pub fn reset_qpos() -> [f64; 9] {
    let mut q = [0.0; 9];
    q[..7].copy_from_slice(&RESET_ARM_QPOS);
    q[7..].copy_from_slice(&RESET_FINGER_QPOS);
    q
}

/// Centre of the table collision box (m).
pub fn table_center() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, TABLE_TOP_Z - TABLE_HALF[2])
}

/// Solid-box principal inertia (kg m²) for half sizes `h` and mass `m`: m/3 (hy²+hz², …).
pub fn box_inertia(mass: f64, h: [f64; 3]) -> [f64; 3] {
    [
        mass / 3.0 * (h[1] * h[1] + h[2] * h[2]),
        mass / 3.0 * (h[0] * h[0] + h[2] * h[2]),
        mass / 3.0 * (h[0] * h[0] + h[1] * h[1]),
    ]
}
