//! Orocos KDL (1.5, Debian's liborocos-kdl-dev) as a peer of ikd's benchmark: the chain between
//! two links of a URDF built the way `kdl_parser` builds it, and KDL's own solvers on it:
//! `ChainIkSolverVel_wdls::CartToJnt` (Jacobian, Householder SVD, damped step),
//! `ChainJntToJacSolver` and `ChainFkSolverPos_recursive`, called through a small C++ shim
//! (`shim/kdl_shim.cpp`).
//!
//! The shim is compiled only where KDL is installed (`build.rs`); elsewhere [`Kdl::new`]
//! returns [`KdlError::Absent`], so the workspace builds everywhere and the benchmark says
//! why the peer is missing. Only the benchmark depends on this crate, behind its `kdl`
//! feature: the `ikd` binary links no C++ unless built with that feature.

mod chain;
#[cfg(kdl)]
mod ffi;

pub use chain::{chain_segments, Segment, SegmentKind};

/// Why the peer is not there or refused its input.
#[derive(Debug, thiserror::Error)]
pub enum KdlError {
    #[error("Orocos KDL was not installed when ikd-kdl was built (Debian: apt-get install liborocos-kdl-dev)")]
    Absent,
    #[error("{0}")]
    Chain(String),
    #[error("KDL refused the chain")]
    Refused,
    #[error("KDL returned error code {0}")]
    Code(i32),
}

/// Whether this build has the KDL peer.
pub const AVAILABLE: bool = cfg!(kdl);

/// A KDL chain with its solvers, each made once (no allocation per call in the shim).
pub struct Kdl {
    #[cfg(kdl)]
    handle: ffi::Handle,
    joints: usize,
}

/// `ChainIkSolverVel_wdls` reports a converged SVD whose pseudo-inverse is singular with
/// this code: a successful, damped step.
#[cfg(kdl)]
const CONVERGED_PINV_SINGULAR: i32 = 100;

impl Kdl {
    /// KDL's chain of `segments`, its wdls solver set up with singular-value threshold `eps`
    /// and damping `lambda` (KDL damps the singular values below `eps` with
    /// λ·√(1 − (σ₆/eps)²), σ₆ the sixth largest).
    pub fn new(segments: &[Segment], eps: f64, lambda: f64) -> Result<Self, KdlError> {
        let joints = segments
            .iter()
            .filter(|s| s.kind != SegmentKind::Fixed)
            .count();
        #[cfg(kdl)]
        {
            let handle = ffi::Handle::new(segments, eps, lambda).ok_or(KdlError::Refused)?;
            Ok(Self { handle, joints })
        }
        #[cfg(not(kdl))]
        {
            let _ = (joints, eps, lambda);
            Err(KdlError::Absent)
        }
    }

    /// The number of joint variables.
    pub fn joints(&self) -> usize {
        self.joints
    }

    /// `CartToJnt(q, twist)`: the joint rates for the twist (v, ω) in base axes about the tip,
    /// into `qdot`.
    pub fn cart_to_jnt(
        &mut self,
        q: &[f64],
        twist: &[f64; 6],
        qdot: &mut [f64],
    ) -> Result<(), KdlError> {
        self.check_lengths(q, qdot.len(), self.joints)?;
        #[cfg(kdl)]
        {
            match self.handle.cart_to_jnt(q, twist, qdot) {
                0 | CONVERGED_PINV_SINGULAR => Ok(()),
                code => Err(KdlError::Code(code)),
            }
        }
        #[cfg(not(kdl))]
        {
            let _ = twist;
            Err(KdlError::Absent)
        }
    }

    /// The 6×n Jacobian at `q` (rows v then ω, base axes, tip origin), column-major.
    pub fn jacobian(&mut self, q: &[f64], out: &mut [f64]) -> Result<(), KdlError> {
        self.check_lengths(q, out.len(), 6 * self.joints)?;
        #[cfg(kdl)]
        {
            code(self.handle.jacobian(q, out))
        }
        #[cfg(not(kdl))]
        Err(KdlError::Absent)
    }

    /// The tip's frame at `q`: position, then the rotation row-major.
    pub fn tip(&mut self, q: &[f64]) -> Result<[f64; 12], KdlError> {
        self.check_lengths(q, 12, 12)?;
        #[cfg(kdl)]
        {
            let mut frame = [0.0; 12];
            code(self.handle.tip(q, &mut frame))?;
            Ok(frame)
        }
        #[cfg(not(kdl))]
        Err(KdlError::Absent)
    }

    /// The shim reads n positions and writes exactly `expected` values: other lengths are
    /// refused before it is called.
    fn check_lengths(&self, q: &[f64], out: usize, expected: usize) -> Result<(), KdlError> {
        if q.len() == self.joints && out == expected {
            Ok(())
        } else {
            Err(KdlError::Chain(format!(
                "KDL's chain has {} joints, given {} positions and room for {out} values of {expected}",
                self.joints,
                q.len()
            )))
        }
    }
}

#[cfg(kdl)]
fn code(code: i32) -> Result<(), KdlError> {
    if code == 0 {
        Ok(())
    } else {
        Err(KdlError::Code(code))
    }
}
