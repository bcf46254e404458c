//! Kinematic model of a serial chain taken out of a URDF.
//!
//! The crate is pure (no IPC, no global state) and follows Pinocchio's split: a [`Chain`] is
//! built once from a URDF and never changes; a [`ChainData`] holds every scratch value one
//! evaluation needs and is reused, so forward kinematics and Jacobians allocate nothing after
//! set-up. A [`Task`] selects which twist components (and in which frame) a solver controls.

mod chain;
pub mod check;
mod error;
mod kinematics;
mod pose_error;
mod task;
mod trig;
mod urdf_chain;
mod urdf_xml;

pub use chain::{Chain, ChainJoint, JointKind, Variable};
pub use error::ModelError;
pub use kinematics::{ChainData, Pose};
pub use pose_error::ROTATION_TOLERANCE;
pub use task::{Axis, Component, Frame, Motion, Task, MAX_TASK_ROWS};
pub use urdf_chain::{load_chain, load_chain_from_str, ChainSpec, Urdf};
pub use urdf_xml::MAX_URDF_BYTES;
