//! What the unit tests of several modules build: solvers for the robots under `robots/` and the
//! TR400 profile's task and settings, written out here because the profiles' crate depends on
//! this one.

use crate::{
    JointLimits, LambdaRule, Mode, Redundancy, SigmaHat, Solver, StepSettings, WeightRule,
    MAX_TASK_ROWS,
};
use ikd_model::{Component, Task};

/// A solver for the chain of `robots/<robot>/<robot>.urdf` (root to last link) and `task`.
pub(crate) fn test_solver(robot: &str, task: Task) -> Solver {
    let path = format!(
        "{}/../../robots/{robot}/{robot}.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    let chain = ikd_model::load_chain(std::path::Path::new(&path), &Default::default()).unwrap();
    let limits = JointLimits::from_chain(&chain);
    Solver::new(chain, task, limits).unwrap()
}

/// The TR400 profile's five-component task.
pub(crate) fn tr400_task() -> Task {
    let components = [
        "lin x base",
        "lin y base",
        "lin z base",
        "ang y tool",
        "ang z tool",
    ];
    Task::new(components.map(|c| Component::parse(c).unwrap()).into()).unwrap()
}

/// The TR400 profile's settings: WDLS, σ̂ = |cos q₅|, region damping and weighting on its
/// `ang y tool` row.
pub(crate) fn tr400_settings() -> StepSettings {
    let mut variable = [false; MAX_TASK_ROWS];
    variable[3] = true;
    StepSettings {
        mode: Mode::Wdls,
        lambda: LambdaRule::Region { lambda_max: 0.15 },
        weights: WeightRule::Region {
            w_min: 0.01,
            variable,
        },
        epsilon: 0.2,
        sigma_hat: SigmaHat::AbsCosJoint(4),
        rank_tolerance: StepSettings::DEFAULT_RANK_TOLERANCE,
        redundancy: Redundancy::NONE,
    }
}
