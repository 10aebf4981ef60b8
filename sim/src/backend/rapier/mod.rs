//! The rapier3d backend (default, pure Rust).
//!
//! The robot is one multibody (reduced coordinates): each rapier body is a movable-joint link
//! together with every descendant welded to it by fixed joints (the hand, gripper and grip site
//! ride on link 7; each pad rides on its finger), so the tree has 10 bodies and 9 dofs. Joint
//! damping, armature and dry friction are rapier's own per-dof terms (MuJoCo `damping`,
//! `armature`, `frictionloss`).
//!
//! rapier has no generalised-force input. A torque τ on revolute dof k is applied as the body
//! torque pair +τ·a on the child body and −τ·a on the parent (a = world joint axis); a force
//! on a prismatic dof as an opposite force pair at one world point. The pair projects through
//! the multibody Jacobians onto that dof alone. The finger position actuators are evaluated
//! explicitly every substep, force = clip(kp (target − q), ±cap), as MuJoCo evaluates a
//! position actuator without velocity gain.
//!
//! The finger pads are compliant: each pad rides on its finger through a sprung prismatic dof
//! along the closing axis (hidden from [`super::Backend::qpos`], see [`RapierParams::pad_stiffness`]).
//! Collision shapes are the robot description's: box pads, and robosuite's finger and hand
//! meshes as convex polyhedra (`ConvexPolyhedron` from the hull's points); each finger hull
//! rides on its finger or its pad ([`HullMount`]). rapier has no torsional friction (MuJoCo's
//! condim 4 on the finger hull): the hull–box contacts are Coulomb only.
//!
//! Contacts: Coulomb friction (the default "simplified" model never reports tangential
//! impulses), impulses read from the solver manifolds after every 0.002 s step and divided by
//! the step (rapier ≥ 0.35.2 reports step totals). Contact softness is one global spring for
//! dynamic pairs and one for pairs with a fixed body; see [`RapierParams`].
//!
//! The settings ([`RapierParams`], [`HullMount`]) are plain data and always built, so a
//! command line can name them; the engine (`RapierBackend`) is behind the `rapier` feature
//! (on by default), so a crate that only reads recordings builds without rapier3d.
use crate::error::{Result, SimError};

#[cfg(feature = "rapier")]
mod engine;
#[cfg(feature = "rapier")]
pub use engine::RapierBackend;

/// Which body carries a finger's collision hull in rapier.
///
/// In MuJoCo the hull is a soft contact on the finger (solref 0.02 s), 0.4 mm behind the pad
/// face, so under a 20 N squeeze both sink in and the hull takes ~12 % (none at the study's
/// 5–8 N, where the pads sink less than 0.4 mm). rapier has one global contact softness, so
/// a rigid hull on the finger takes what the sprung pad passes on beyond 0.4 mm of travel
/// (~60 % at 20 N, none below ~7 N); riding on the pad it keeps its place 0.4 mm behind the
/// pad face and is met only when the box tilts or slides onto it. The calibration on the
/// collection conditions chose `Finger` (96.9 % against 96.4 % outcome agreement,
/// `sim/CALIBRATION.md`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HullMount {
    /// On the finger body, as in robosuite.
    Finger,
    /// On the sprung pad body.
    Pad,
}

/// How each sprung pad is joined to its finger (issue 21: the multibody's size is rapier's
/// main cost).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PadJoint {
    /// A prismatic link of the robot's multibody with an implicit spring (an 11-dof tree).
    #[default]
    Multibody,
    /// A free body held by an impulse joint (prismatic, force-based position motor as the
    /// spring): the multibody keeps the 9 arm and finger dofs, and pad–box contacts become
    /// rigid-body constraints.
    Impulse,
}

impl PadJoint {
    fn is_multibody(&self) -> bool {
        *self == PadJoint::Multibody
    }
}

