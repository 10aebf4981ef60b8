//! Engine-independent low-level control: robosuite's operational-space controller and the
//! continuous gripper-rate interface.
pub mod gripper;
pub mod osc;

pub use gripper::GripperRate;
pub use osc::{Osc, OscParams};
