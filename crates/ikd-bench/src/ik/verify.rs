//! The check every IK answer passes before it counts, whichever solver gave it: forward
//! kinematics of its q through ikd's chain, the errors measured geometrically (not by the
//! error twist a solver drives to zero, so a solver's own measure cannot hide a miss), and the
//! joint ranges held exactly.

use crate::peer::axis_index;
use anyhow::bail;
use ikd_model::{Axis, ChainData, Frame, Motion, Pose, Task};
use ikd_profile::Robot;
use ikd_solver::JointLimits;
use nalgebra::{Matrix3, Vector3};

/// What the task asks of the rotation.
#[derive(Debug, Clone, Copy)]
enum Rotation {
    /// Nothing (no angular component).
    Free,
    /// All of it: the error is the angle between the two rotations.
    Whole,
    /// All but the rotation about one axis of one frame (a 5-row task such as the TR400's,
    /// free about the tool x axis): the error is the angle between that axis as the target
    /// and as the answer hold it, which is zero exactly on the poses the task accepts.
    AllBut(Axis, Frame),
}

/// Checks answers for one robot.
pub struct Verifier<'r> {
    robot: &'r Robot,
    data: ChainData,
    rotation: Rotation,
}

/// What the check found for one answer.
#[derive(Debug, Clone, Copy)]
pub struct Check {
    /// |p* − p| over the task's linear components (m).
    pub position_error: f64,
    /// See [`Rotation`] (rad).
    pub rotation_error: f64,
    /// One entry per joint, each finite and within its range (no slack).
    pub within_limits: bool,
}

impl Check {
    pub fn passes(&self, tolerance: f64) -> bool {
        self.within_limits && self.position_error <= tolerance && self.rotation_error <= tolerance
    }
}

/// The angle between two unit vectors, accurate near 0 and π (unlike acos of the dot).
fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// The angle of the rotation R*ᵀR: atan2 of its sine (the skew part) and cosine (the trace).
fn rotation_angle(target: &Matrix3<f64>, answer: &Matrix3<f64>) -> f64 {
    let r = target.transpose() * answer;
    let sine = 0.5
        * Vector3::new(
            r[(2, 1)] - r[(1, 2)],
            r[(0, 2)] - r[(2, 0)],
            r[(1, 0)] - r[(0, 1)],
        )
        .norm();
    sine.atan2(0.5 * (r.trace() - 1.0))
}

fn rotation_of(task: &Task) -> anyhow::Result<Rotation> {
    let angular: Vec<_> = task
        .components()
        .iter()
        .filter(|c| c.motion == Motion::Angular)
        .collect();
    let frame = angular.first().map(|c| c.frame);
    if angular.iter().any(|c| Some(c.frame) != frame) {
        bail!("the IK check takes angular components of one frame only");
    }
    Ok(match (angular.len(), frame) {
        (0, _) => Rotation::Free,
        (3, _) => Rotation::Whole,
        (2, Some(frame)) => {
            let free = [Axis::X, Axis::Y, Axis::Z]
                .into_iter()
                .find(|a| angular.iter().all(|c| c.axis != *a))
                .expect("two components leave one axis");
            Rotation::AllBut(free, frame)
        }
        _ => bail!("the IK check takes 0, 2 or 3 angular components"),
    })
}

fn within(limits: &JointLimits, q: &[f64]) -> bool {
    q.len() == limits.joints().len()
        && q.iter().zip(limits.joints()).all(|(&q, limit)| {
            q.is_finite()
                && limit
                    .position
                    .is_none_or(|(lower, upper)| lower <= q && q <= upper)
        })
}

impl<'r> Verifier<'r> {
    /// Fails for a task whose rotation components it cannot measure (see [`Rotation`]).
    pub fn new(robot: &'r Robot) -> anyhow::Result<Self> {
        Ok(Self {
            robot,
            data: ChainData::new(robot.chain()),
            rotation: rotation_of(robot.solver().task())?,
        })
    }

    /// Checks `q` against `target`.
    pub fn check(&mut self, q: &[f64], target: &Pose) -> Check {
        let within_limits = within(self.robot.solver().limits(), q);
        if !within_limits {
            return Check {
                position_error: f64::INFINITY,
                rotation_error: f64::INFINITY,
                within_limits: false,
            };
        }
        let answer = self.robot.chain().forward_kinematics(q, &mut self.data);
        let offset = target.position - answer.position;
        let position_error = self
            .robot
            .solver()
            .task()
            .components()
            .iter()
            .filter(|c| c.motion == Motion::Linear)
            .map(|c| {
                let axis = match c.frame {
                    Frame::Base => Vector3::ith(axis_index(c.axis), 1.0),
                    Frame::Tool => answer.rotation.column(axis_index(c.axis)).into(),
                };
                axis.dot(&offset).powi(2)
            })
            .sum::<f64>()
            .sqrt();
        let rotation_error = match self.rotation {
            Rotation::Free => 0.0,
            Rotation::Whole => rotation_angle(&target.rotation, &answer.rotation),
            Rotation::AllBut(axis, Frame::Tool) => {
                let a = axis_index(axis);
                angle_between(
                    &target.rotation.column(a).into(),
                    &answer.rotation.column(a).into(),
                )
            }
            Rotation::AllBut(axis, Frame::Base) => {
                let a = axis_index(axis);
                angle_between(
                    &target.rotation.row(a).transpose(),
                    &answer.rotation.row(a).transpose(),
                )
            }
        };
        Check {
            position_error,
            rotation_error,
            within_limits,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    fn turn(axis: [f64; 3], angle: f64) -> Matrix3<f64> {
        *Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::from(axis)), angle).matrix()
    }

    #[test]
    fn the_rotation_angle_is_accurate_near_zero_and_a_half_turn() {
        let base = turn([0.2, -0.5, 0.7], 1.1);
        for angle in [1e-9, 1e-5, 0.3, std::f64::consts::PI - 1e-7] {
            let other = base * turn([1.0, 2.0, -0.5], angle);
            let measured = rotation_angle(&base, &other);
            assert!((measured - angle).abs() < 1e-12, "{angle}: {measured}");
        }
    }

    #[test]
    fn a_turn_about_the_free_axis_costs_nothing_and_any_other_does() {
        let target = turn([0.3, 0.1, -0.9], 0.8);
        // Half a turn about the tool x axis: the 5-row task does not see it.
        let about_x = target * turn([1.0, 0.0, 0.0], 3.1);
        let x = |r: &Matrix3<f64>| -> Vector3<f64> { r.column(0).into() };
        assert!(angle_between(&x(&target), &x(&about_x)) < 1e-15);
        // ... but a tilt of the x axis by 1e-5 rad is seen in full, even after that turn.
        let tilted = about_x * turn([0.0, 1.0, 0.0], 1e-5);
        let tilt = angle_between(&x(&target), &x(&tilted));
        assert!((tilt - 1e-5).abs() < 1e-15, "{tilt}");
    }

    #[test]
    fn limits_hold_exactly_and_continuous_joints_have_none() {
        use ikd_solver::JointLimit;
        let limits = JointLimits::new(vec![
            JointLimit {
                position: Some((-1.0, 1.0)),
                velocity: None,
            },
            JointLimit {
                position: None,
                velocity: None,
            },
        ]);
        assert!(within(&limits, &[1.0, 40.0]));
        assert!(!within(&limits, &[1.0 + f64::EPSILON, 0.0]));
        assert!(!within(&limits, &[0.0, f64::NAN]));
        assert!(!within(&limits, &[0.0]));
    }
}
