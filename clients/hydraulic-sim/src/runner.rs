//! The control loop: at every control period read the simulated joints, ask the step source
//! for δq for the commanded δx = ẋ δt, add δq to the servo references, let the drives run
//! until the next period, and log what happened.

use crate::probe::{Probe, ToolPose};
use crate::scenario::{Case, Scenario};
use crate::servo::Servos;
use crate::source::{StepCall, StepOutcome, StepSource};
use crate::SimError;
use ikd_model::{Axis, Frame, Motion, Task};
use ikd_solver::StepReport;
use nalgebra::Vector3;

/// How a period's step came back.
#[derive(Debug, Clone, PartialEq)]
pub enum StepStatus {
    Solved,
    /// The solver refused the step (message); the references were held.
    Refused(String),
    /// The solver answered with a non-finite δq; the references were held.
    NonFinite,
}

/// The state at the start of one control period and the step computed for it.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    pub t: f64,
    /// Measured joint positions.
    pub q: Vec<f64>,
    /// Servo references before this period's δq.
    pub q_ref: Vec<f64>,
    /// Drive speeds (the actual flow).
    pub q_dot: Vec<f64>,
    /// The step's joint rate δq/δt as the source returned it (after its speed scaling).
    pub step_rate: Vec<f64>,
    /// The joint rate the IK demanded before any speed scaling: δq / (velocity_scale · δt).
    pub demand: Vec<f64>,
    pub pose: ToolPose,
    /// Where the tool point should be: its start plus the commanded base-frame translation
    /// (an axis the task does not command keeps its start value).
    pub position_reference: [f64; 3],
    /// Accumulated task error per component, ∫ (ẋ − J q̇) dt: metres for translations and
    /// radians for rotations. For a base-frame translation it is the position error.
    pub task_error: Vec<f64>,
    pub sigma_hat: f64,
    pub lambda: f64,
    pub weights: Vec<f64>,
    /// ũₘ, the task direction the step gives up first (output singular vector of the
    /// smallest singular value of W J).
    pub degenerate_direction: Vec<f64>,
    pub in_region: bool,
    pub velocity_scale: f64,
    /// Whether the solver clipped δq to keep q + δq in range.
    pub clipped: bool,
    /// det J for a square task (its sign change marks a crossed singularity).
    pub determinant: Option<f64>,
    pub status: StepStatus,
    /// End-stop contacts so far.
    pub limit_hits: usize,
}

/// Everything one case produced.
#[derive(Debug, Clone)]
pub struct CaseLog {
    pub case: Case,
    pub samples: Vec<Sample>,
}

/// The integrals behind the log's errors: the task error ∫ (ẋ − J q̇) dt per component and
/// the reference position of the tool point (its start plus the commanded base-frame
/// translation).
struct Tracking {
    error: Vec<f64>,
    reference: Vector3<f64>,
    /// The task row of each base-frame translation (x, y, z), if the task has it.
    translation_rows: [Option<usize>; 3],
    achieved: Vec<f64>,
}

impl Tracking {
    fn new(task: &Task, start: Vector3<f64>) -> Self {
        let components = task.components();
        let translation_rows = [Axis::X, Axis::Y, Axis::Z].map(|axis| {
            components.iter().position(|c| {
                c.motion == Motion::Linear && c.frame == Frame::Base && c.axis == axis
            })
        });
        Self {
            error: vec![0.0; task.rows()],
            reference: start,
            translation_rows,
            achieved: vec![0.0; task.rows()],
        }
    }

    /// One period: the arm went from `before` to `after` while `dx` was commanded. The task
    /// motion is J at the midpoint times the joint motion, second-order accurate.
    fn advance(&mut self, probe: &mut Probe, before: &[f64], after: &[f64], dx: &[f64]) {
        let moved: Vec<f64> = after.iter().zip(before).map(|(a, b)| a - b).collect();
        let midpoint: Vec<f64> = after
            .iter()
            .zip(before)
            .map(|(a, b)| 0.5 * (a + b))
            .collect();
        probe.task_motion(&midpoint, &moved, &mut self.achieved);
        for ((e, d), a) in self.error.iter_mut().zip(dx).zip(&self.achieved) {
            *e += d - a;
        }
        for (axis, row) in self.translation_rows.iter().enumerate() {
            if let Some(row) = row {
                self.reference[axis] += dx[*row];
            }
        }
    }
}

