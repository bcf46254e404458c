//! The payloads of a step: what a client writes on its request board and the server on its
//! reply board (see [`crate::Boards`]).

use crate::{MAX_JOINTS, MAX_TASK_ROWS};
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

/// Capacity of `StepResponse::detail`, NUL terminator included.
pub const DETAIL_LEN: usize = 96;

/// One weighted DLS step to compute. Entries beyond `n_joints` / `n_rows` and value fields
/// whose `overrides` bit is clear are ignored; write zeros there.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("ikd_step_request_v4")]
pub struct StepRequest {
    /// [`crate::PROTOCOL_VERSION`].
    pub version: u32,
    /// n, the number of entries of `q` used; must equal the instance's joint count.
    pub n_joints: u32,
    /// m, the number of entries of `dx` used; must equal the instance's task size.
    pub n_rows: u32,
    /// [`crate::codes::mode`]; 0 = the profile's mode.
    pub mode: u32,
    /// Chosen by the client, echoed in the response to pair it with its request.
    pub seq: u64,
    /// With `wake` = TAGGED, names the listener to notify (see [`crate::listener_name`]).
    pub reply_tag: u64,
    /// [`crate::codes::wake`].
    pub wake: u32,
    /// [`crate::codes::overrides`] bits: which value fields below are used.
    pub overrides: u32,
    /// With the WEIGHTED bit: bit r set = the weight of task row r follows the region law.
    pub weighted_mask: u32,
    pub _pad0: u32,
    /// Control period δt in seconds; 0 = the profile's period (1 / rate).
    pub dt: f64,
    pub lambda: f64,
    pub lambda_max: f64,
    pub epsilon: f64,
    pub w_min: f64,
    pub weights: [f64; MAX_TASK_ROWS],
    /// Requested task increment δx = ẋ δt, in the instance's task components.
    pub dx: [f64; MAX_TASK_ROWS],
    /// Current joint positions.
    pub q: [f64; MAX_JOINTS],
    /// With the JOINT_WEIGHTS bit: how readily each joint moves (> 0).
    pub joint_weights: [f64; MAX_JOINTS],
    /// With the POSTURE bit: the posture q_rest the null space pulls towards.
    pub posture: [f64; MAX_JOINTS],
    /// With the LIMIT_AVOIDANCE bit: the gain (1/s, ≥ 0) of null-space limit avoidance.
    pub limit_avoidance: f64,
    /// With the POSTURE bit: the gain (1/s, ≥ 0) of the pull towards `posture`.
    pub posture_gain: f64,
}

/// The result of one step: every field of the solver's step report, plus status and timing.
/// When `status` is not OK only `version`, `status`, `seq`, `solve_ns`, `instance_seq` and
/// `detail` are meaningful and the rest is zero.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("ikd_step_response_v4")]
pub struct StepResponse {
    /// The server's [`crate::PROTOCOL_VERSION`].
    pub version: u32,
    /// [`crate::codes::status`].
    pub status: u32,
    /// The request's `seq`.
    pub seq: u64,
    /// Time the server spent computing this response (checks and solve), in ns.
    pub solve_ns: u64,
    /// How many requests this instance handled before this one. The solver warm-starts from
    /// the instance's previous step, so results depend on this order: clients sharing an
    /// instance interleave here (give each arm its own instance).
    pub instance_seq: u64,
    /// n and m of the instance.
    pub n_joints: u32,
    pub n_rows: u32,
    /// [`crate::codes::flags`].
    pub flags: u32,
    /// Bit j set = joint j was clipped to its range.
    pub clipped_joints: u32,
    /// The damping λ used.
    pub lambda: f64,
    /// The estimate σ̂ of the smallest singular value.
    pub sigma_hat: f64,
    /// σ̃₁ / σ̃ₖ (+∞ when σ̃ₖ = 0).
    pub condition_number: f64,
    /// Factor applied to δq for the speed limits (1 = none).
    pub velocity_scale: f64,
    /// The joint increment δq (n entries).
    pub dq: [f64; MAX_JOINTS],
    /// Singular values of W J, largest first (min(m, n) entries).
    pub singular_values: [f64; MAX_TASK_ROWS],
    /// The diagonal of W used (m entries).
    pub weights: [f64; MAX_TASK_ROWS],
    /// J δq (m entries).
    pub achieved_dx: [f64; MAX_TASK_ROWS],
    /// δx − J δq (m entries).
    pub task_error: [f64; MAX_TASK_ROWS],
    /// Output singular vector of the smallest singular value (m entries).
    pub degenerate_direction: [f64; MAX_TASK_ROWS],
    /// δq's task part and null-space part before the range clip (n entries each):
    /// dq = dq_task + dq_null unless the CLIPPED flag is set.
    pub dq_task: [f64; MAX_JOINTS],
    pub dq_null: [f64; MAX_JOINTS],
    /// The joint weights used (n entries; 1 without any).
    pub joint_weights: [f64; MAX_JOINTS],
    /// Why the request was refused: UTF-8, NUL-terminated, empty when OK.
    pub detail: [u8; DETAIL_LEN],
}

impl StepRequest {
    /// All fields zero (version 0: set it before sending).
    pub const fn zeroed() -> Self {
        Self {
            version: 0,
            n_joints: 0,
            n_rows: 0,
            mode: 0,
            seq: 0,
            reply_tag: 0,
            wake: 0,
            overrides: 0,
            weighted_mask: 0,
            _pad0: 0,
            dt: 0.0,
            lambda: 0.0,
            lambda_max: 0.0,
            epsilon: 0.0,
            w_min: 0.0,
            weights: [0.0; MAX_TASK_ROWS],
            dx: [0.0; MAX_TASK_ROWS],
            q: [0.0; MAX_JOINTS],
            joint_weights: [0.0; MAX_JOINTS],
            posture: [0.0; MAX_JOINTS],
            limit_avoidance: 0.0,
            posture_gain: 0.0,
        }
    }
}

impl StepResponse {
    /// All fields zero.
    pub const fn zeroed() -> Self {
        Self {
            version: 0,
            status: 0,
            seq: 0,
            solve_ns: 0,
            instance_seq: 0,
            n_joints: 0,
            n_rows: 0,
            flags: 0,
            clipped_joints: 0,
            lambda: 0.0,
            sigma_hat: 0.0,
            condition_number: 0.0,
            velocity_scale: 0.0,
            dq: [0.0; MAX_JOINTS],
            singular_values: [0.0; MAX_TASK_ROWS],
            weights: [0.0; MAX_TASK_ROWS],
            achieved_dx: [0.0; MAX_TASK_ROWS],
            task_error: [0.0; MAX_TASK_ROWS],
            degenerate_direction: [0.0; MAX_TASK_ROWS],
            dq_task: [0.0; MAX_JOINTS],
            dq_null: [0.0; MAX_JOINTS],
            joint_weights: [0.0; MAX_JOINTS],
            detail: [0; DETAIL_LEN],
        }
    }

    /// `detail` up to its NUL (lossy on invalid UTF-8).
    pub fn detail_str(&self) -> std::borrow::Cow<'_, str> {
        crate::text::until_nul(&self.detail)
    }
}

// iceoryx2 default-initialises payloads it loans (`loan()`), hence Default = zeroed.
impl Default for StepRequest {
    fn default() -> Self {
        Self::zeroed()
    }
}

impl Default for StepResponse {
    fn default() -> Self {
        Self::zeroed()
    }
}
