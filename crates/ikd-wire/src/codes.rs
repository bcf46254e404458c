//! The numeric codes carried in `u32`/`u8` fields. Plain constants rather than Rust enums: a
//! foreign client may write any number, and the server must be able to read (and refuse) it.

/// `StepResponse::status` / `PoseResponse::status` / `AttachResponse::status` /
/// `DiscoveryResponse::status`.
pub mod status {
    /// The step was computed; every result field is valid.
    pub const OK: u32 = 0;
    /// `version` is not [`crate::PROTOCOL_VERSION`].
    pub const BAD_VERSION: u32 = 1;
    /// `n_joints` is not the instance's joint count.
    pub const WRONG_JOINT_COUNT: u32 = 2;
    /// `n_rows` is not the instance's task size.
    pub const WRONG_TASK_SIZE: u32 = 3;
    /// A used number (q, dx, dt or a flagged override) is NaN or infinite.
    pub const NON_FINITE: u32 = 4;
    /// A setting is out of its domain (dt < 0, λ < 0, ε ≤ 0, weight ≤ 0, w_min ∉ (0, 1],
    /// conflicting or unknown override bits, a weighted bit beyond the task).
    pub const INVALID_SETTING: u32 = 5;
    /// A joint position is outside its range.
    pub const OUT_OF_RANGE: u32 = 6;
    /// `mode` is not one of [`super::mode`].
    pub const UNKNOWN_MODE: u32 = 7;
    /// The solver failed on valid input (e.g. a non-converging SVD); `detail` says why.
    pub const INTERNAL: u32 = 8;
    /// (Attach) the instance already serves as many clients as it allows
    /// (`ikd serve --max-clients`).
    pub const TOO_MANY_CLIENTS: u32 = 9;
    /// (Attach) the server could not open the client's boards (missing, or created with
    /// another layout or other limits); `detail` says why.
    pub const NO_BOARDS: u32 = 10;
    /// (Pose) the server's pose queue is full: nothing was solved; ask again later.
    pub const BUSY: u32 = 11;

    /// Every status with its name, in code order.
    pub const ALL: [(u32, &str); 12] = [
        (OK, "ok"),
        (BAD_VERSION, "bad_version"),
        (WRONG_JOINT_COUNT, "wrong_joint_count"),
        (WRONG_TASK_SIZE, "wrong_task_size"),
        (NON_FINITE, "non_finite"),
        (INVALID_SETTING, "invalid_setting"),
        (OUT_OF_RANGE, "out_of_range"),
        (UNKNOWN_MODE, "unknown_mode"),
        (INTERNAL, "internal"),
        (TOO_MANY_CLIENTS, "too_many_clients"),
        (NO_BOARDS, "no_boards"),
        (BUSY, "busy"),
    ];

    /// The name of a status code (`"unknown"` for a code this version does not define).
    pub fn name(code: u32) -> &'static str {
        ALL.iter()
            .find(|(c, _)| *c == code)
            .map_or("unknown", |(_, n)| n)
    }
}

/// `PoseResponse::stop`: why a pose solve ended (0 when the request was refused).
pub mod stop {
    /// The position and rotation errors are within the tolerance.
    pub const CONVERGED: u32 = 1;
    /// The time budget was spent; `q` is the best found.
    pub const TIMED_OUT: u32 = 2;
    /// Every allowed restart was tried; `q` is the best found.
    pub const OUT_OF_RESTARTS: u32 = 3;

    /// Every stop reason with its name, in code order.
    pub const ALL: [(u32, &str); 3] = [
        (CONVERGED, "converged"),
        (TIMED_OUT, "timed_out"),
        (OUT_OF_RESTARTS, "out_of_restarts"),
    ];

    /// The name of a stop code (`"unknown"` for a code this version does not define).
    pub fn name(code: u32) -> &'static str {
        ALL.iter()
            .find(|(c, _)| *c == code)
            .map_or("unknown", |(_, n)| n)
    }
}

