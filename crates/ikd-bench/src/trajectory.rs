//! The configurations a benchmark steps through. A controller sends consecutive control steps
//! of a smooth joint path, each q close to the previous one, and that is what the solver's
//! warm-started SVD and the caches see in service; random configurations would measure a
//! workload nobody runs. Two scenarios per robot: a smooth path through the workspace, and a
//! path that sweeps back and forth through the robot's singularity (where σ̂ < ε and the
//! region policy, a second decomposition for region weights, and the fallbacks of a warm start
//! happen).

use crate::robots::{centre, joint_ranges};
use anyhow::Context;
use ikd_profile::Robot;
use ikd_solver::StepInput;
use serde::Serialize;
use std::f64::consts::TAU;

/// One control step: the configuration and the task increment asked of it.
#[derive(Debug, Clone)]
pub struct Step {
    pub q: Vec<f64>,
    /// `J(q) · (q_next − q)`: the increment that moves the tip along the path.
    pub dx: Vec<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Scenario {
    /// Smooth motion of every joint around the middle of its range.
    Path,
    /// The joint that governs the nearest singularity sweeps through it; the others move gently.
    Singular,
}

impl Scenario {
    pub const ALL: [Scenario; 2] = [Scenario::Path, Scenario::Singular];

    pub fn as_str(self) -> &'static str {
        match self {
            Scenario::Path => "path",
            Scenario::Singular => "singular",
        }
    }
}

/// Distinct, mutually incommensurate joint frequencies (Hz), so the path never repeats exactly.
const FREQUENCIES_HZ: [f64; 7] = [0.11, 0.07, 0.13, 0.05, 0.17, 0.09, 0.15];
/// Sweep frequency of the singular joint: it crosses the singularity every 2.5 s.
const SWEEP_HZ: f64 = 0.2;
/// Sweep amplitude about the singular value (rad).
const SWEEP_AMPLITUDE: f64 = 0.3;
/// Samples per joint when searching for the singularity.
const SEARCH_SAMPLES: usize = 400;
/// Fraction of a range kept clear of its ends, so no path step is refused as out of range.
const MARGIN: f64 = 0.02;

/// Joint ranges shrunk by [`MARGIN`] at each end.
fn safe_ranges(robot: &Robot) -> Vec<(f64, f64)> {
    joint_ranges(robot)
        .into_iter()
        .map(|(lo, hi)| (lo + MARGIN * (hi - lo), hi - MARGIN * (hi - lo)))
        .collect()
}

/// σ̂ of the robot's default settings at `q` (the estimator its profile names).
fn sigma_hat_at(robot: &Robot, ws: &mut ikd_solver::Workspace, q: &[f64]) -> anyhow::Result<f64> {
    let dx = vec![0.0; robot.solver().rows()];
    let input = StepInput {
        q,
        dx: &dx,
        dt: robot.dt(),
    };
    Ok(robot.solver().step(ws, &input, robot.defaults())?.sigma_hat)
}

/// The joint and value with the smallest σ̂ over single-joint sweeps from `start`: the
/// singularity the region policy of this robot reacts to (for the TR400, q5 = π/2).
fn nearest_singularity(
    robot: &Robot,
    ranges: &[(f64, f64)],
    start: &[f64],
) -> anyhow::Result<(usize, f64)> {
    let mut ws = robot.solver().workspace();
    let mut best = (f64::INFINITY, 0, 0.0);
    for (j, &(lo, hi)) in ranges.iter().enumerate() {
        let mut q = start.to_vec();
        for i in 0..=SEARCH_SAMPLES {
            q[j] = lo + (hi - lo) * i as f64 / SEARCH_SAMPLES as f64;
            let sigma = sigma_hat_at(robot, &mut ws, &q)?;
            if sigma < best.0 {
                best = (sigma, j, q[j]);
            }
        }
    }
    Ok((best.1, best.2))
}

/// Joint positions at time `t` of the scenario.
struct Path {
    ranges: Vec<(f64, f64)>,
    centre: Vec<f64>,
    amplitude: Vec<f64>,
    /// `(joint, value)` swept through, for the singular scenario.
    sweep: Option<(usize, f64)>,
}

