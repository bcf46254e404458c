//! Where the simulator's δq come from. The runner only sees [`StepSource`]: the solver called
//! in-process ([`InProcess`], for tests and debugging) and the ikd service over shared memory
//! ([`crate::ipc`]) answer the same calls, so that a scenario flies identically on both.

use ikd_profile::Robot;
use ikd_solver::{Overrides, Solver, StepInput, StepReport, StepSettings, Workspace};

/// One step asked of the IK: δq for the task increment `dx` at the measured `q`.
#[derive(Debug, Clone, Copy)]
pub struct StepCall<'a> {
    pub q: &'a [f64],
    pub dx: &'a [f64],
    /// The control period, against which the solver limits joint speeds.
    pub dt: f64,
    pub overrides: &'a Overrides,
}

/// The answer to a [`StepCall`]. Returned by value and consumed at once, once per control
/// period: boxing the report would only add an allocation per step.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum StepOutcome {
    Solved(StepReport),
    /// The solver refused the step (its error message). For the arm this is a breakdown: a
    /// controller that gets no δq cannot go on.
    Refused(String),
}

/// The source could not answer at all (service gone, timeout, protocol error). Unlike a
/// refusal this is not a property of the motion: the run stops.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct SourceError(pub String);

/// Something that computes IK steps.
pub trait StepSource {
    fn step(&mut self, call: &StepCall<'_>) -> Result<StepOutcome, SourceError>;
}

/// The solver called directly: the same code the service runs, without the IPC.
#[derive(Debug)]
pub struct InProcess {
    solver: Solver,
    defaults: StepSettings,
    workspace: Workspace,
}

impl InProcess {
    pub fn new(robot: &Robot) -> Self {
        let solver = robot.solver().clone();
        Self {
            workspace: solver.workspace(),
            defaults: *robot.defaults(),
            solver,
        }
    }
}

impl StepSource for InProcess {
    fn step(&mut self, call: &StepCall<'_>) -> Result<StepOutcome, SourceError> {
        let input = StepInput {
            q: call.q,
            dx: call.dx,
            dt: call.dt,
        };
        // The service's order of checks: the solver's, overrides included.
        let settings = match self.solver.resolve(&input, &self.defaults, call.overrides) {
            Ok(s) => s,
            Err(e) => return Ok(StepOutcome::Refused(e.to_string())),
        };
        Ok(
            match self.solver.step(&mut self.workspace, &input, &settings) {
                Ok(report) => StepOutcome::Solved(*report),
                Err(e) => StepOutcome::Refused(e.to_string()),
            },
        )
    }
}
