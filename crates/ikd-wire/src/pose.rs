//! The payloads of an instance's pose service (`ikd/<instance>/pose`): joint positions that
//! bring the tip to a target pose, solved on the server's pose workers (milliseconds, never
//! on the thread that serves the steps).
//!
//! Pose solves travel over request-response, not on blackboards: requests of many clients
//! wait in the server port's bounded buffer while the workers are busy (a board holds only
//! its latest value), a client needs no attach or boards of its own to ask, and the
//! exchange's allocations (iceoryx2 0.10 allocates on both sides, upstream issue #101) cost
//! microseconds against a solve's milliseconds, on the pose threads only.

use crate::step::DETAIL_LEN;
use crate::MAX_JOINTS;
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use std::borrow::Cow;

/// One pose to solve for. Every option is explicit (a client library fills in the defaults);
/// seed entries beyond `n_joints` are ignored (write zeros).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("ikd_pose_request_v4")]
pub struct PoseRequest {
    /// [`crate::PROTOCOL_VERSION`].
    pub version: u32,
    /// Entries of `seed` used: the instance's joint count, or 0 to start from the middle of
    /// the joint ranges.
    pub n_joints: u32,
    /// Chosen by the client, echoed in the response.
    pub seq: u64,
    /// With `wake` = TAGGED, names the listener to notify (see [`crate::listener_name`]).
    pub reply_tag: u64,
    /// [`crate::codes::wake`].
    pub wake: u32,
    /// Most iterations of one attempt (≥ 1).
    pub max_iterations: u32,
    /// Most restarts (from the solver's seed table, then random joint positions) after the
    /// seed's attempt (`u32::MAX`: as
    /// many as the time budget allows).
    pub max_restarts: u32,
    pub _pad0: u32,
    /// The time budget in ms (> 0), capped by the server's maximum (`ikd serve --pose-max-ms`).
    pub timeout_ms: f64,
    /// Largest position error (m) and rotation error (rad) of a converged solution (> 0).
    pub tolerance: f64,
    /// Target tip position in the base frame (m).
    pub position: [f64; 3],
    /// Target tip rotation in the base frame, row-major (a rotation matrix within 1e-5).
    pub rotation: [f64; 9],
    /// Joint positions to start from (`n_joints` used), within the ranges.
    pub seed: [f64; MAX_JOINTS],
}

/// The answer to a pose request. When `status` is not OK only `version`, `status`, `seq`,
/// `solve_ns` and `detail` are meaningful and the rest is zero.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("ikd_pose_response_v4")]
pub struct PoseResponse {
    /// The server's [`crate::PROTOCOL_VERSION`].
    pub version: u32,
    /// [`crate::codes::status`]: OK (solved, converged or not: see `stop`), a refusal, or BUSY.
    pub status: u32,
    /// The request's `seq`.
    pub seq: u64,
    /// Time the server spent on the request (checks and solve, not its wait in the queue), ns.
    pub solve_ns: u64,
    /// n, the entries of `q` used.
    pub n_joints: u32,
    /// [`crate::codes::stop`]: why the solve ended.
    pub stop: u32,
    /// 1 when `stop` is CONVERGED (the errors are within the tolerance), else 0.
    pub converged: u32,
    /// Iterations (evaluations of FK and J) over all attempts.
    pub iterations: u32,
    /// Attempts after the seed's.
    pub restarts: u32,
    pub _pad0: u32,
    /// Position error of `q` (m).
    pub position_error: f64,
    /// Rotation error of `q` (rad).
    pub rotation_error: f64,
    /// The solution, or when not converged the best joint positions found (within the ranges).
    pub q: [f64; MAX_JOINTS],
    /// Why the request was refused: UTF-8, NUL-terminated, empty when OK.
    pub detail: [u8; DETAIL_LEN],
}

impl PoseRequest {
    /// All fields zero (version 0: set it before sending).
    pub const fn zeroed() -> Self {
        Self {
            version: 0,
            n_joints: 0,
            seq: 0,
            reply_tag: 0,
            wake: 0,
            max_iterations: 0,
            max_restarts: 0,
            _pad0: 0,
            timeout_ms: 0.0,
            tolerance: 0.0,
            position: [0.0; 3],
            rotation: [0.0; 9],
            seed: [0.0; MAX_JOINTS],
        }
    }
}

impl PoseResponse {
    /// All fields zero.
    pub const fn zeroed() -> Self {
        Self {
            version: 0,
            status: 0,
            seq: 0,
            solve_ns: 0,
            n_joints: 0,
            stop: 0,
            converged: 0,
            iterations: 0,
            restarts: 0,
            _pad0: 0,
            position_error: 0.0,
            rotation_error: 0.0,
            q: [0.0; MAX_JOINTS],
            detail: [0; DETAIL_LEN],
        }
    }

    /// `detail` up to its NUL (lossy on invalid UTF-8).
    pub fn detail_str(&self) -> Cow<'_, str> {
        crate::text::until_nul(&self.detail)
    }
}

// iceoryx2 default-initialises payloads it loans, hence Default = zeroed.
impl Default for PoseRequest {
    fn default() -> Self {
        Self::zeroed()
    }
}

impl Default for PoseResponse {
    fn default() -> Self {
        Self::zeroed()
    }
}
