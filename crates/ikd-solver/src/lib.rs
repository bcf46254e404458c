//! Weighted damped least-squares steps with user-defined accuracy (see docs/method.md).
//!
//! A [`Solver`] (immutable: chain, task, joint limits) is built once per robot; a
//! [`Workspace`] holds every matrix and the SVD state for one caller and is reused each
//! step, so [`Solver::step`] allocates nothing after set-up. A step is public stages run in
//! order (evaluate, decompose, policy, solve, limit, report; see [`Solver::step`]), which
//! a caller may also run one by one, e.g. to time each. The SVD ([`Svd`]) is by default
//! warm-started from the previous step's singular vectors (one-sided Jacobi), with faer's SVD
//! as cold start and fallback (pose IK starts the Jacobi SVD from Q = I instead of cold);
//! [`SvdMethod::Faer`] uses faer every step. A step is the SVD form
//! `δq = Σ σ̃ᵢ/(σ̃ᵢ²+λ²) ṽᵢ ũᵢᵀ W δx`; λ and W come from [`StepSettings`], either fixed or
//! from the singular-region policy in [`region`]. Pose IK's iterations ([`pose`]) compute
//! the same δq through the normal equations ([`normal`]) where those are certified well
//! conditioned, and through the SVD elsewhere.

mod error;
mod jacobi;
mod limits;
pub mod normal;
pub mod pose;
mod redundancy;
pub mod region;
mod report;
mod settings;
mod solver;
mod svd;
#[cfg(test)]
mod test_support;

pub use error::SolveError;
pub use limits::{JointLimit, JointLimits};
pub use pose::{PoseOptions, PoseReport, PoseRequest, PoseStop, PoseWorkspace};
pub use redundancy::{Posture, Redundancy};
pub use region::Policy;
pub use report::StepReport;
pub use settings::{LambdaRule, Mode, Overrides, SigmaHat, StepSettings, WeightRule};
pub use solver::{Solver, StepInput, Workspace};
pub use svd::{Svd, SvdMethod, SvdStats};

/// Most joint variables a chain served by ikd may have (fixed-size reports and wire types).
pub const MAX_JOINTS: usize = 16;
/// Most task rows (the full twist).
pub const MAX_TASK_ROWS: usize = ikd_model::MAX_TASK_ROWS;
