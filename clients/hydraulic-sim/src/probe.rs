//! The simulator's own view of the arm's kinematics, independent of the step source: where the
//! tool is and how fast each task component actually moves. A remote solver's report says what
//! it asked for; this says what the simulated drives did.

use faer::Mat;
use ikd_model::{Chain, ChainData, Task};
use nalgebra::{Rotation3, Vector3};

/// Tool pose for the log: position in the base frame and roll-pitch-yaw of base ← tool.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolPose {
    pub position: Vector3<f64>,
    /// (roll, pitch, yaw): rotations about the base x, y, z axes (applied x first).
    pub rpy: [f64; 3],
}

/// Forward kinematics and task Jacobians with their own scratch.
#[derive(Debug)]
pub struct Probe {
    chain: Chain,
    task: Task,
    data: ChainData,
    geometric: Mat<f64>,
    jacobian: Mat<f64>,
}

impl Probe {
    pub fn new(chain: &Chain, task: &Task) -> Self {
        let n = chain.dof();
        Self {
            data: ChainData::new(chain),
            geometric: Mat::zeros(6, n),
            jacobian: Mat::zeros(task.rows(), n),
            chain: chain.clone(),
            task: task.clone(),
        }
    }

    pub fn pose(&mut self, q: &[f64]) -> ToolPose {
        let pose = self.chain.forward_kinematics(q, &mut self.data);
        let (roll, pitch, yaw) = Rotation3::from_matrix_unchecked(pose.rotation).euler_angles();
        ToolPose {
            position: pose.position,
            rpy: [roll, pitch, yaw],
        }
    }

    fn evaluate(&mut self, q: &[f64]) {
        self.chain
            .jacobian(q, &mut self.data, self.geometric.as_mut());
        let rotation = self.data.tip_pose().rotation;
        self.task
            .task_jacobian(self.geometric.as_ref(), &rotation, self.jacobian.as_mut());
    }

    /// The task motion `J(q) δq` of a joint increment, into `out` (m entries).
    pub fn task_motion(&mut self, q: &[f64], dq: &[f64], out: &mut [f64]) {
        self.evaluate(q);
        for (r, o) in out.iter_mut().enumerate() {
            *o = (0..dq.len()).map(|j| self.jacobian[(r, j)] * dq[j]).sum();
        }
    }

    /// The unit output singular vector of the smallest singular value of J(q) itself (W = I):
    /// the degenerate direction the arm's configuration alone gives, to set beside the
    /// solver's ũₘ of W J. `None` if the SVD fails.
    pub fn degenerate_direction(&mut self, q: &[f64]) -> Option<Vec<f64>> {
        self.evaluate(q);
        let svd = self.jacobian.svd().ok()?;
        let s = svd.S().column_vector();
        let last = (0..s.nrows()).min_by(|&a, &b| s[a].total_cmp(&s[b]))?;
        Some((0..self.task.rows()).map(|r| svd.U()[(r, last)]).collect())
    }

    /// det J(q) of a square task Jacobian (m = n), whose sign flips when the arm passes
    /// through a singular configuration; `None` for a non-square task.
    pub fn determinant(&mut self, q: &[f64]) -> Option<f64> {
        if self.task.rows() != self.chain.dof() {
            return None;
        }
        self.evaluate(q);
        Some(self.jacobian.determinant())
    }
}
