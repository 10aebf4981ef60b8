//! Builds the MuJoCo C shim, only with `--features mujoco`.
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
}