/// A usable report, or why there is none.
fn split(outcome: StepOutcome) -> (Option<StepReport>, StepStatus) {
    match outcome {
        StepOutcome::Solved(r) if r.dq().iter().all(|d| d.is_finite()) => {
            (Some(r), StepStatus::Solved)
        }
        StepOutcome::Solved(_) => (None, StepStatus::NonFinite),
        StepOutcome::Refused(message) => (None, StepStatus::Refused(message)),
    }
}

/// Flies one case from its maneuver's start. `progress` is told the fraction done now and
/// then. Only a failing source is an error: a breakdown of the arm is logged and flown on,
/// with the references held whenever no usable δq came back.
pub fn fly_case(
    scenario: &Scenario,
    case: &Case,
    source: &mut dyn StepSource,
    progress: &mut dyn FnMut(f64),
) -> Result<CaseLog, SimError> {
    let robot = &scenario.robot;
    let (n, m) = (robot.chain().dof(), robot.solver().task().rows());
    let dt = scenario.dt;
    let maneuver = &case.maneuver;
    let steps = ((maneuver.duration / dt).round() as usize).max(1);
    let stops = robot
        .solver()
        .limits()
        .joints()
        .iter()
        .map(|l| l.position)
        .collect();
    let mut servos = Servos::new(scenario.servo.clone(), stops, &maneuver.start_q);
    let mut probe = Probe::new(robot.chain(), robot.solver().task());
    let start = probe.pose(&maneuver.start_q).position;
    let mut tracking = Tracking::new(robot.solver().task(), start);

    let mut q_ref = maneuver.start_q.clone();
    let (mut xdot, mut dx) = (vec![0.0; m], vec![0.0; m]);
    let mut samples = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * dt;
        let q = servos.q().to_vec();
        maneuver.command.xdot_at(t, &mut xdot);
        dx.iter_mut().zip(&xdot).for_each(|(d, v)| *d = v * dt);
        let call = StepCall {
            q: &q,
            dx: &dx,
            dt,
            overrides: &case.overrides,
        };
        let outcome = source.step(&call).map_err(|e| SimError::Source {
            case: case.name.clone(),
            time: t,
            message: e.0,
        })?;
        let (report, status) = split(outcome);
        let dq = report.map_or(vec![0.0; n], |r| r.dq().to_vec());
        let scale = report.map_or(f64::NAN, |r| r.velocity_scale);
        samples.push(Sample {
            t,
            q: q.clone(),
            q_ref: q_ref.clone(),
            q_dot: servos.speed().to_vec(),
            step_rate: dq.iter().map(|d| d / dt).collect(),
            demand: dq.iter().map(|d| d / (scale * dt)).collect(),
            pose: probe.pose(&q),
            position_reference: tracking.reference.into(),
            task_error: tracking.error.clone(),
            sigma_hat: report.map_or(f64::NAN, |r| r.sigma_hat),
            lambda: report.map_or(f64::NAN, |r| r.lambda),
            weights: report.map_or(vec![f64::NAN; m], |r| r.weights().to_vec()),
            degenerate_direction: report
                .map_or(vec![f64::NAN; m], |r| r.degenerate_direction().to_vec()),
            in_region: report.is_some_and(|r| r.in_singular_region),
            velocity_scale: scale,
            clipped: report.is_some_and(|r| r.clipped),
            determinant: probe.determinant(&q),
            status,
            limit_hits: servos.limit_hits(),
        });

        q_ref.iter_mut().zip(&dq).for_each(|(r, d)| *r += d);
        servos.clamp_reference(&mut q_ref);
        servos.advance(&q_ref, dt);
        tracking.advance(&mut probe, &q, servos.q(), &dx);
        if k % (steps / 100).max(1) == 0 {
            progress(k as f64 / steps as f64);
        }
    }
    progress(1.0);
    Ok(CaseLog {
        case: case.clone(),
        samples,
    })
}
