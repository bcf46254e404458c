//! The peer of the IK section: k's `JacobianIkSolver` on k's chain of the same URDF (see
//! `peer::serial_chain`), under TRAC-IK's protocol: the first attempt from the middle of the
//! ranges, then restarts from uniform random joint positions until the time budget is spent.
//! k's solve returns an error when it has not converged within `num_max_try` iterations; it
//! cannot be interrupted, so the budget is checked between attempts.

use crate::peer::{axis_index, serial_chain};
use anyhow::bail;
use ikd_model::{Component, Frame, Motion, Pose};
use ikd_profile::Robot;
use k::nalgebra as kna;
use k::InverseKinematicsSolver;
use rand::Rng;
use std::time::{Duration, Instant};

/// k's step factor (`jacobian_multiplier`) and iterations per attempt (`num_max_try`): the
/// best for k of a grid of 0.5, 0.7, 1 × 10, 15, 20, 30 (the lowest geometric mean of k's
/// mean time over the eight robots it can solve, 300 targets each; 2-vCPU AMD EPYC VM,
/// 2026-12-18; the grid is in `docs/bench/2026-12-18-epyc-2vcpu-ik/`). k's defaults, 0.5
/// and 10, never reach 1e-5: each iteration only halves the error.
const JACOBIAN_MULTIPLIER: f64 = 0.7;
const ITERATIONS_PER_ATTEMPT: usize = 20;

/// How the peer's answers are made, recorded with the results.
pub fn method() -> String {
    format!(
        "k 0.32 JacobianIkSolver (allowable_target_distance = allowable_target_angle = \
         tolerance, jacobian_multiplier {JACOBIAN_MULTIPLIER}, num_max_try \
         {ITERATIONS_PER_ATTEMPT}) via solve_with_constraints on k's chain of the same URDF \
         (ranges as ikd's, base link as k's world); first attempt from the middle of the \
         ranges, then from uniform random q within them (continuous joints in [-pi, pi]) until \
         the budget is spent, checked between attempts (an attempt is not interruptible)"
    )
}

/// One robot as k's IK sees it.
pub struct PosePeer {
    arm: k::SerialChain<f64>,
    solver: k::JacobianIkSolver<f64>,
    constraints: k::Constraints,
}

/// What the peer answered for one target.
#[derive(Debug, Clone)]
pub struct PeerAnswer {
    /// k reported convergence.
    pub converged: bool,
    /// The joint positions k left (its last attempt's start when none converged).
    pub q: Vec<f64>,
    /// Attempts made (1 + restarts).
    pub attempts: u32,
}

/// k's `Constraints` for the task: k selects components in its world axes, here the base
/// axes. A task with all three components of a motion in tool axes is the same as in base
/// axes; a subset in tool axes (the TR400's 5-row task, free about the moving tool x axis)
/// has no k equivalent.
fn constraints(components: &[Component]) -> anyhow::Result<k::Constraints> {
    let mut flags = [false; 6];
    for motion in [Motion::Linear, Motion::Angular] {
        let of_motion: Vec<_> = components.iter().filter(|c| c.motion == motion).collect();
        let block = if motion == Motion::Linear { 0 } else { 3 };
        if of_motion.len() == 3 {
            flags[block..block + 3].fill(true);
            continue;
        }
        for c in of_motion {
            if c.frame == Frame::Tool {
                bail!(
                    "k's Constraints select components in base axes; the task's '{c}' is a \
                     component in the moving tool axes, which no choice of base components expresses"
                );
            }
            flags[block + axis_index(c.axis)] = true;
        }
    }
    let [position_x, position_y, position_z, rotation_x, rotation_y, rotation_z] = flags;
    Ok(k::Constraints {
        position_x,
        position_y,
        position_z,
        rotation_x,
        rotation_y,
        rotation_z,
        ignored_joint_names: Vec::new(),
    })
}

/// The target as k's isometry (k's own nalgebra).
fn isometry(target: &Pose) -> kna::Isometry3<f64> {
    let r = &target.rotation;
    let rotation = kna::Rotation3::from_matrix_unchecked(kna::Matrix3::from_fn(|i, j| r[(i, j)]));
    let p = &target.position;
    kna::Isometry3::from_parts(
        kna::Translation3::new(p.x, p.y, p.z),
        kna::UnitQuaternion::from_rotation_matrix(&rotation),
    )
}

impl PosePeer {
    /// `Ok(Err(why))` when k cannot express the robot's task.
    pub fn new(robot: &Robot, tolerance: f64) -> anyhow::Result<Result<Self, String>> {
        let constraints = match constraints(robot.solver().task().components()) {
            Ok(c) => c,
            Err(why) => return Ok(Err(why.to_string())),
        };
        let (arm, _) = serial_chain(robot)?;
        Ok(Ok(Self {
            arm,
            solver: k::JacobianIkSolver::new(
                tolerance,
                tolerance,
                JACOBIAN_MULTIPLIER,
                ITERATIONS_PER_ATTEMPT,
            ),
            constraints,
        }))
    }

    /// Solves for `target` from `seed`, restarting from uniform random q in `ranges` until
    /// `budget` has passed.
    pub fn solve(
        &self,
        target: &Pose,
        seed: &[f64],
        ranges: &[(f64, f64)],
        budget: Duration,
        random: &mut impl Rng,
    ) -> anyhow::Result<PeerAnswer> {
        let started = Instant::now();
        let target = isometry(target);
        let mut q = seed.to_vec();
        let mut attempts = 0;
        loop {
            self.arm
                .set_joint_positions(&q)
                .map_err(|e| anyhow::anyhow!("k refuses q: {e}"))?;
            attempts += 1;
            let solved = self
                .solver
                .solve_with_constraints(&self.arm, &target, &self.constraints)
                .is_ok();
            if solved || started.elapsed() >= budget {
                return Ok(PeerAnswer {
                    converged: solved,
                    q: self.arm.joint_positions(),
                    attempts,
                });
            }
            for (q, &(lower, upper)) in q.iter_mut().zip(ranges) {
                *q = random.random_range(lower..=upper);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ikd_model::Task;

    fn task(components: &[&str]) -> Vec<Component> {
        let parsed = components.iter().map(|c| Component::parse(c).unwrap());
        Task::new(parsed.collect()).unwrap().components().to_vec()
    }

    #[test]
    fn base_components_and_whole_motions_map_to_k_constraints() {
        let full = constraints(Task::full_base().components()).unwrap();
        assert!(full.position_x && full.position_y && full.position_z);
        assert!(full.rotation_x && full.rotation_y && full.rotation_z);
        let tool = constraints(&task(&[
            "lin x tool",
            "lin y tool",
            "lin z tool",
            "ang z base",
        ]))
        .unwrap();
        assert!(tool.position_x && tool.position_y && tool.position_z);
        assert!(!tool.rotation_x && !tool.rotation_y && tool.rotation_z);
    }

    #[test]
    fn a_subset_of_tool_rotations_has_no_k_equivalent() {
        let tr400 = task(&[
            "lin x base",
            "lin y base",
            "lin z base",
            "ang y tool",
            "ang z tool",
        ]);
        let why = constraints(&tr400).unwrap_err().to_string();
        assert!(why.contains("ang y tool"), "{why}");
    }
}
