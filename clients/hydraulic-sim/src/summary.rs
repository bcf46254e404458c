//! The figures of merit of one case, computed from its log and written as `summary.json`:
//! what the paper compares (y₀ deviation, ω_y loss, joint speeds, breakdown, continuity).

use crate::runner::{CaseLog, Sample, StepStatus};
use crate::scenario::Scenario;
use ikd_model::JointKind;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// When and why the arm broke down: the first period whose step the drives could not follow.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Breakdown {
    pub time: f64,
    /// σ̂ at that time: how close to the singularity the arm was.
    pub sigma_hat: f64,
    pub reason: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub case: String,
    pub label: String,
    pub solution: String,
    pub duration: f64,
    pub steps: usize,
    /// Largest drive speed |q̇| over joints and time (rad/s): what the arm did.
    pub max_joint_speed: f64,
    pub max_joint_speeds: Vec<f64>,
    /// Largest joint speed the IK demanded before any speed scaling by the solver,
    /// |δq| / (velocity_scale · δt): what the arm was asked to do.
    pub max_demanded_speed: f64,
    /// Largest demanded speed as a fraction of the joint's drive limit (> 1: beyond the drive).
    pub max_demand_ratio: f64,
    pub drive_speed_limits: Vec<f64>,
    /// Largest |accumulated task error| per task component (m or rad).
    pub max_abs_task_error: BTreeMap<String, f64>,
    /// Largest deviation of the tool's base-frame y from its reference (the start value when
    /// ẏ₀ is not commanded, as in the paper's TR400 run), in metres.
    pub max_y0_error: f64,
    /// Largest deviation of the tool point from its reference position (m).
    pub max_position_error: f64,
    /// Number of end-stop contacts of the simulated joints.
    pub limit_hits: usize,
    /// Periods in which the solver scaled δq down to its speed limits, or clipped it to range.
    pub scaled_steps: usize,
    pub clipped_steps: usize,
    pub broke_down: bool,
    pub breakdown: Option<Breakdown>,
    /// Continuity: the largest change of the step's joint rate δq/δt between two consecutive
    /// periods (rad/s). A step of the command itself also shows here.
    pub max_step_rate_jump: f64,
    /// The same for the drive speeds.
    pub max_joint_speed_jump: f64,
    /// Range of each joint over the run, `[min, max]`.
    pub joint_range: Vec<[f64; 2]>,
    /// Smallest σ̂ of the run (`None` when no step was solved).
    pub min_sigma_hat: Option<f64>,
    /// ũₘ where σ̂ was smallest: the paper's u₅ = (0, a, 0, √(1−a²), 0) on the TR400.
    pub degenerate_direction_at_min_sigma: Vec<f64>,
    pub max_lambda: f64,
    /// Smallest entry of W over the run (`None` when no step was solved).
    pub min_weight: Option<f64>,
    /// Time spent inside the singular region (s).
    pub time_in_region: f64,
    /// Sign changes of det J (square tasks only): singular configurations crossed.
    pub singularity_crossings: Option<usize>,
}

/// A flown case: its log and what it comes to.
#[derive(Debug, Clone)]
pub struct CaseRun {
    pub log: CaseLog,
    pub summary: Summary,
}

impl CaseRun {
    pub fn new(scenario: &Scenario, log: CaseLog) -> Self {
        let summary = Summary::of(scenario, &log);
        Self { log, summary }
    }
}

/// Largest |x| of an iterator (NaN-free: refused steps carry NaN and are skipped).
fn max_abs(values: impl Iterator<Item = f64>) -> f64 {
    values
        .filter(|v| !v.is_nan())
        .fold(0.0, |a, v| a.max(v.abs()))
}

/// Largest |a − b| between consecutive rows of a per-joint series.
fn max_jump<'a>(rows: impl Iterator<Item = &'a Vec<f64>>) -> f64 {
    let rows: Vec<&Vec<f64>> = rows.collect();
    max_abs(
        rows.windows(2)
            .flat_map(|w| w[0].iter().zip(w[1]).map(|(a, b)| b - a)),
    )
}

