//! Message types of the recording channels and their JSON schemas (with units).
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

/// `foxglove.Time`: seconds and nanoseconds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Time {
    pub sec: u64,
    pub nsec: u32,
}

impl Time {
    pub fn from_ns(ns: u64) -> Self {
        Time {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// `foxglove.RawImage`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct RawImage {
    pub timestamp: Time,
    pub frame_id: String,
    pub width: u32,
    pub height: u32,
    pub encoding: String,
    pub step: u32,
    pub data: String,
}

/// A 3-vector.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Vec3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Vec3 {
    pub fn new(v: &[f64]) -> Self {
        Vec3 {
            x: v[0],
            y: v[1],
            z: v[2],
        }
    }
    pub fn to_array(self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
}

/// A quaternion, xyzw.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Quat {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Quat {
    pub fn new(v: &[f64]) -> Self {
        Quat {
            x: v[0],
            y: v[1],
            z: v[2],
            w: v[3],
        }
    }
    pub fn to_array(self) -> [f64; 4] {
        [self.x, self.y, self.z, self.w]
    }
}

/// The 6-D tactile reading.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Tactile {
    pub f1_normal: f64,
    pub f1_t1: f64,
    pub f1_t2: f64,
    pub f2_normal: f64,
    pub f2_t1: f64,
    pub f2_t2: f64,
}

impl Tactile {
    pub fn new(v: &[f64; 6]) -> Self {
        Tactile {
            f1_normal: v[0],
            f1_t1: v[1],
            f1_t2: v[2],
            f2_normal: v[3],
            f2_t1: v[4],
            f2_t2: v[5],
        }
    }
    pub fn to_array(self) -> [f64; 6] {
        [
            self.f1_normal,
            self.f1_t1,
            self.f1_t2,
            self.f2_normal,
            self.f2_t1,
            self.f2_t2,
        ]
    }
}

/// `/proprio`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Proprio {
    pub eef_position: Vec3,
    pub hand_orientation: Quat,
    pub finger1_q: f64,
    pub finger2_q: f64,
}

/// `/cube`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Cube {
    pub height: f64,
    pub position: Vec3,
    pub orientation: Quat,
    pub angular_velocity: Vec3,
    pub linear_velocity: Vec3,
    pub support: bool,
    pub support_force: f64,
    pub finger1_contact: bool,
    pub finger2_contact: bool,
    pub finger1_vertical_force: f64,
    pub finger2_vertical_force: f64,
    pub slip: bool,
    pub success: bool,
    pub grasp: bool,
}

/// `/phase`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Phase {
    pub i: usize,
    pub phase: u8,
    pub finger1_substep_normal_peak: f64,
    pub finger2_substep_normal_peak: f64,
    pub reward: f64,
    pub time: f64,
}

/// `/action`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Action {
    pub t: usize,
    pub dx: f64,
    pub dy: f64,
    pub dz: f64,
    pub dax: f64,
    pub day: f64,
    pub daz: f64,
    pub gripper: f64,
}

impl Action {
    pub fn new(t: usize, a: &[f64; 7]) -> Self {
        Action {
            t,
            dx: a[0],
            dy: a[1],
            dz: a[2],
            dax: a[3],
            day: a[4],
            daz: a[5],
            gripper: a[6],
        }
    }
    pub fn to_array(self) -> [f64; 7] {
        [
            self.dx,
            self.dy,
            self.dz,
            self.dax,
            self.day,
            self.daz,
            self.gripper,
        ]
    }
}

/// `/substep/forces`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Substep {
    pub t: usize,
    pub j: usize,
    pub tactile: Tactile,
    pub support_n: f64,
    pub actuator1_n: f64,
    pub actuator2_n: f64,
}

fn num(description: &str) -> Value {
    json!({ "type": "number", "description": description })
}

fn int(description: &str) -> Value {
    json!({ "type": "integer", "minimum": 0, "description": description })
}

fn flag(description: &str) -> Value {
    json!({ "type": "boolean", "description": description })
}

