//! Robot profiles: `robots/<name>/profile.toml` next to the robot's URDF names the chain, the
//! task, the default step settings and limit overrides. This crate turns a profile (or a bare
//! URDF) into a ready [`Robot`]: an [`ikd_solver::Solver`] plus its default settings. The CLI,
//! the service, the tests and the benches all load robots through it.

mod error;
mod file;
mod robot;

pub use error::ProfileError;
pub use file::{LimitOverride, ProfileFile, SolverSection};
pub use robot::{by_joint_name, discover, Robot, RobotSource, PROFILE_FILE};