/// Points of the smooth path searched for the best-conditioned start of a singular sweep.
const START_CANDIDATES: usize = 200;

impl Path {
    fn new(robot: &Robot, scenario: Scenario) -> anyhow::Result<Self> {
        let ranges = safe_ranges(robot);
        let amplitude = ranges
            .iter()
            .map(|(lo, hi)| (0.3 * 0.5 * (hi - lo)).min(0.8))
            .collect();
        let smooth = Self {
            centre: centre(&ranges),
            ranges,
            amplitude,
            sweep: None,
        };
        match scenario {
            Scenario::Path => Ok(smooth),
            Scenario::Singular => smooth.through_singularity(robot),
        }
    }

    /// This path re-centred on the robot's nearest singularity, reached from the smooth
    /// path's best-conditioned point (a sweep from a point that is singular already, such as
    /// the IRB 2000's straight wrist at mid-range, would find nothing), with the singular joint
    /// sweeping through it and the others moving gently.
    fn through_singularity(self, robot: &Robot) -> anyhow::Result<Self> {
        let mut ws = robot.solver().workspace();
        let mut start = (f64::NEG_INFINITY, self.centre.clone());
        for i in 0..START_CANDIDATES {
            let q = self.at(i as f64 * 0.5);
            let sigma = sigma_hat_at(robot, &mut ws, &q)?;
            if sigma > start.0 {
                start = (sigma, q);
            }
        }
        let (joint, value) = nearest_singularity(robot, &self.ranges, &start.1)?;
        let mut centre = start.1;
        centre[joint] = value;
        Ok(Self {
            centre,
            amplitude: self.amplitude.iter().map(|a| 0.25 * a).collect(),
            sweep: Some((joint, value)),
            ranges: self.ranges,
        })
    }

    fn at(&self, t: f64) -> Vec<f64> {
        (0..self.centre.len())
            .map(|j| {
                let (lo, hi) = self.ranges[j];
                let q = match self.sweep {
                    Some((s, _)) if s == j => {
                        self.centre[j] + SWEEP_AMPLITUDE * (TAU * SWEEP_HZ * t).sin()
                    }
                    _ => {
                        let f = FREQUENCIES_HZ[j % FREQUENCIES_HZ.len()]
                            * (1.0 + 0.01 * (j / 7) as f64);
                        self.centre[j] + self.amplitude[j] * (TAU * f * t + 0.9 * j as f64).sin()
                    }
                };
                q.clamp(lo, hi)
            })
            .collect()
    }
}

/// The joint a singular path sweeps and the value where σ̂ is smallest.
#[derive(Debug, Clone, Serialize)]
pub struct Sweep {
    pub joint: String,
    pub value: f64,
}

/// The steps of a scenario, and what it sweeps through.
#[derive(Debug, Clone)]
pub struct Trajectory {
    pub steps: Vec<Step>,
    pub sweep: Option<Sweep>,
}

/// `count` consecutive control steps of `scenario` at the robot's control period.
pub fn build(robot: &Robot, scenario: Scenario, count: usize) -> anyhow::Result<Trajectory> {
    let path = Path::new(robot, scenario).with_context(|| {
        format!(
            "building the {} path of {}",
            scenario.as_str(),
            robot.name()
        )
    })?;
    let solver = robot.solver();
    let mut ws = solver.workspace();
    let dt = robot.dt();
    let zero = vec![0.0; solver.rows()];
    let mut steps = Vec::with_capacity(count);
    let mut q = path.at(0.0);
    for k in 0..count {
        let next = path.at((k + 1) as f64 * dt);
        solver.step(
            &mut ws,
            &StepInput {
                q: &q,
                dx: &zero,
                dt,
            },
            robot.defaults(),
        )?;
        let jacobian = ws.task_jacobian();
        let dx = (0..solver.rows())
            .map(|r| {
                (0..q.len())
                    .map(|c| jacobian[(r, c)] * (next[c] - q[c]))
                    .sum()
            })
            .collect();
        steps.push(Step { q, dx });
        q = next;
    }
    let sweep = path.sweep.map(|(j, value)| Sweep {
        joint: solver.chain().variables()[j].name.clone(),
        value,
    });
    Ok(Trajectory { steps, sweep })
}