fn object(title: &str, description: &str, properties: Vec<(&str, Value)>) -> Value {
    let required: Vec<&str> = properties.iter().map(|(k, _)| *k).collect();
    let props: serde_json::Map<String, Value> = properties
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
    json!({ "title": title, "description": description, "type": "object", "properties": props, "required": required })
}

fn vec3(title: &str, description: &str, unit: &str) -> Value {
    let p = |axis: &str| num(&format!("{axis} component ({unit}, world frame)"));
    object(
        title,
        description,
        vec![("x", p("x")), ("y", p("y")), ("z", p("z"))],
    )
}

fn quat(description: &str) -> Value {
    let p = |c: &str| num(&format!("{c} component (unitless)"));
    object(
        "Quaternion",
        description,
        vec![("x", p("x")), ("y", p("y")), ("z", p("z")), ("w", p("w"))],
    )
}

fn tactile(title: &str, description: &str) -> Value {
    object(
        title,
        description,
        vec![
            ("f1_normal", num("Finger 1 normal force on the box, sum over its contacts (N, >= 0)")),
            ("f1_t1", num("Finger 1 friction force on the box along t1, world up made perpendicular to the closing axis (N; upward friction is positive)")),
            ("f1_t2", num("Finger 1 friction force on the box along t2 = n x t1 (N)")),
            ("f2_normal", num("Finger 2 normal force on the box (N, >= 0)")),
            ("f2_t1", num("Finger 2 friction force on the box along t1 (N; upward is positive)")),
            ("f2_t2", num("Finger 2 friction force on the box along t2 (N)")),
        ],
    )
}

