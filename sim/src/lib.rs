//! The vtlift simulator: a Franka Panda lifting a box on a table.
//!
//! Layers, bottom up:
//! - [`urdf`] loads `assets/panda.urdf` into a [`robot::description::RobotDescription`];
//! - [`robot`] is the engine-independent robot model (kinematics, mass matrix, bias forces);
//! - [`backend`] is the [`backend::Backend`] trait and its engines ([`backend::rapier`], and
//!   MuJoCo behind the `mujoco` feature);
//!
//! Features: `rapier` (default) builds the rapier3d engine, `mujoco` the MuJoCo one. Without
//! `rapier` the crate still holds everything engine-independent (conditions, protocol,
//! controllers, recordings, provenance, the robot model, the renderer) and a rapier
//! [`backend::Engine`] is refused with [`SimError::BackendUnavailable`].
//! - [`scene`] and [`condition`] describe the environment of one episode.
#![warn(missing_docs)]

pub mod assets;
pub mod backend;
pub mod condition;
pub mod control;
pub mod env;
pub mod episode;
pub mod error;
pub mod experiments;
pub mod mesh;
pub mod mjcf;
#[cfg(feature = "mujoco")]
pub mod mujoco;
pub mod policy;
pub mod protocol;
pub mod provenance;
pub mod record;
pub mod render;
pub mod robot;
pub mod scene;
pub mod sim;
pub mod tactile;
pub mod urdf;
pub mod view;

pub use error::{Result, SimError};
pub use sim::{Sim, Snapshot, Substep};