/// `StepRequest::mode`.
pub mod mode {
    /// The instance profile's mode.
    pub const DEFAULT: u32 = 0;
    /// Moore–Penrose pseudo-inverse.
    pub const PINV: u32 = 1;
    /// Damped least squares, W = I.
    pub const DLS: u32 = 2;
    /// Weighted damped least squares.
    pub const WDLS: u32 = 3;
}

/// Bits of `StepRequest::overrides`: which override value fields are used. A clear bit keeps
/// the profile default and its value field is ignored.
pub mod overrides {
    /// Fixed damping `lambda` (excludes `LAMBDA_MAX`).
    pub const LAMBDA: u32 = 1 << 0;
    /// Singular-region damping with `lambda_max`.
    pub const LAMBDA_MAX: u32 = 1 << 1;
    /// Size of the singular region `epsilon`.
    pub const EPSILON: u32 = 1 << 2;
    /// Region weighting with `w_min` (excludes `WEIGHTS`).
    pub const W_MIN: u32 = 1 << 3;
    /// Fixed task weights `weights[..n_rows]` (excludes `W_MIN` and `WEIGHTED`).
    pub const WEIGHTS: u32 = 1 << 4;
    /// Task rows whose weight follows the region law: `weighted_mask` (bit r = row r).
    pub const WEIGHTED: u32 = 1 << 5;
    /// Joint weights `joint_weights[..n_joints]` (how readily each joint moves).
    pub const JOINT_WEIGHTS: u32 = 1 << 6;
    /// Null-space limit avoidance with gain `limit_avoidance` (0 turns the profile's off).
    pub const LIMIT_AVOIDANCE: u32 = 1 << 7;
    /// Null-space pull towards `posture[..n_joints]` with gain `posture_gain`.
    pub const POSTURE: u32 = 1 << 8;
    /// Every bit this version defines; any other bit is refused.
    pub const ALL: u32 = LAMBDA
        | LAMBDA_MAX
        | EPSILON
        | W_MIN
        | WEIGHTS
        | WEIGHTED
        | JOINT_WEIGHTS
        | LIMIT_AVOIDANCE
        | POSTURE;
}

/// Bits of `StepResponse::flags`.
pub mod flags {
    /// σ̂ < ε: the step used the singular-region policy.
    pub const IN_REGION: u32 = 1 << 0;
    /// δq was scaled down to the joints' speed limits (`velocity_scale` < 1).
    pub const SCALED: u32 = 1 << 1;
    /// δq was clipped to keep q + δq in range (`clipped_joints` says which).
    pub const CLIPPED: u32 = 1 << 2;
}

/// `StepRequest::wake` / `PoseRequest::wake` / `AttachRequest::wake` /
/// `DiscoveryRequest::wake`: how the server tells a waiting client that its response is ready.
pub mod wake {
    /// No notification: the client polls its reply board (or pending response).
    pub const NONE: u32 = 0;
    /// Notify only the response-ready listener named [`crate::listener_name`]`(reply_tag)`.
    pub const TAGGED: u32 = 1;
    /// Notify every response-ready listener of the service (for bindings that cannot name a
    /// listener: every other waiting client then wakes spuriously).
    pub const BROADCAST: u32 = 2;
    /// Every wake code; the server refuses any other (status `invalid_setting`).
    pub const ALL: [u32; 3] = [NONE, TAGGED, BROADCAST];
}

/// `InstanceInfo::task`: one byte per task row, `1 + axis + 3·motion + 6·frame` with axis
/// x/y/z = 0/1/2, motion linear/angular = 0/1, frame base/tool = 0/1; 0 marks an unused row.
pub mod task {
    /// The label of each code, indexed by the code (index 0: unused row).
    pub const LABELS: [&str; 13] = [
        "",
        "lin x base",
        "lin y base",
        "lin z base",
        "ang x base",
        "ang y base",
        "ang z base",
        "lin x tool",
        "lin y tool",
        "lin z tool",
        "ang x tool",
        "ang y tool",
        "ang z tool",
    ];

    /// The label of a code, `None` for 0 or a code this version does not define.
    pub fn label(code: u8) -> Option<&'static str> {
        LABELS
            .get(usize::from(code))
            .copied()
            .filter(|l| !l.is_empty())
    }
}