/// `(schema name, JSON schema)` of a topic.
pub(crate) fn schema_for(topic: &str) -> (&'static str, Value) {
    use super::*;
    match topic {
        TOPIC_RGB => ("foxglove.RawImage", raw_image()),
        TOPIC_TACTILE => ("vtlift.Tactile", tactile("vtlift.Tactile", "Tactile reading of observation i, logged at i * 50 ms")),
        TOPIC_PROPRIO => (
            "vtlift.Proprio",
            object(
                "vtlift.Proprio",
                "Proprioception of observation i, logged at i * 50 ms",
                vec![
                    ("eef_position", vec3("Vector3", "Grip-site position", "m")),
                    ("hand_orientation", quat("Hand orientation, world frame (robosuite robot0_eef_quat, xyzw)")),
                    ("finger1_q", num("Finger 1 joint position (m)")),
                    ("finger2_q", num("Finger 2 joint position (m)")),
                ],
            ),
        ),
        TOPIC_CUBE => (
            "vtlift.Cube",
            object(
                "vtlift.Cube",
                "Privileged box state of observation i, logged at i * 50 ms",
                vec![
                    ("height", num("Box centre height above its initial centre (m)")),
                    ("position", vec3("Vector3", "Box centre position", "m")),
                    ("orientation", quat("Box orientation, world frame (xyzw)")),
                    ("angular_velocity", vec3("Vector3", "Box angular velocity", "rad/s")),
                    ("linear_velocity", vec3("Vector3", "Box linear velocity", "m/s")),
                    ("support", flag("The table supports the box (support force > 0.02 N)")),
                    ("support_force", num("Upward force of the table on the box (N)")),
                    ("finger1_contact", flag("Finger 1 touches the box")),
                    ("finger2_contact", flag("Finger 2 touches the box")),
                    ("finger1_vertical_force", num("World-z force on the box from finger 1 (N)")),
                    ("finger2_vertical_force", num("World-z force on the box from finger 2 (N)")),
                    ("slip", flag("Finger contact while the box moves down relative to the grip site faster than 0.015 m/s")),
                    ("success", flag("robosuite Lift success: box centre more than 0.04 m above the table top")),
                    ("grasp", flag("Both fingers touch the box (robosuite grasp check)")),
                ],
            ),
        ),
        TOPIC_PHASE => (
            "vtlift.Phase",
            object(
                "vtlift.Phase",
                "Protocol bookkeeping of observation i, logged at i * 50 ms",
                vec![
                    ("i", int("Observation index, 0..=150 (count)")),
                    ("phase", int("Phase of action i: 0 approach, 1 grasp, 2 probe, 3 lift, 4 hold, 5 lowering (index)")),
                    ("finger1_substep_normal_peak", num("Finger 1 maximum normal force over the substeps of action i - 1 (N; 0 at i = 0)")),
                    ("finger2_substep_normal_peak", num("Finger 2 maximum normal force over the substeps of action i - 1 (N; 0 at i = 0)")),
                    ("reward", num("robosuite shaped Lift reward of action i - 1 (unitless; 0 at i = 0)")),
                    ("time", num("Episode time i * 0.05 (s)")),
                ],
            ),
        ),
        TOPIC_ACTION => (
            "vtlift.Action",
            object(
                "vtlift.Action",
                "Executed action t in [-1, 1] (unitless), logged at t * 50 ms when it is applied",
                vec![
                    ("t", int("Action index, 0..150 (count)")),
                    ("dx", num("OSC position delta x (unitless in [-1, 1]; 1 = 0.05 m)")),
                    ("dy", num("OSC position delta y (unitless in [-1, 1]; 1 = 0.05 m)")),
                    ("dz", num("OSC position delta z (unitless in [-1, 1]; 1 = 0.05 m)")),
                    ("dax", num("OSC axis-angle delta x (unitless in [-1, 1]; 1 = 0.5 rad)")),
                    ("day", num("OSC axis-angle delta y (unitless in [-1, 1]; 1 = 0.5 rad)")),
                    ("daz", num("OSC axis-angle delta z (unitless in [-1, 1]; 1 = 0.5 rad)")),
                    ("gripper", num("Gripper rate (unitless in [-1, 1]; > 0 closes, each finger target moves 0.004 m per unit per action)")),
                ],
            ),
        ),
        _ => (
            "vtlift.SubstepForces",
            object(
                "vtlift.SubstepForces",
                "Forces after physics substep j (2 ms) of action t, logged at t * 50 ms + (j + 1) * 2 ms",
                vec![
                    ("t", int("Action index, 0..150 (count)")),
                    ("j", int("Substep index within the action, 0..25 (count)")),
                    ("tactile", tactile("vtlift.Tactile", "Tactile reading after the substep")),
                    ("support_n", num("Upward force of the table on the box (N)")),
                    ("actuator1_n", num("Finger 1 actuator force applied during the substep (N)")),
                    ("actuator2_n", num("Finger 2 actuator force applied during the substep (N)")),
                ],
            ),
        ),
    }
}

/// Foxglove's published `foxglove.RawImage` JSON schema, with this recording's specifics.
fn raw_image() -> Value {
    let time = json!({
        "type": "object",
        "title": "time",
        "description": "Timestamp of image: the observation's log time (s and ns from episode start)",
        "properties": {
            "sec": { "type": "integer", "minimum": 0, "description": "Whole seconds (s)" },
            "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999, "description": "Nanoseconds past sec (ns)" }
        }
    });
    object(
        "foxglove.RawImage",
        "A raw image: the 64 x 64 camera of observation i, logged at i * 50 ms",
        vec![
            ("timestamp", time),
            (
                "frame_id",
                json!({ "type": "string", "description": "Frame of reference for the image (`camera`)" }),
            ),
            ("width", int("Image width (px)")),
            ("height", int("Image height (px)")),
            (
                "encoding",
                json!({ "type": "string", "description": "Encoding of the raw image data (`rgb8`)" }),
            ),
            (
                "step",
                int("Byte length of a single row (bytes; 3 * width)"),
            ),
            (
                "data",
                json!({ "type": "string", "contentEncoding": "base64", "description": "Raw image data, row 0 on top (bytes, base64)" }),
            ),
        ],
    )
}
