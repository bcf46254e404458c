//! Self-checks of a loaded chain, for users who bring their own URDF: the analytic Jacobian
//! against central finite differences of forward kinematics, and the fast forward kinematics
//! against a plain product of the joints' transforms (nalgebra isometries, no precomputed
//! layout, no vectorised trigonometry). `ikd chains` runs them on every chain it loads.

use crate::{Chain, ChainData, JointKind};
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

/// Step of the central differences: the truncation error (h²) and the rounding error (ε/h)
/// of a unit-scale arm are both near 1e-10 there.
const H: f64 = 1e-6;

/// How far one chain's evaluations are from the references, at one configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Discrepancy {
    /// Largest |J − J_fd| over all entries, relative to max(1, |J|∞).
    pub jacobian: f64,
    /// Largest difference between the fast and the reference tip pose (position in m plus
    /// rotation matrix entries), relative to max(1, |p|).
    pub pose: f64,
}

impl Discrepancy {
    /// The larger of the two.
    pub fn worst(&self) -> f64 {
        self.jacobian.max(self.pose)
    }
}

/// A configuration `u` maps into the joint ranges: `u[i] ∈ [0, 1]` is the fraction of joint
/// i's range. A rotation repeats every 2π, so a rotation range is cut to [−π, π] where the two
/// overlap (descriptions write ±1e16 for "unlimited", where a difference step of 1e-6 no longer
/// changes the angle); joints without a range take [−π, π] (rotation) or [−1, 1] m
/// (translation).
pub fn configuration_in_range(chain: &Chain, u: &[f64]) -> Vec<f64> {
    use std::f64::consts::PI;
    chain
        .variables()
        .iter()
        .zip(u)
        .map(|(v, &u)| {
            let (lo, hi) = match (v.kind, v.position_limits) {
                (JointKind::Prismatic, limits) => limits.unwrap_or((-1.0, 1.0)),
                (_, Some((lo, hi))) if lo.max(-PI) < hi.min(PI) => (lo.max(-PI), hi.min(PI)),
                (_, Some(range)) => range,
                (_, None) => (-PI, PI),
            };
            lo + u * (hi - lo)
        })
        .collect()
}

/// Columns of the Jacobian compared with finite differences, at most: each costs two forward
/// kinematics passes, so a chain of thousands of joints would otherwise take seconds.
pub const MAX_CHECKED_COLUMNS: usize = 64;

/// Compares the chain's forward kinematics and Jacobian at `q` with the references (every
/// column up to [`MAX_CHECKED_COLUMNS`], else that many evenly spaced ones, first and last
/// included).
pub fn check_at(chain: &Chain, q: &[f64]) -> Discrepancy {
    let n = chain.dof();
    let mut data = ChainData::new(chain);
    let mut jacobian = faer::Mat::zeros(6, n);
    chain.jacobian(q, &mut data, jacobian.as_mut());
    let pose = data.tip_pose();

    let reference = reference_pose(chain, q);
    let scale = pose.position.norm().max(1.0);
    let pose_error = (pose.position - reference.translation.vector)
        .amax()
        .max((pose.rotation - reference.rotation.to_rotation_matrix().into_inner()).amax())
        / scale;

    let mut largest = 1.0f64;
    let mut error = 0.0f64;
    let mut shifted = q.to_vec();
    let checked = n.min(MAX_CHECKED_COLUMNS);
    let columns = (0..checked).map(|k| match checked {
        1 => 0,
        _ => k * (n - 1) / (checked - 1),
    });
    for j in columns {
        shifted[j] = q[j] + H;
        let plus = chain.forward_kinematics(&shifted, &mut data);
        shifted[j] = q[j] - H;
        let minus = chain.forward_kinematics(&shifted, &mut data);
        shifted[j] = q[j];
        let linear = (plus.position - minus.position) / (2.0 * H);
        let angular = rotation_vector(&(plus.rotation * minus.rotation.transpose())) / (2.0 * H);
        for r in 0..3 {
            largest = largest
                .max(jacobian[(r, j)].abs())
                .max(jacobian[(r + 3, j)].abs());
            error = error
                .max((jacobian[(r, j)] - linear[r]).abs())
                .max((jacobian[(r + 3, j)] - angular[r]).abs());
        }
    }
    Discrepancy {
        jacobian: error / largest,
        pose: pose_error,
    }
}

/// The tip pose as the plain product of each joint's origin and motion: forward kinematics
/// that shares no code with [`Chain::forward_kinematics`], as an independent reference.
pub fn reference_pose(chain: &Chain, q: &[f64]) -> Isometry3<f64> {
    let mut frame = Isometry3::identity();
    for joint in chain.joints() {
        let position = joint.multiplier * q[joint.variable] + joint.offset;
        let motion = match joint.kind {
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(joint.axis.into_inner() * position),
                UnitQuaternion::identity(),
            ),
            _ => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&joint.axis, position),
            ),
        };
        frame = frame * joint.origin * motion;
    }
    frame * chain.tip_offset()
}

/// The rotation vector (axis × angle) of a rotation matrix close to the identity, from its
/// skew-symmetric part (axis × sin angle; sin θ = θ to 1e-12 for the θ ≈ 1e-6 of a difference
/// step). An angle from the trace (acos near 1) would lose half the digits.
fn rotation_vector(r: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) / 2.0
}
