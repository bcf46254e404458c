//! The peer: openrr's `k` crate (with its own urdf-rs and nalgebra) on the same URDF and the
//! same configurations. Its step is built the straightforward way from k's API and nalgebra,
//! and computes the same δq as ikd: k's Jacobian, the same task rows, σ̂ and the solver's own
//! policy for λ and W (`ikd_solver::Policy`), the DLS normal equations, and ikd's own speed
//! and range limits (shared code, so the policy and the limits cost the same on both sides).

use anyhow::{anyhow, bail, Context};
use ikd_model::{Axis, Component, Frame, Motion};
use ikd_profile::Robot;
use ikd_solver::{JointLimits, Policy, StepSettings};
use k::nalgebra::{DMatrix, DVector};

/// Exactly what a timed peer step does, recorded with the results.
pub const STEP_METHOD: &str = "k 0.32: SerialChain::set_joint_positions + update_transforms + \
    k::jacobian; task rows (tool-frame rows via the end node's world rotation); sigma_hat as the \
    profile defines it (nalgebra singular_values of W0 J when exact, |cos q_j| when structural); \
    lambda and W by the same region laws; dq = Jw^T (Jw Jw^T + lambda^2 I)^-1 W dx by nalgebra \
    Cholesky (Jw = W J); the same joint speed and range limits";
/// Exactly what a timed peer Jacobian does.
pub const JACOBIAN_METHOD: &str =
    "k 0.32: SerialChain::set_joint_positions + update_transforms + k::jacobian (6 x n)";

/// One robot as k sees it.
pub struct Peer {
    arm: k::SerialChain<f64>,
    /// The node whose link is the tip: its world transform gives the tool axes.
    end: k::Node<f64>,
    components: Vec<Component>,
    settings: StepSettings,
    limits: JointLimits,
}

pub(crate) fn axis_index(axis: Axis) -> usize {
    match axis {
        Axis::X => 0,
        Axis::Y => 1,
        Axis::Z => 2,
    }
}

/// k's serial chain from `robot`'s base link to its tip link, and the node of the tip link,
/// loaded from the same URDF with two adjustments that make k solve the problem ikd solves:
/// - each joint gets the range the robot uses (a profile may widen the URDF's, as irb2000's
///   joint_3; a continuous joint gets none), since k clamps to the ranges it holds;
/// - the chain is cut from the tree above the base link, so that k's world frame is the base
///   frame: `k::jacobian` takes the tip from `end_transform` (relative to the chain's root)
///   but the joint axes and origins from world transforms, which agree only then.
///
/// Fails unless k finds the same joint variables in the same order as ikd.
pub(crate) fn serial_chain(robot: &Robot) -> anyhow::Result<(k::SerialChain<f64>, k::Node<f64>)> {
    let urdf = robot.urdf_path();
    let mut description = k_urdf::read_file(urdf)
        .map_err(|e| anyhow!("k's urdf-rs cannot read {}: {e}", urdf.display()))?;
    let chain = robot.chain();
    let limits = robot.solver().limits().joints();
    for (variable, limit) in chain.variables().iter().zip(limits) {
        if let Some(joint) = description
            .joints
            .iter_mut()
            .find(|j| j.name == variable.name)
        {
            // k reads lower = upper as "no range".
            (joint.limit.lower, joint.limit.upper) = limit.position.unwrap_or((0.0, 0.0));
        }
    }
    let tree = k::Chain::<f64>::from(&description);
    let end = tree
        .find_link(chain.tip())
        .cloned()
        .with_context(|| format!("k has no link '{}' in {}", chain.tip(), urdf.display()))?;
    let is_base = |node: &k::Node<f64>| {
        node.link()
            .as_ref()
            .is_some_and(|link| link.name == chain.base())
    };
    let first = end
        .iter_ancestors()
        .take_while(|node| !is_base(node))
        .last()
        .with_context(|| {
            format!(
                "k finds no joint between '{}' and '{}'",
                chain.base(),
                chain.tip()
            )
        })?;
    let parent = first
        .parent()
        .with_context(|| format!("k finds no link '{}' above '{}'", chain.base(), chain.tip()))?;
    first.remove_parent(&parent);
    let arm = k::SerialChain::from_end(&end);
    let peer_joints: Vec<String> = arm.iter_joints().map(|j| j.name.clone()).collect();
    let ikd_joints: Vec<&str> = chain.variables().iter().map(|v| v.name.as_str()).collect();
    if peer_joints != ikd_joints {
        bail!("k's chain has joints {peer_joints:?}, ikd's {ikd_joints:?}");
    }
    Ok((arm, end))
}

impl Peer {
    /// k's chain of `robot` (see [`serial_chain`]) with the robot's task and settings.
    pub fn new(robot: &Robot) -> anyhow::Result<Self> {
        let (arm, end) = serial_chain(robot)?;
        Ok(Self {
            arm,
            end,
            components: robot.solver().task().components().to_vec(),
            settings: *robot.defaults(),
            limits: robot.solver().limits().clone(),
        })
    }

    /// k's geometric Jacobian at `q`: 6×n, rows `[v; ω]` in base axes, tip origin.
    pub fn jacobian(&self, q: &[f64]) -> anyhow::Result<DMatrix<f64>> {
        self.arm
            .set_joint_positions(q)
            .map_err(|e| anyhow!("k refuses q: {e}"))?;
        self.arm.update_transforms();
        Ok(k::jacobian(&self.arm))
    }

    /// The task rows of `geometric` (m×n), as `Task::task_jacobian` forms them.
    fn task_rows(&self, geometric: &DMatrix<f64>) -> anyhow::Result<DMatrix<f64>> {
        let rotation = self
            .end
            .world_transform()
            .context("k computed no tip transform")?
            .rotation
            .to_rotation_matrix();
        let rotation = rotation.matrix();
        let n = geometric.ncols();
        Ok(DMatrix::from_fn(self.components.len(), n, |row, col| {
            let c = self.components[row];
            let block = match c.motion {
                Motion::Linear => 0,
                Motion::Angular => 3,
            };
            let a = axis_index(c.axis);
            match c.frame {
                Frame::Base => geometric[(block + a, col)],
                Frame::Tool => (0..3)
                    .map(|i| rotation[(i, a)] * geometric[(block + i, col)])
                    .sum(),
            }
        }))
    }

    /// One step at `q` for `dx` over `dt` (see [`STEP_METHOD`]); returns δq.
    pub fn step(&self, q: &[f64], dx: &[f64], dt: f64) -> anyhow::Result<Vec<f64>> {
        let task = self.task_rows(&self.jacobian(q)?)?;
        let m = task.nrows();
        let weigh = |w: &[f64]| DMatrix::from_fn(m, task.ncols(), |r, c| w[r] * task[(r, c)]);
        let base = self.settings.base_weights(m);
        let sigma_hat =
            (self.settings.sigma_hat).estimate(q, || weigh(&base).singular_values().min());
        let choice = Policy::choose(&self.settings, sigma_hat, m);
        let jw = weigh(&choice.weights);
        let wdx = DVector::from_fn(m, |r, _| choice.weights[r] * dx[r]);
        let normal =
            &jw * jw.transpose() + DMatrix::identity(m, m) * (choice.lambda * choice.lambda);
        let y = normal
            .cholesky()
            .context("the DLS normal equations are singular")?
            .solve(&wdx);
        let mut dq: Vec<f64> = (jw.transpose() * y).iter().copied().collect();
        self.limits.scale_to_velocity(&mut dq, dt);
        self.limits.clip_to_range(q, &mut dq);
        Ok(dq)
    }
}
