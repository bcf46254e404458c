//! The chain between two links of a URDF as `kdl_parser` makes it: one KDL segment per URDF
//! joint from the base link down to the tip link, fixed joints included, each segment's frame
//! the joint's origin and its axis that origin's rotation applied to the joint's `<axis>`.

use crate::KdlError;
use std::path::Path;

/// What a segment's joint does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SegmentKind {
    Fixed,
    /// Revolute and continuous joints.
    Revolute,
    Prismatic,
}

/// One URDF joint as a KDL segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// The URDF joint's name.
    pub name: String,
    pub kind: SegmentKind,
    /// The joint origin in the parent link's frame: translation and rotation (row-major).
    pub position: [f64; 3],
    pub rotation: [[f64; 3]; 3],
    /// The joint axis in the joint's own frame, as the URDF gives it.
    pub axis: [f64; 3],
}

/// The segments from `base` to `tip` in `urdf`, base first. Refuses joints KDL's serial chains
/// do not have (floating, planar) and links not connected downwards from `base` to `tip`.
pub fn chain_segments(urdf: &Path, base: &str, tip: &str) -> Result<Vec<Segment>, KdlError> {
    let robot = urdf_rs::read_file(urdf)
        .map_err(|e| KdlError::Chain(format!("cannot read {}: {e}", urdf.display())))?;
    let mut segments = Vec::new();
    let mut link = tip;
    while link != base {
        let joint = robot
            .joints
            .iter()
            .find(|j| j.child.link == link)
            .ok_or_else(|| {
                KdlError::Chain(format!("no joint leads from '{base}' down to '{link}'"))
            })?;
        if segments.len() > robot.joints.len() {
            return Err(KdlError::Chain(format!(
                "the joints above '{tip}' form a cycle"
            )));
        }
        let kind = match &joint.joint_type {
            urdf_rs::JointType::Fixed => SegmentKind::Fixed,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => SegmentKind::Revolute,
            urdf_rs::JointType::Prismatic => SegmentKind::Prismatic,
            other => {
                return Err(KdlError::Chain(format!(
                    "joint '{}' is {other:?}: not a joint of a KDL serial chain",
                    joint.name
                )))
            }
        };
        segments.push(Segment {
            name: joint.name.clone(),
            kind,
            position: *joint.origin.xyz,
            rotation: rpy_matrix(*joint.origin.rpy),
            axis: *joint.axis.xyz,
        });
        link = &joint.parent.link;
    }
    segments.reverse();
    Ok(segments)
}

/// URDF's fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll).
fn rpy_matrix([roll, pitch, yaw]: [f64; 3]) -> [[f64; 3]; 3] {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}
