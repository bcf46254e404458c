use crate::kinematics::Layout;
use nalgebra::{Isometry3, Unit, Vector3};

/// How a chain joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, within position limits.
    Revolute,
    /// Rotation about the axis without position limits.
    Continuous,
    /// Translation along the axis, within position limits.
    Prismatic,
}

impl JointKind {
    pub fn as_str(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
        }
    }
}

/// One joint variable of the chain (one entry of q). A mimic joint is not a variable: it moves
/// with its primary and contributes to the primary's Jacobian column.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// The URDF name of the (primary) joint.
    pub name: String,
    pub kind: JointKind,
    /// Position range `(lower, upper)`; `None` for continuous joints.
    pub position_limits: Option<(f64, f64)>,
    /// Speed limit (rad/s or m/s) from the URDF `<limit velocity>`; `None` when absent or zero.
    pub velocity_limit: Option<f64>,
}

/// A moving joint of the chain in kinematic order, with the fixed transform that leads to it.
#[derive(Debug, Clone)]
pub struct ChainJoint {
    pub name: String,
    pub kind: JointKind,
    /// Transform from the previous moving joint's frame (or the base) to this joint's frame at
    /// zero motion; fixed joints in between are folded in.
    pub origin: Isometry3<f64>,
    /// Unit motion axis in this joint's frame.
    pub axis: Unit<Vector3<f64>>,
    /// Index of the variable that drives this joint.
    pub variable: usize,
    /// Joint position = `multiplier * q[variable] + offset` (1 and 0 unless a mimic joint).
    pub multiplier: f64,
    pub offset: f64,
}

/// An immutable serial chain between a base and a tip link. Built once (see
/// [`crate::load_chain`]); evaluated with a [`crate::ChainData`].
#[derive(Debug, Clone)]
pub struct Chain {
    pub(crate) robot_name: String,
    pub(crate) base: String,
    pub(crate) tip: String,
    pub(crate) joints: Vec<ChainJoint>,
    pub(crate) variables: Vec<Variable>,
    pub(crate) tip_offset: Isometry3<f64>,
    /// `joints` and `tip_offset` in the form evaluations read.
    pub(crate) layout: Layout,
    /// What the URDF reader skipped (see [`crate::Urdf::warnings`]).
    pub(crate) warnings: Vec<String>,
}

impl Chain {
    /// The `<robot name>` of the URDF.
    pub fn robot_name(&self) -> &str {
        &self.robot_name
    }
    pub fn base(&self) -> &str {
        &self.base
    }
    pub fn tip(&self) -> &str {
        &self.tip
    }
    /// Number of joint variables n (the length of q).
    pub fn dof(&self) -> usize {
        self.variables.len()
    }
    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }
    /// Moving joints in order from base to tip (mimic joints included).
    pub fn joints(&self) -> &[ChainJoint] {
        &self.joints
    }
    /// The mimic joints of the chain, each with the variable (its primary's position) it
    /// follows.
    pub fn mimics(&self) -> impl Iterator<Item = (&ChainJoint, &Variable)> {
        self.joints
            .iter()
            .map(|j| (j, &self.variables[j.variable]))
            .filter(|(j, v)| j.name != v.name)
    }
    /// What reading the URDF skipped (unexpanded xacro elements outside the kinematics), one
    /// line each; empty for a clean file.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
    /// Fixed transform from the last moving joint's frame to the tip link.
    pub fn tip_offset(&self) -> &Isometry3<f64> {
        &self.tip_offset
    }
}
