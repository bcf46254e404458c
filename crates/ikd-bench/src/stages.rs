//! The ikd step timed stage by stage: the solver's own stages, called in the order
//! `Solver::step` calls them, with a clock read between groups of them: (1) evaluate (forward
//! kinematics, geometric Jacobian, task rows); (2) decompose (the SVD of W₀J, plus the SVD of
//! W(σ̂)J inside the region when the weights vary); (3) policy (σ̂, λ, W), solve (δq), limit
//! (speed and range) and report (J δq, task error, degenerate direction). The whole step is
//! timed separately through `Solver::step`; the suite checks that both give the same δq.

use ikd_solver::{Solver, StepInput, StepSettings, SvdMethod, Workspace};
use std::time::Instant;

/// Nanoseconds of each stage of one step.
#[derive(Debug, Clone, Copy, Default)]
pub struct StageTimes {
    pub jacobian_ns: u64,
    pub svd_ns: u64,
    pub policy_ns: u64,
}

/// The staged step of one solver, with a workspace of its own (so that its warm starts follow
/// the same history as those of a workspace stepped by `Solver::step`).
pub struct StagedStep<'a> {
    solver: &'a Solver,
    settings: StepSettings,
    ws: Workspace,
}

fn nanos(from: Instant, to: Instant) -> u64 {
    u64::try_from(to.duration_since(from).as_nanos()).unwrap_or(u64::MAX)
}

impl<'a> StagedStep<'a> {
    pub fn new(solver: &'a Solver, settings: StepSettings, method: SvdMethod) -> Self {
        let mut ws = solver.workspace();
        ws.set_svd_method(method);
        Self {
            solver,
            settings,
            ws,
        }
    }

    /// δq of the last [`StagedStep::run`].
    pub fn dq(&self) -> &[f64] {
        self.ws.report().dq()
    }

    /// One step at `q` for `dx` over `dt`, timing each stage (each boundary is one clock
    /// read; the input check before the first is not timed). Fails as `Solver::step` would.
    pub fn run(&mut self, q: &[f64], dx: &[f64], dt: f64) -> anyhow::Result<StageTimes> {
        let (solver, settings, ws) = (self.solver, &self.settings, &mut self.ws);
        let input = StepInput { q, dx, dt };
        solver.check(&input, settings)?;
        let t0 = Instant::now();
        solver.evaluate(ws, &input);
        let t1 = Instant::now();
        solver.decompose(ws, settings)?;
        let t2 = Instant::now();
        let policy = solver.policy(ws, &input, settings);
        // The clock is read around the second decomposition only when there is one.
        let reweigh_start = policy.reweighted.then(Instant::now);
        solver.decompose_reweighted(ws, &policy)?;
        let reweigh_ns = reweigh_start.map_or(0, |t| nanos(t, Instant::now()));
        solver.solve(ws, &input, &policy, settings);
        solver.limit(ws, &input);
        std::hint::black_box(solver.report(ws, &input, &policy));
        let t3 = Instant::now();
        Ok(StageTimes {
            jacobian_ns: nanos(t0, t1),
            svd_ns: nanos(t1, t2) + reweigh_ns,
            policy_ns: nanos(t2, t3).saturating_sub(reweigh_ns),
        })
    }
}
