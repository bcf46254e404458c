use crate::{SolveError, MAX_JOINTS};
use ikd_model::Chain;

/// Position range and speed limit of one joint variable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimit {
    /// `(lower, upper)`; `None` for a continuous joint.
    pub position: Option<(f64, f64)>,
    /// Largest |q̇|; `None` for no limit.
    pub velocity: Option<f64>,
}

/// The limits of every joint variable, in q order.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    joints: Vec<JointLimit>,
}

/// Slack on the position check of an incoming q: a servo that sits on its end stop may read a
/// hair beyond it.
const RANGE_SLACK: f64 = 1e-9;

impl JointLimits {
    /// The limits the URDF gives.
    pub fn from_chain(chain: &Chain) -> Self {
        let joints = chain
            .variables()
            .iter()
            .map(|v| JointLimit {
                position: v.position_limits,
                velocity: v.velocity_limit,
            })
            .collect();
        Self { joints }
    }

    pub fn new(joints: Vec<JointLimit>) -> Self {
        Self { joints }
    }

    pub fn joints(&self) -> &[JointLimit] {
        &self.joints
    }

    pub fn joints_mut(&mut self) -> &mut [JointLimit] {
        &mut self.joints
    }

    /// The middle of each joint's range (0 for a joint without one, a continuous joint), the
    /// first n entries; the rest 0. Pose IK's default seed, and where a posture leaves the
    /// joints it does not name.
    pub fn middle(&self) -> [f64; MAX_JOINTS] {
        let mut middle = [0.0; MAX_JOINTS];
        for (m, limit) in middle.iter_mut().zip(&self.joints) {
            *m = limit
                .position
                .map_or(0.0, |(lower, upper)| 0.5 * (lower + upper));
        }
        middle
    }

    /// Refuses a q outside a joint's range (by more than a 1e-9 slack). The error gives the
    /// joint's index; a caller that wants its name looks it up in the chain's variables.
    pub fn check_position(&self, q: &[f64]) -> Result<(), SolveError> {
        for (j, (&value, limit)) in q.iter().zip(&self.joints).enumerate() {
            if let Some((lower, upper)) = limit.position {
                if value < lower - RANGE_SLACK || value > upper + RANGE_SLACK {
                    return Err(SolveError::OutOfRange {
                        joint: j,
                        value,
                        lower,
                        upper,
                    });
                }
            }
        }
        Ok(())
    }

    /// Scales `dq` uniformly (direction kept) so that no joint exceeds its speed limit over
    /// `dt`. Returns the factor applied (1 when nothing was scaled).
    pub fn scale_to_velocity(&self, dq: &mut [f64], dt: f64) -> f64 {
        let mut scale = 1.0f64;
        for (d, limit) in dq.iter().zip(&self.joints) {
            if let Some(vmax) = limit.velocity {
                let reach = vmax * dt;
                if d.abs() > reach {
                    scale = scale.min(reach / d.abs());
                }
            }
        }
        if scale < 1.0 {
            dq.iter_mut().for_each(|d| *d *= scale);
        }
        scale
    }

    /// Clips `dq` so that `q + dq` stays in range. Returns a bit mask of the clipped joints.
    pub fn clip_to_range(&self, q: &[f64], dq: &mut [f64]) -> u32 {
        let mut mask = 0u32;
        for (j, ((d, &q), limit)) in dq.iter_mut().zip(q).zip(&self.joints).enumerate() {
            if let Some((lower, upper)) = limit.position {
                let target = q + *d;
                let clipped = target.clamp(lower, upper);
                if clipped != target {
                    *d = clipped - q;
                    mask |= 1 << j;
                }
            }
        }
        mask
    }
}