/// The first period whose step the drives could not follow: refused, not finite, or
/// demanding a joint speed beyond its drive's flow limit.
fn first_breakdown(scenario: &Scenario, samples: &[Sample]) -> Option<Breakdown> {
    let limits = &scenario.servo.max_speed;
    samples.iter().find_map(|s| {
        let reason = match &s.status {
            StepStatus::Refused(message) => format!("step refused: {message}"),
            StepStatus::NonFinite => "non-finite δq".to_string(),
            StepStatus::Solved => {
                let (j, ratio) = s
                    .demand
                    .iter()
                    .zip(limits)
                    .map(|(d, l)| d.abs() / l)
                    .enumerate()
                    .fold(
                        (0, 0.0),
                        |best, (j, r)| if r > best.1 { (j, r) } else { best },
                    );
                if ratio <= 1.0 {
                    return None;
                }
                let joint = &scenario.robot.chain().variables()[j];
                let unit = match joint.kind {
                    JointKind::Prismatic => "m/s",
                    JointKind::Revolute | JointKind::Continuous => "rad/s",
                };
                format!(
                    "joint '{}' demanded {:.3} {unit}, {ratio:.2}× its drive's {} {unit}",
                    joint.name,
                    s.demand[j].abs(),
                    limits[j]
                )
            }
        };
        Some(Breakdown {
            time: s.t,
            sigma_hat: s.sigma_hat,
            reason,
        })
    })
}

impl Summary {
    pub fn of(scenario: &Scenario, log: &CaseLog) -> Self {
        let samples = &log.samples;
        let n = scenario.robot.chain().dof();
        let limits = &scenario.servo.max_speed;
        let task = scenario.robot.solver().task();

        let breakdown = first_breakdown(scenario, samples);
        let max_joint_speeds: Vec<f64> = (0..n)
            .map(|j| max_abs(samples.iter().map(|s| s.q_dot[j])))
            .collect();
        let max_abs_task_error = task
            .components()
            .iter()
            .enumerate()
            .map(|(r, c)| {
                (
                    c.to_string(),
                    max_abs(samples.iter().map(|s| s.task_error[r])),
                )
            })
            .collect();
        let deviation =
            |s: &Sample| s.pose.position - nalgebra::Vector3::from(s.position_reference);
        let closest = samples
            .iter()
            .filter(|s| !s.sigma_hat.is_nan())
            .min_by(|a, b| a.sigma_hat.total_cmp(&b.sigma_hat));
        let crossings = samples
            .iter()
            .filter_map(|s| s.determinant)
            .collect::<Vec<f64>>()
            .windows(2)
            .filter(|w| w[0] * w[1] < 0.0)
            .count();

        Self {
            case: log.case.name.clone(),
            label: log.case.label.clone(),
            solution: log.case.solution_text(task),
            duration: log.case.maneuver.duration,
            steps: samples.len(),
            max_joint_speed: max_joint_speeds.iter().fold(0.0, |a: f64, &b| a.max(b)),
            max_joint_speeds,
            max_demanded_speed: max_abs(samples.iter().flat_map(|s| s.demand.iter().copied())),
            max_demand_ratio: max_abs(
                samples
                    .iter()
                    .flat_map(|s| s.demand.iter().zip(limits).map(|(d, l)| d / l)),
            ),
            drive_speed_limits: limits.clone(),
            max_abs_task_error,
            max_y0_error: max_abs(samples.iter().map(|s| deviation(s).y)),
            max_position_error: max_abs(samples.iter().map(|s| deviation(s).norm())),
            limit_hits: samples.last().map_or(0, |s| s.limit_hits),
            scaled_steps: samples.iter().filter(|s| s.velocity_scale < 1.0).count(),
            clipped_steps: samples.iter().filter(|s| s.clipped).count(),
            broke_down: breakdown.is_some(),
            breakdown,
            max_step_rate_jump: max_jump(samples.iter().map(|s| &s.step_rate)),
            max_joint_speed_jump: max_jump(samples.iter().map(|s| &s.q_dot)),
            joint_range: (0..n)
                .map(|j| {
                    samples
                        .iter()
                        .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], s| {
                            [lo.min(s.q[j]), hi.max(s.q[j])]
                        })
                })
                .collect(),
            min_sigma_hat: closest.map(|s| s.sigma_hat),
            degenerate_direction_at_min_sigma: closest
                .map_or_else(Vec::new, |s| s.degenerate_direction.clone()),
            max_lambda: max_abs(samples.iter().map(|s| s.lambda)),
            min_weight: samples
                .iter()
                .flat_map(|s| s.weights.iter().copied())
                .filter(|v| !v.is_nan())
                .reduce(f64::min),
            time_in_region: samples.iter().filter(|s| s.in_region).count() as f64
                / scenario.robot.rate_hz(),
            singularity_crossings: samples
                .first()
                .and_then(|s| s.determinant)
                .map(|_| crossings),
        }
    }
}