/// Solver settings of the rapier backend; the defaults are what the study presets use.
///
/// As a file (`--rapier-params FILE`, JSON): any subset of the fields, the rest default;
/// unknown fields are an error.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RapierParams {
    /// Internal solver substeps per 0.002 s step (rapier `num_solver_iterations`; default 1:
    /// with the compliant pads 1 and 2 agree equally well with MuJoCo, and each substep
    /// re-assembles the 11-dof multibody mass matrix, the dominant cost).
    pub solver_iterations: usize,
    /// Contact spring between two moving bodies (pads and box), natural frequency (Hz;
    /// default 120, stiff: the compliance of a grasp lives in the pads, see `pad_stiffness`).
    pub contact_hz: f64,
    /// Damping ratio of that spring (default 10, rapier's overdamped default).
    pub contact_damping_ratio: f64,
    /// Contact spring against a fixed body (the table), natural frequency (Hz; default 240).
    pub static_contact_hz: f64,
    /// Damping ratio against a fixed body (default 10).
    pub static_contact_damping_ratio: f64,
    /// Velocity scale v₀ of the regularised dry joint friction (m/s or rad/s; default 0.005).
    pub friction_loss_velocity: f64,
    /// Projected Gauss–Seidel sweeps per internal substep (rapier
    /// `num_internal_pgs_iterations`; default 1).
    pub pgs_iterations: usize,
    /// Solve friction in the biased (position-correcting) pass too (rapier
    /// `friction_in_bias_pass`; default false).
    pub friction_in_bias_pass: bool,
    /// Stiffness of the compliant finger pads along the closing axis (N/m; default 17,500,
    /// robosuite's 1.14 mm pad penetration at 20 N; 0 welds the pads to the fingers).
    ///
    /// Why pads: MuJoCo's soft pad contact (mixed solref 0.015 s, 0.75) decelerates a closing
    /// finger over several milliseconds, while rapier's rigid contact stops it within one
    /// substep, turning every finger impact into an 8–10 N substep spike MuJoCo never shows.
    /// Softening rapier's one global contact spring instead lets the box sink millimetres
    /// into the fingers and tilt. A sprung pad (an implicit spring-damper dof between finger
    /// and pad, a rigid pad–box contact) reproduces both: 93% outcome agreement and a 0.17 N
    /// median peak difference with MuJoCo on 120 script and FFB episodes (`sim/CALIBRATION.md`).
    pub pad_stiffness: f64,
    /// Damping of the compliant pads (N s/m; default 300).
    pub pad_damping: f64,
    /// Distance below which rapier builds (speculative) contact constraints (m; default 0.002;
    /// rapier's 0.02 adds a constraint for every finger-hull point near the box).
    pub prediction_distance: f64,
    /// Which body carries each finger's collision hull (default `finger`, as robosuite).
    pub hull_mount: HullMount,
    /// Fastest speed at which the solver pushes a penetration out (m/s; rapier
    /// `normalized_max_corrective_velocity`, rapier's own 3; default 0.005 from behaviour
    /// version 4, calibrated in `sim/CALIBRATION.md`).
    ///
    /// Why it matters: when a tilting box swings its edge into a finger hull, the contact
    /// starts millimetres deep and rapier's stiff contact pushes it out within a substep, a
    /// 30–70 N one-substep spike on the finger. MuJoCo's soft contact (solref 0.02 s on the
    /// hull) pushes it out over tens of milliseconds at a few newtons. A low cap limits only
    /// deep penetrations; the shallow ones of an ordinary hold correct below it.
    pub max_corrective_velocity: f64,
    /// How the pads are joined (default `multibody`; an experiment of issue 21). Left out of
    /// the serialised settings at its default, so the physics hash of every result made
    /// before the field existed stands.
    #[serde(skip_serializing_if = "PadJoint::is_multibody")]
    pub pad_joint: PadJoint,
}

impl RapierParams {
    /// Parses a settings file (JSON; any subset of the fields) and checks every value, so a
    /// bad file fails before anything runs. `origin` names it in errors.
    pub fn from_json(text: &str, origin: &str) -> Result<Self> {
        let p: RapierParams = serde_json::from_str(text).map_err(|e| SimError::Data {
            origin: origin.into(),
            message: format!("not a rapier settings file: {e}"),
        })?;
        p.check()?;
        Ok(p)
    }

    /// Reads and checks a settings file.
    pub fn from_file(path: &std::path::Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_json(&text, &path.display().to_string())
    }

