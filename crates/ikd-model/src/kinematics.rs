use crate::{Chain, JointKind};
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

/// Pose of the tip in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub position: Vector3<f64>,
    /// Rotation base ← tip.
    pub rotation: Matrix3<f64>,
}

/// Per-evaluation scratch for one [`Chain`]: joint axes and origins in base coordinates and the
/// tip pose of the last evaluation. Sized once by [`ChainData::new`]; reused every step.
#[derive(Debug, Clone)]
pub struct ChainData {
    axes: Vec<Vector3<f64>>,
    origins: Vec<Vector3<f64>>,
    tip: Isometry3<f64>,
}

impl ChainData {
    pub fn new(chain: &Chain) -> Self {
        let k = chain.joints.len();
        Self {
            axes: vec![Vector3::zeros(); k],
            origins: vec![Vector3::zeros(); k],
            tip: Isometry3::identity(),
        }
    }

    /// The tip pose computed by the last [`Chain::forward_kinematics`] or
    /// [`Chain::jacobian`] call.
    pub fn tip_pose(&self) -> Pose {
        Pose {
            position: self.tip.translation.vector,
            rotation: self.tip.rotation.to_rotation_matrix().into_inner(),
        }
    }

    pub fn tip_isometry(&self) -> &Isometry3<f64> {
        &self.tip
    }
}

impl Chain {
    /// Forward kinematics: walks the chain, stores each joint's axis and origin (base
    /// coordinates) in `data` and returns the tip pose. `q.len()` must equal [`Chain::dof`].
    pub fn forward_kinematics(&self, q: &[f64], data: &mut ChainData) -> Pose {
        assert_eq!(q.len(), self.dof(), "q has the wrong length for this chain");
        let mut frame = Isometry3::identity();
        for (i, joint) in self.joints.iter().enumerate() {
            frame *= joint.origin;
            let position = joint.multiplier * q[joint.variable] + joint.offset;
            data.axes[i] = frame.rotation * joint.axis.into_inner();
            data.origins[i] = frame.translation.vector;
            let motion = match joint.kind {
                JointKind::Revolute | JointKind::Continuous => Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(&joint.axis, position),
                ),
                JointKind::Prismatic => Isometry3::from_parts(
                    Translation3::from(joint.axis.into_inner() * position),
                    UnitQuaternion::identity(),
                ),
            };
            frame *= motion;
        }
        frame *= self.tip_offset;
        data.tip = frame;
        data.tip_pose()
    }

    /// The 6×n geometric Jacobian at `q`, rows `[vx vy vz wx wy wz]` in base axes with the tip
    /// origin as reference point, written into `out`. Also runs forward kinematics, so
    /// `data.tip_pose()` is valid afterwards. A mimic joint adds `multiplier ×` its column to
    /// its primary's column.
    pub fn jacobian(&self, q: &[f64], data: &mut ChainData, mut out: faer::MatMut<'_, f64>) {
        assert_eq!(out.nrows(), 6);
        assert_eq!(out.ncols(), self.dof());
        self.forward_kinematics(q, data);
        out.fill(0.0);
        let tip = data.tip.translation.vector;
        for (i, joint) in self.joints.iter().enumerate() {
            let z = data.axes[i];
            let (linear, angular) = match joint.kind {
                JointKind::Revolute | JointKind::Continuous => {
                    (z.cross(&(tip - data.origins[i])), z)
                }
                JointKind::Prismatic => (z, Vector3::zeros()),
            };
            let col = joint.variable;
            for r in 0..3 {
                out[(r, col)] += joint.multiplier * linear[r];
                out[(r + 3, col)] += joint.multiplier * angular[r];
            }
        }
    }

    /// Expresses a 6×n base-axes Jacobian in tip axes (both 3-row blocks rotated by Rᵀ).
    pub fn to_tip_axes(rotation: &Matrix3<f64>, mut jacobian: faer::MatMut<'_, f64>) {
        let rt = rotation.transpose();
        for j in 0..jacobian.ncols() {
            for block in [0, 3] {
                let v = Vector3::new(
                    jacobian[(block, j)],
                    jacobian[(block + 1, j)],
                    jacobian[(block + 2, j)],
                );
                let w = rt * v;
                for r in 0..3 {
                    jacobian[(block + r, j)] = w[r];
                }
            }
        }
    }
}
