//! One served robot instance: a robot (possibly shared with other instances), its own solver
//! workspace, and the pure request → response function the server loop calls.

use crate::check::{check, Refusal};
use crate::convert::fill_response;
use crate::fixed_text::FixedText;
use crate::stats::Stats;
use ikd_profile::Robot;
use ikd_solver::StepInput;
use ikd_wire::{StepRequest, StepResponse, PROTOCOL_VERSION};
use std::fmt::Write;
use std::sync::Arc;
use std::time::Instant;

/// A named robot instance with its own workspace, so instances sharing a profile never share
/// scratch state.
#[derive(Debug)]
pub struct Instance {
    name: String,
    robot: Arc<Robot>,
    workspace: ikd_solver::Workspace,
    /// Since creation.
    stats: Stats,
    /// Since the last [`Instance::take_window`].
    window: Stats,
}

impl Instance {
    pub fn new(name: impl Into<String>, robot: Arc<Robot>) -> Self {
        let workspace = robot.solver().workspace();
        Self {
            name: name.into(),
            robot,
            workspace,
            stats: Stats::default(),
            window: Stats::default(),
        }
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// What this instance has handled since it was created.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// What this instance has handled since the last call (for periodic summaries).
    pub fn take_window(&mut self) -> Stats {
        std::mem::take(&mut self.window)
    }

    /// Computes the response to `req` into `resp`: no IPC, no allocation, no panic on any
    /// request content. An OK step is exactly `Solver::step` with the request's overrides
    /// applied to the profile defaults, so it equals an in-process step bit for bit; a
    /// refusal's detail is the error's `Display`, written into the fixed detail field.
    pub fn handle(&mut self, req: &StepRequest, resp: &mut StepResponse) {
        let start = Instant::now();
        *resp = StepResponse::zeroed();
        resp.version = PROTOCOL_VERSION;
        resp.seq = req.seq;
        resp.instance_seq = self.stats.requests();
        if let Err(refusal) = self.solve(req, resp) {
            resp.status = refusal.status();
            // Writing into a fixed buffer cannot fail; overlong text is cut.
            let _ = write!(FixedText::new(&mut resp.detail), "{refusal}");
        }
        resp.solve_ns = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.stats.record(resp.status, resp.solve_ns);
        self.window.record(resp.status, resp.solve_ns);
    }

    fn solve(&mut self, req: &StepRequest, resp: &mut StepResponse) -> Result<(), Refusal> {
        let solver = self.robot.solver();
        let checked = check(req, solver, self.robot.dt())?;
        let input = StepInput {
            q: &req.q[..solver.joints()],
            dx: &req.dx[..solver.rows()],
            dt: checked.dt,
        };
        // Every number is checked here, in the solver's order; the settings are exactly the
        // overrides applied to the profile defaults.
        let settings = solver.resolve(&input, self.robot.defaults(), &checked.overrides)?;
        let report = solver.step(&mut self.workspace, &input, &settings)?;
        fill_response(report, resp);
        Ok(())
    }
}
