//! Files shipped in `assets/`, embedded so the binary runs from any directory.
//!
//! A user can still load their own files (`vtlift sim --urdf FILE`, `--conditions FILE.csv`);
//! these are the built-in defaults.

/// The Panda + robosuite gripper URDF (`assets/panda.urdf`).
pub const PANDA_URDF: &str = include_str!("../../assets/panda.urdf");

/// The study's 120 test conditions (`assets/protocol/test_envs.csv`).
pub const TEST_ENVS_CSV: &str = include_str!("../../assets/protocol/test_envs.csv");

/// The study's 336 collection conditions (`assets/protocol/train_envs.csv`).
pub const TRAIN_ENVS_CSV: &str = include_str!("../../assets/protocol/train_envs.csv");

/// The study's 12 branch-diagnostic conditions (`assets/protocol/branch_envs.csv`).
pub const BRANCH_ENVS_CSV: &str = include_str!("../../assets/protocol/branch_envs.csv");

/// The scripted policy's per-step noise for every study seed (`assets/protocol/script_noise.csv`).
pub const SCRIPT_NOISE_CSV: &str = include_str!("../../assets/protocol/script_noise.csv");

/// The convex hull of robosuite's finger collision mesh (`assets/meshes/finger_hull.obj`).
pub const FINGER_HULL_OBJ: &str = include_str!("../../assets/meshes/finger_hull.obj");

/// The convex hull of robosuite's hand collision mesh (`assets/meshes/hand_hull.obj`).
pub const HAND_HULL_OBJ: &str = include_str!("../../assets/meshes/hand_hull.obj");

/// A built-in mesh by its path under `assets/` (as the built-in URDF names it).
pub fn builtin_file(path: &str) -> Option<&'static [u8]> {
    match path {
        "meshes/finger_hull.obj" => Some(FINGER_HULL_OBJ.as_bytes()),
        "meshes/hand_hull.obj" => Some(HAND_HULL_OBJ.as_bytes()),
        _ => None,
    }
}

/// The built-in Panda description.
pub fn panda() -> crate::robot::description::RobotDescription {
    crate::urdf::load_urdf_str(PANDA_URDF, "assets/panda.urdf")
        .expect("the built-in assets/panda.urdf is valid (checked by tests)")
}
