//! The figures of merit of one case, computed from its log and written as `summary.json`:
//! what the paper compares (y₀ deviation, ω_y loss, joint speeds, breakdown, continuity).

use crate::probe::Probe;
use crate::runner::{CaseLog, Sample, StepStatus};
use crate::scenario::{PublishedValue, Scenario};
use ikd_model::{JointKind, Task};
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

/// The paper's α (its eq. 14) measured where the arm came closest to the singularity: the
/// step with the smallest σ̂ (with the TR400's σ̂ = |cos q₅|, the step closest to q₅ = π/2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Coupling {
    /// The task component α is measured on.
    pub component: String,
    /// |ũₘ| on that component, ũₘ being the unit output singular vector of the smallest
    /// singular value of the *weighted* Jacobian W J the solver used at that step.
    pub alpha: f64,
    /// The same for J alone (W = I) at the same configuration: what the weighting turned.
    pub alpha_unweighted: f64,
    pub t: f64,
    pub sigma_hat: f64,
    /// W at that step (its diagonal).
    pub weights: Vec<f64>,
}

/// The closest a joint came to either end of its range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LimitMargin {
    pub joint: String,
    /// Distance to the nearer bound as a fraction of the range (0: on the bound).
    pub margin: f64,
    pub t: f64,
}

/// One published figure of a case beside the run's own.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    pub quantity: String,
    pub paper: PublishedValue,
    /// The run's value (`None`: nothing to measure, e.g. no breakdown).
    pub ikd: Option<f64>,
    /// The run's value as the report prints it, with its context.
    pub ikd_text: String,
    /// (ikd − paper) / paper, where both are numbers.
    pub relative_difference: Option<f64>,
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
    /// RMS over the run of |e|, e the accumulated task error vector (all components, m and
    /// rad together: the norm the step's least squares minimises with W = I).
    pub rms_task_error: f64,
    /// Largest |e| over the run.
    pub max_task_error: f64,
    /// Largest deviation of the tool's base-frame y from its reference (the start value when
    /// ẏ₀ is not commanded, as in the paper's TR400 run), in metres.
    pub max_y0_error: f64,
    /// When it occurred (s from the start).
    pub max_y0_error_time: f64,
    /// Largest deviation of the tool point from its reference position (m).
    pub max_position_error: f64,
    /// Number of end-stop contacts of the simulated joints.
    pub limit_hits: usize,
    /// Periods in which the solver scaled δq down to its speed limits, or clipped it to range.
    pub scaled_steps: usize,
    /// Periods whose δq the solver clipped to keep a joint in range: the IK's limit hits.
    pub clipped_steps: usize,
    /// The closest approach of any joint to its range's ends (`None`: no joint has a range).
    pub min_limit_margin: Option<LimitMargin>,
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
    /// α at that step, when the scenario names the component (`[paper] coupling`).
    pub coupling: Option<Coupling>,
    /// The case's published figures beside the run's (empty when the scenario gives none).
    pub paper: Vec<Comparison>,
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

