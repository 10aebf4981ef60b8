//! The lift scene: robosuite 1.5.1's Panda Lift with the study's edits, as constants.
//!
//! World frame: z up, origin at the floor under the table centre; metres, kilograms, seconds.
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::condition::Condition;
use crate::error::{Result, SimError};

/// What an engine builds for one episode besides the robot and the statics of this module:
/// the box and the finger actuators' force cap. The study's protocol fills it from a
/// condition ([`Scene::of`]); a differential test of another scene builds one directly, no
/// study condition needed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scene {
    /// Box half extents (m).
    pub box_half_size: [f64; 3],
    /// Box mass (kg); its inertia is a solid box's ([`box_inertia`]).
    pub box_mass: f64,
    /// Box centre at reset (world, m), upright.
    pub box_start: [f64; 3],
    /// Sliding friction of the box and of every finger geometry (pads and hulls).
    pub friction: f64,
    /// Force cap of each finger position actuator (N).
    pub finger_force_cap: f64,
}

impl Scene {
    /// The scene of a protocol condition.
    pub fn of(c: &Condition) -> Scene {
        Scene {
            box_half_size: c.half_size,
            box_mass: c.mass,
            box_start: c.cube_init,
            friction: c.friction,
            finger_force_cap: c.actuator_cap,
        }
    }

    /// Checks that the scene is physical: a box of positive size (each half extent below
    /// 0.2 m) and mass at a finite start, positive friction and force cap.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &str, value: f64, why: &str| {
            Err(SimError::InvalidParameter {
                name: format!("scene: {name}"),
                value,
                why: why.into(),
            })
        };
        for (k, h) in self.box_half_size.iter().enumerate() {
            if !(h.is_finite() && *h > 0.0 && *h < 0.2) {
                return bad(
                    ["half_x", "half_y", "half_z"][k],
                    *h,
                    "must be in (0, 0.2) m",
                );
            }
        }
        for (name, v, unit) in [
            ("box_mass", self.box_mass, "kg"),
            ("friction", self.friction, "1"),
            ("finger_force_cap", self.finger_force_cap, "N"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, v, &format!("must be positive ({unit})"));
            }
        }
        if let Some(v) = self.box_start.iter().find(|v| !v.is_finite()) {
            return bad("box_start", *v, "must be finite");
        }
        Ok(())
    }
}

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
