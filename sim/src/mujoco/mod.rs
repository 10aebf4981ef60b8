//! MuJoCo 3.3.7 reference physics (feature `mujoco`): a safe wrapper over a small C shim.
//!
//! Get the library once with `bash scripts/get_mujoco.sh` (it lands in `<workspace>/.mujoco`,
//! where the build looks by default), then build with `--features mujoco`. See
//! `sim/build.rs` for how binaries find the library at run time without `LD_LIBRARY_PATH`.
//!
//! Units are SI throughout; quaternions are `[w, x, y, z]` as in MuJoCo; 3 × 3 matrices are
//! row-major `[f64; 9]`.

mod backend;
mod ffi;
mod sim;

pub use backend::MujocoBackend;

pub use sim::{
    DataArray, MjContact, MjError, MjSim, MjWarning, ModelArray, ModelIntArray, ObjKind, PairForce,
    MUJOCO_VERSION,
};
