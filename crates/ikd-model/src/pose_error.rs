//! The error between two tip poses as a twist, and pose input in plain arrays: what pose IK
//! drives to zero and reports.

use crate::Pose;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// Largest deviation from orthonormality, max |RᵀR − I|, of a rotation given as input.
/// A rotation printed with six decimals (`ikd fk`'s text; its JSON has every digit) stays
/// below it (3e-6 at most); a matrix beyond it is not a rotation, and is refused rather than
/// guessed at.
pub const ROTATION_TOLERANCE: f64 = 1e-5;

impl Pose {
    /// A pose from a position and a row-major rotation matrix (base ← tip), the form of
    /// `ikd fk`'s output and of pose-IK requests. Nothing is checked: see
    /// [`Pose::rotation_defect`].
    pub fn from_rows(position: [f64; 3], rotation: [[f64; 3]; 3]) -> Self {
        let r = rotation;
        Self {
            position: Vector3::from(position),
            rotation: Matrix3::new(
                r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
            ),
        }
    }

    /// The rotation, row-major.
    pub fn rotation_rows(&self) -> [[f64; 3]; 3] {
        let r = &self.rotation;
        [0, 1, 2].map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]])
    }

    /// How far the rotation is from a proper rotation: max |RᵀR − I|, or +∞ when its
    /// determinant is not positive (a reflection) or an entry is not finite.
    pub fn rotation_defect(&self) -> f64 {
        let r = &self.rotation;
        if !r.iter().all(|x| x.is_finite()) || r.determinant() <= 0.0 {
            return f64::INFINITY;
        }
        (r.transpose() * r - Matrix3::identity()).amax()
    }

    /// The same pose with the rotation made exactly orthonormal (the nearest unit quaternion's
    /// matrix), for a rotation within [`ROTATION_TOLERANCE`] of one: rounding in the input
    /// then cannot leave an error no joint motion removes.
    pub fn orthonormalized(&self) -> Self {
        let rotation = Rotation3::from_matrix_unchecked(self.rotation);
        // Shepperd's quaternion of a not quite orthonormal matrix is not quite unit.
        let quaternion = UnitQuaternion::from_rotation_matrix(&rotation).into_inner();
        let unit = UnitQuaternion::new_normalize(quaternion);
        Self {
            position: self.position,
            rotation: *unit.to_rotation_matrix().matrix(),
        }
    }

    /// The rotation as a unit quaternion `[w, x, y, z]` (Shepperd's method inside nalgebra).
    pub fn quaternion(&self) -> [f64; 4] {
        let rotation = Rotation3::from_matrix_unchecked(self.rotation);
        let q = UnitQuaternion::from_rotation_matrix(&rotation);
        [q.w, q.i, q.j, q.k]
    }

    /// The twist that takes this pose to `target`, `[p* − p; θ a]` in base axes, θ a being
    /// the rotation vector of R* Rᵀ (θ in [0, π]). Its linear norm is the position error
    /// and its angular norm the rotation angle between the two.
    pub fn error_to(&self, target: &Pose) -> [f64; 6] {
        let linear = target.position - self.position;
        let difference = target.rotation * self.rotation.transpose();
        let angular = rotation_vector(&difference);
        [
            linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
        ]
    }
}

/// θ a for a rotation matrix, through the unit quaternion (Shepperd's method inside
/// nalgebra), which stays accurate at θ near 0 and near π where the trace formula does not.
fn rotation_vector(rotation: &Matrix3<f64>) -> Vector3<f64> {
    let rotation = Rotation3::from_matrix_unchecked(*rotation);
    UnitQuaternion::from_rotation_matrix(&rotation).scaled_axis()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Unit;

    fn pose(position: [f64; 3], axis: [f64; 3], angle: f64) -> Pose {
        let axis = Unit::new_normalize(Vector3::from(axis));
        Pose {
            position: Vector3::from(position),
            rotation: *Rotation3::from_axis_angle(&axis, angle).matrix(),
        }
    }

    #[test]
    fn the_error_is_the_offset_and_the_rotation_vector_between_the_poses() {
        let from = pose([0.1, 0.2, 0.3], [1.0, 2.0, 3.0], 0.7);
        let step =
            Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.0, 1.0, 1.0)), 0.4);
        let to = Pose {
            position: Vector3::new(0.5, 0.0, 0.3),
            rotation: step.matrix() * from.rotation,
        };
        let e = from.error_to(&to);
        assert!((Vector3::new(e[0], e[1], e[2]) - Vector3::new(0.4, -0.2, 0.0)).norm() < 1e-15);
        let expected = Vector3::new(0.0, 1.0, 1.0).normalize() * 0.4;
        assert!((Vector3::new(e[3], e[4], e[5]) - expected).norm() < 1e-15);
    }

    #[test]
    fn the_rotation_vector_is_accurate_near_a_half_turn() {
        let from = pose([0.0; 3], [0.0, 0.0, 1.0], 0.0);
        let to = pose([0.0; 3], [0.3, -0.4, 0.5], std::f64::consts::PI - 1e-9);
        let e = from.error_to(&to);
        let angle = Vector3::new(e[3], e[4], e[5]).norm();
        assert!(
            (angle - (std::f64::consts::PI - 1e-9)).abs() < 1e-12,
            "{angle}"
        );
    }

    #[test]
    fn rows_round_trip_and_defects_are_measured() {
        let p = pose([1.0, 2.0, 3.0], [1.0, 1.0, 0.0], 1.1);
        let back = Pose::from_rows([1.0, 2.0, 3.0], p.rotation_rows());
        assert_eq!(back, p);
        assert!(p.rotation_defect() < 1e-15);
        let mut scaled = p;
        scaled.rotation *= 1.001;
        assert!((scaled.rotation_defect() - 0.002001).abs() < 1e-9);
        let mut mirrored = p;
        mirrored.rotation.set_column(0, &(-p.rotation.column(0)));
        assert_eq!(mirrored.rotation_defect(), f64::INFINITY);
        let mut nudged = p;
        nudged.rotation[(0, 1)] += 1e-7;
        assert!(nudged.orthonormalized().rotation_defect() < 1e-15);
    }
}