/// The smallest distance of a joint to its nearer bound, in fractions of its range.
fn min_limit_margin(scenario: &Scenario, samples: &[Sample]) -> Option<LimitMargin> {
    let joints = scenario.robot.solver().limits().joints();
    let variables = scenario.robot.chain().variables();
    samples
        .iter()
        .flat_map(|s| {
            s.q.iter()
                .zip(joints)
                .enumerate()
                .filter_map(|(j, (q, l))| {
                    let (lower, upper) = l.position?;
                    Some((((q - lower).min(upper - q)) / (upper - lower), j, s.t))
                })
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(margin, j, t)| LimitMargin {
            joint: variables[j].name.clone(),
            margin,
            t,
        })
}

/// The largest |deviation| of the tool's base-frame y and when it occurred.
fn max_y0_deviation(samples: &[Sample]) -> (f64, f64) {
    samples
        .iter()
        .map(|s| ((s.pose.position.y - s.position_reference[1]).abs(), s.t))
        .filter(|(d, _)| !d.is_nan())
        .fold((0.0, 0.0), |best, x| if x.0 > best.0 { x } else { best })
}

fn coupling(scenario: &Scenario, closest: Option<&Sample>) -> Option<Coupling> {
    let (row, s) = (scenario.coupling_row?, closest?);
    let mut probe = Probe::new(scenario.robot.chain(), scenario.robot.solver().task());
    Some(Coupling {
        component: scenario.robot.solver().task().components()[row].to_string(),
        alpha: s.degenerate_direction[row].abs(),
        alpha_unweighted: probe
            .degenerate_direction(&s.q)
            .map_or(f64::NAN, |u| u[row].abs()),
        t: s.t,
        sigma_hat: s.sigma_hat,
        weights: s.weights.clone(),
    })
}

/// W in words: `W = I`, or its entries that differ from 1 (`w = 0.1000 on lin y base`).
fn weighting(task: &Task, weights: &[f64]) -> String {
    let entries: Vec<String> = task
        .components()
        .iter()
        .zip(weights)
        .filter(|(_, w)| **w != 1.0)
        .map(|(c, w)| format!("w = {w:.4} on {c}"))
        .collect();
    if entries.is_empty() {
        "W = I".into()
    } else {
        entries.join(", ")
    }
}

/// A row of the comparison: the published value against the run's.
fn compare(quantity: &str, paper: &PublishedValue, ikd: Option<f64>, text: String) -> Comparison {
    let relative_difference = paper
        .number()
        .zip(ikd)
        .filter(|(p, _)| *p != 0.0)
        .map(|(p, v)| (v - p) / p);
    Comparison {
        quantity: quantity.to_string(),
        paper: paper.clone(),
        ikd,
        ikd_text: text,
        relative_difference,
    }
}

impl Summary {
    /// The case's published figures (`paper = { .. }` in the scenario) beside the run's.
    fn comparisons(&self, scenario: &Scenario, log: &CaseLog) -> Vec<Comparison> {
        let Some(paper) = &log.case.paper else {
            return Vec::new();
        };
        let mut rows = Vec::new();
        if let (Some(p), Some(c)) = (&paper.alpha, &self.coupling) {
            rows.push(compare(
                "α",
                p,
                Some(c.alpha),
                format!(
                    "{:.4} at t = {:.2} s (σ̂ = {:.1e}, {}; J alone: {:.4})",
                    c.alpha,
                    c.t,
                    c.sigma_hat,
                    weighting(scenario.robot.solver().task(), &c.weights),
                    c.alpha_unweighted
                ),
            ));
        }
        if let Some(p) = &paper.max_y0_error {
            rows.push(compare(
                "max y₀ error (m)",
                p,
                Some(self.max_y0_error),
                format!("{:.4}", self.max_y0_error),
            ));
        }
        if let Some(p) = &paper.max_y0_error_time {
            rows.push(compare(
                "time of max y₀ error (s)",
                p,
                Some(self.max_y0_error_time),
                format!("{:.2}", self.max_y0_error_time),
            ));
        }
        if let Some(p) = &paper.breakdown {
            let (time, text) = match &self.breakdown {
                Some(b) => (
                    Some(b.time),
                    format!("t = {:.2} s (σ̂ = {:.4})", b.time, b.sigma_hat),
                ),
                None => (None, "no breakdown".to_string()),
            };
            rows.push(compare("breakdown", p, time, text));
        }
        rows
    }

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

        let (max_y0_error, max_y0_error_time) = max_y0_deviation(samples);
        let error_norms: Vec<f64> = samples
            .iter()
            .map(|s| s.task_error.iter().map(|e| e * e).sum::<f64>().sqrt())
            .collect();
        let rms_task_error = (error_norms.iter().map(|e| e * e).sum::<f64>()
            / error_norms.len().max(1) as f64)
            .sqrt();
        let mut summary = Self {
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
            rms_task_error,
            max_task_error: max_abs(error_norms.into_iter()),
            max_y0_error,
            max_y0_error_time,
            max_position_error: max_abs(samples.iter().map(|s| deviation(s).norm())),
            limit_hits: samples.last().map_or(0, |s| s.limit_hits),
            scaled_steps: samples.iter().filter(|s| s.velocity_scale < 1.0).count(),
            clipped_steps: samples.iter().filter(|s| s.clipped).count(),
            min_limit_margin: min_limit_margin(scenario, samples),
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
            coupling: coupling(scenario, closest),
            paper: Vec::new(),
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
        };
        summary.paper = summary.comparisons(scenario, log);
        summary
    }
}