    /// Every value in its valid range.
    pub fn check(&self) -> Result<()> {
        let bad = |name: &str, value: f64, why: &str| {
            Err(SimError::InvalidParameter {
                name: format!("rapier {name}"),
                value,
                why: why.into(),
            })
        };
        for (name, v) in [
            ("solver_iterations", self.solver_iterations),
            ("pgs_iterations", self.pgs_iterations),
        ] {
            if !(1..=64).contains(&v) {
                return bad(name, v as f64, "must be 1 to 64");
            }
        }
        for (name, v) in [
            ("contact_hz", self.contact_hz),
            ("contact_damping_ratio", self.contact_damping_ratio),
            ("static_contact_hz", self.static_contact_hz),
            (
                "static_contact_damping_ratio",
                self.static_contact_damping_ratio,
            ),
            ("friction_loss_velocity", self.friction_loss_velocity),
            ("max_corrective_velocity", self.max_corrective_velocity),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, v, "must be positive and finite");
            }
        }
        for (name, v) in [
            ("pad_stiffness", self.pad_stiffness),
            ("pad_damping", self.pad_damping),
            ("prediction_distance", self.prediction_distance),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v, "must be finite and not negative");
            }
        }
        Ok(())
    }
}

impl Default for RapierParams {
    fn default() -> Self {
        RapierParams {
            solver_iterations: 1,
            contact_hz: 120.0,
            contact_damping_ratio: 10.0,
            static_contact_hz: 240.0,
            static_contact_damping_ratio: 10.0,
            friction_loss_velocity: 0.005,
            pgs_iterations: 1,
            friction_in_bias_pass: false,
            pad_stiffness: 17_500.0,
            pad_damping: 300.0,
            prediction_distance: 0.002,
            hull_mount: HullMount::Finger,
            max_corrective_velocity: 0.005,
            pad_joint: PadJoint::Multibody,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_files_default_the_rest_and_name_bad_values() {
        let p = RapierParams::from_json(r#"{"pad_damping": 150, "hull_mount": "finger"}"#, "f")
            .unwrap();
        assert_eq!(p.pad_damping, 150.0);
        assert_eq!(p.hull_mount, HullMount::Finger);
        assert_eq!(p.contact_hz, RapierParams::default().contact_hz);
        let e = RapierParams::from_json(r#"{"pad_dampng": 1}"#, "f.json").unwrap_err();
        assert!(
            e.to_string().contains("f.json") && e.to_string().contains("pad_dampng"),
            "{e}"
        );
        let e = RapierParams::from_json(r#"{"contact_hz": -3}"#, "f").unwrap_err();
        assert!(e.to_string().contains("rapier contact_hz"), "{e}");
        let e = RapierParams::from_json(r#"{"hull_mount": "hand"}"#, "f").unwrap_err();
        assert!(e.to_string().contains("hand"), "{e}");
        // Round trip: a written file reads back equal.
        let d = RapierParams::default();
        let back = RapierParams::from_json(&serde_json::to_string(&d).unwrap(), "d").unwrap();
        assert_eq!(back, d);
        // `pad_joint` at its default is not written: the serialised settings, hashed into
        // every result's physics fingerprint, are those of the results made before it.
        assert!(!serde_json::to_string(&d).unwrap().contains("pad_joint"));
        let i = RapierParams::from_json(r#"{"pad_joint": "impulse"}"#, "f").unwrap();
        assert_eq!(i.pad_joint, PadJoint::Impulse);
        let text = serde_json::to_string(&i).unwrap();
        assert!(text.contains(r#""pad_joint":"impulse""#), "{text}");
        assert_eq!(RapierParams::from_json(&text, "i").unwrap(), i);
        // The corrective-velocity cap is always written (its default is not rapier's own), and
        // rapier's own value reads back as itself, not as the default.
        let r = RapierParams {
            max_corrective_velocity: 3.0,
            ..RapierParams::default()
        };
        let text = serde_json::to_string(&r).unwrap();
        assert!(text.contains(r#""max_corrective_velocity":3.0"#), "{text}");
        assert_eq!(RapierParams::from_json(&text, "r").unwrap(), r);
        let c = RapierParams::from_json(r#"{"max_corrective_velocity": 0.05}"#, "f").unwrap();
        let text = serde_json::to_string(&c).unwrap();
        assert!(text.contains(r#""max_corrective_velocity":0.05"#), "{text}");
        let e = RapierParams::from_json(r#"{"max_corrective_velocity": 0}"#, "f").unwrap_err();
        assert!(e.to_string().contains("max_corrective_velocity"), "{e}");
    }
}
