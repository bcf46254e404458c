//! The second peer of the in-process section: Orocos KDL's `ChainIkSolverVel_wdls::CartToJnt`
//! (its Jacobian, Householder SVD and damped step in one call) on the chain `kdl_parser` would
//! build from the same URDF, for robots whose task is the full 6-D twist in base axes. KDL is
//! compiled in only with the `kdl` feature where liborocos-kdl-dev is installed; elsewhere
//! [`KdlPeer::new`] says why it is missing and the section goes on without it.

use crate::peer::axis_index;
use ikd_model::{Frame, Motion};
use ikd_profile::Robot;

/// What a timed KDL step does, recorded with the results.
pub const METHOD: &str = "Orocos KDL 1.5 ChainIkSolverVel_wdls::CartToJnt(q, twist) on the chain \
    built from the URDF as kdl_parser builds it (one segment per URDF joint, fixed ones \
    included): ChainJntToJacSolver, svd_eigen_HH, damping of the singular values below eps = \
    the profile's epsilon with lambda_max * sqrt(1 - (sigma_6 / eps)^2), as ikd's region law; \
    through a C++ shim, objects made once; no joint limits";

/// KDL's step of one robot.
pub struct KdlPeer {
    #[cfg(feature = "kdl")]
    kdl: ikd_kdl::Kdl,
    /// The twist entry (v then ω) of each task row.
    twist_index: [usize; 6],
    qdot: Vec<f64>,
}

impl KdlPeer {
    /// KDL's peer of `robot`, or why there is none: not built in, KDL not installed, a task
    /// that is not the 6-D twist in base axes, or a chain KDL does not take.
    pub fn new(robot: &Robot) -> Result<Self, String> {
        let components = robot.solver().task().components();
        let mut twist_index = [usize::MAX; 6];
        for (slot, c) in twist_index.iter_mut().zip(components) {
            if c.frame != Frame::Base {
                break;
            }
            let block = match c.motion {
                Motion::Linear => 0,
                Motion::Angular => 3,
            };
            *slot = block + axis_index(c.axis);
        }
        let mut sorted = twist_index;
        sorted.sort_unstable();
        if components.len() != 6 || sorted != [0, 1, 2, 3, 4, 5] {
            return Err(format!(
                "KDL's wdls step takes the 6-D twist in base axes; this task has {} rows",
                components.len()
            ));
        }
        Self::build(robot, twist_index)
    }

    #[cfg(feature = "kdl")]
    fn build(robot: &Robot, twist_index: [usize; 6]) -> Result<Self, String> {
        let chain = robot.chain();
        let segments = ikd_kdl::chain_segments(robot.urdf_path(), chain.base(), chain.tip())
            .map_err(|e| e.to_string())?;
        let settings = robot.defaults();
        let lambda = match settings.lambda {
            ikd_solver::LambdaRule::Fixed(l) => l,
            ikd_solver::LambdaRule::Region { lambda_max } => lambda_max,
        };
        let kdl =
            ikd_kdl::Kdl::new(&segments, settings.epsilon, lambda).map_err(|e| e.to_string())?;
        if kdl.joints() != chain.dof() {
            return Err(format!(
                "KDL's chain has {} joints, ikd's {} (mimic joints are KDL joints of their own)",
                kdl.joints(),
                chain.dof()
            ));
        }
        Ok(Self {
            qdot: vec![0.0; kdl.joints()],
            kdl,
            twist_index,
        })
    }

    #[cfg(not(feature = "kdl"))]
    fn build(_: &Robot, _: [usize; 6]) -> Result<Self, String> {
        Err(
            "ikd was built without KDL (cargo build --release --features kdl, with \
             liborocos-kdl-dev installed)"
                .into(),
        )
    }

    /// KDL's δq for the task increment `dx` at `q`.
    pub fn step(&mut self, q: &[f64], dx: &[f64]) -> anyhow::Result<&[f64]> {
        let mut twist = [0.0; 6];
        for (&i, x) in self.twist_index.iter().zip(dx) {
            twist[i] = *x;
        }
        #[cfg(feature = "kdl")]
        self.kdl.cart_to_jnt(q, &twist, &mut self.qdot)?;
        #[cfg(not(feature = "kdl"))]
        let _ = (q, twist);
        Ok(&self.qdot)
    }
}
