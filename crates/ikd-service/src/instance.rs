//! One served robot instance: a robot (possibly shared with other instances), its own solver
//! workspace, the pure request → response function the server loop calls, and its discovery
//! entry.

use crate::check::{check, Refusal};
use crate::fixed_text::{write_text, FixedText};
use crate::stats::Stats;
use ikd_codec::{fill_response, task_code};
use ikd_profile::Robot;
use ikd_solver::StepInput;
use ikd_wire::{InstanceInfo, StepRequest, StepResponse, PROTOCOL_VERSION};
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
    /// Answers without solving ([`Instance::echoing`]).
    echo: bool,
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
            echo: false,
        }
    }

    /// This instance as an echo server, the benchmarks' baseline: every request is answered
    /// with status ok, its `seq` and zero results, without being checked or solved, through
    /// the same boards, wake-ups and serving loop as a real step. What a run against it
    /// misses, or how slow its tails are, is the machine's and the transport's, not ikd's.
    pub fn echoing(mut self) -> Self {
        self.echo = true;
        self
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// This instance's discovery entry. It is built here rather than in `ikd-codec` because
    /// it describes a served instance (its name, the profile's name and rate), which only a
    /// server has; clients read it with `ikd-wire`'s accessors alone.
    pub fn info(&self) -> InstanceInfo {
        let solver = self.robot.solver();
        let mut info = InstanceInfo::zeroed();
        write_text(&mut info.name, &self.name);
        write_text(&mut info.profile, self.robot.name());
        info.n_joints = solver.joints() as u32;
        info.n_rows = solver.rows() as u32;
        info.rate_hz = self.robot.rate_hz();
        for (code, c) in info.task.iter_mut().zip(solver.task().components()) {
            *code = task_code(c);
        }
        for (j, limit) in solver.limits().joints().iter().enumerate() {
            let (lower, upper) = limit.position.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
            info.lower[j] = lower;
            info.upper[j] = upper;
            info.velocity[j] = limit.velocity.unwrap_or(f64::INFINITY);
        }
        for (field, variable) in info.joint_names.iter_mut().zip(solver.chain().variables()) {
            write_text(field, &variable.name);
        }
        info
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
        if self.echo {
            let solver = self.robot.solver();
            resp.n_joints = solver.joints() as u32;
            resp.n_rows = solver.rows() as u32;
        } else if let Err(refusal) = self.solve(req, resp) {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn info_describes_the_robot() {
        let info = Instance::new("left", Arc::new(crate::tr400())).info();
        assert_eq!(info.name_str(), "left");
        assert_eq!(info.profile_str(), "tr400");
        assert_eq!((info.n_joints, info.n_rows), (5, 5));
        assert_eq!(
            ikd_wire::codes::task::label(info.task[3]),
            Some("ang y tool")
        );
        assert_eq!(info.task[5], 0);
    }

    #[test]
    fn an_echoing_instance_answers_ok_without_solving() {
        let mut instance = Instance::new("left", Arc::new(crate::tr400())).echoing();
        let mut req = StepRequest::zeroed();
        // Not even a valid request: an echo does not look.
        req.seq = 42;
        req.q[0] = f64::NAN;
        let mut resp = StepResponse::zeroed();
        instance.handle(&req, &mut resp);
        assert_eq!((resp.status, resp.seq), (ikd_wire::codes::status::OK, 42));
        assert_eq!(resp.dq, [0.0; ikd_wire::MAX_JOINTS]);
        assert_eq!(instance.stats().ok(), 1);
    }
}
