//! The wire's numeric codes under C names. cbindgen cannot follow a constant defined as
//! another crate's constant, so the values are written out here and a test holds each to the
//! wire's.

/// Capacities of the payloads' arrays: joints, task rows, the `detail` text of a refusal
/// (NUL included), the name fields of `ikd_instance_info` and its joint names.
pub const IKD_MAX_JOINTS: usize = 16;
pub const IKD_MAX_TASK_ROWS: usize = 6;
pub const IKD_DETAIL_LEN: usize = 96;
pub const IKD_NAME_LEN: usize = 32;
pub const IKD_JOINT_NAME_LEN: usize = 64;
// The arrays of the header are sized with these names: they must be the wire's sizes.
const _: () = assert!(
    IKD_MAX_JOINTS == ikd_wire::MAX_JOINTS
        && IKD_MAX_TASK_ROWS == ikd_wire::MAX_TASK_ROWS
        && IKD_DETAIL_LEN == ikd_wire::DETAIL_LEN
        && IKD_NAME_LEN == ikd_wire::NAME_LEN
        && IKD_JOINT_NAME_LEN == ikd_wire::JOINT_NAME_LEN
);

/// `ikd_options::wait`: poll `spin_us`, then sleep on the response-ready event (the default).
pub const IKD_WAIT_HYBRID: u32 = 0;
/// `ikd_options::wait`: poll until the answer arrives (lowest latency, burns a core).
pub const IKD_WAIT_SPIN: u32 = 1;
/// `ikd_options::wait`: sleep on the response-ready event at once (no CPU while waiting).
pub const IKD_WAIT_EVENT: u32 = 2;

/// `ikd_step_request::mode`: the profile's mode, pseudo-inverse, DLS, weighted DLS.
pub const IKD_MODE_DEFAULT: u32 = 0;
pub const IKD_MODE_PINV: u32 = 1;
pub const IKD_MODE_DLS: u32 = 2;
pub const IKD_MODE_WDLS: u32 = 3;

/// `ikd_step_request::overrides` bits (docs/protocol.md, "Overrides"): fixed damping
/// `lambda` (excludes `LAMBDA_MAX`).
pub const IKD_OVERRIDE_LAMBDA: u32 = 1;
/// Singular-region damping with `lambda_max`.
pub const IKD_OVERRIDE_LAMBDA_MAX: u32 = 1 << 1;
/// Size of the singular region, `epsilon`.
pub const IKD_OVERRIDE_EPSILON: u32 = 1 << 2;
/// Region weighting with `w_min` (excludes `WEIGHTS`).
pub const IKD_OVERRIDE_W_MIN: u32 = 1 << 3;
/// Fixed task weights `weights[..n_rows]` (excludes `W_MIN` and `WEIGHTED`).
pub const IKD_OVERRIDE_WEIGHTS: u32 = 1 << 4;
/// The task rows whose weight follows the region law: `weighted_mask`.
pub const IKD_OVERRIDE_WEIGHTED: u32 = 1 << 5;
/// Joint weights `joint_weights[..n_joints]`.
pub const IKD_OVERRIDE_JOINT_WEIGHTS: u32 = 1 << 6;
/// Null-space limit avoidance with gain `limit_avoidance` (0 turns the profile's off).
pub const IKD_OVERRIDE_LIMIT_AVOIDANCE: u32 = 1 << 7;
/// Null-space pull towards `posture[..n_joints]` with gain `posture_gain`.
pub const IKD_OVERRIDE_POSTURE: u32 = 1 << 8;

/// `ikd_step_response::flags`: σ̂ < ε, the step used the singular-region policy.
pub const IKD_FLAG_IN_REGION: u32 = 1;
/// δq was scaled down to the joints' speed limits (`velocity_scale` < 1).
pub const IKD_FLAG_SCALED: u32 = 1 << 1;
/// δq was clipped to keep q + δq in range (`clipped_joints` says which).
pub const IKD_FLAG_CLIPPED: u32 = 1 << 2;

/// `ikd_pose_response::stop`: converged, time budget spent, restarts used up.
pub const IKD_STOP_CONVERGED: u32 = 1;
pub const IKD_STOP_TIMED_OUT: u32 = 2;
pub const IKD_STOP_OUT_OF_RESTARTS: u32 = 3;

#[cfg(test)]
mod tests {
    use super::*;
    use ikd_wire::codes::{flags, mode, overrides, stop};

    #[test]
    fn the_c_codes_are_the_wire_codes() {
        let pairs = [
            (IKD_MODE_DEFAULT, mode::DEFAULT),
            (IKD_MODE_PINV, mode::PINV),
            (IKD_MODE_DLS, mode::DLS),
            (IKD_MODE_WDLS, mode::WDLS),
            (IKD_OVERRIDE_LAMBDA, overrides::LAMBDA),
            (IKD_OVERRIDE_LAMBDA_MAX, overrides::LAMBDA_MAX),
            (IKD_OVERRIDE_EPSILON, overrides::EPSILON),
            (IKD_OVERRIDE_W_MIN, overrides::W_MIN),
            (IKD_OVERRIDE_WEIGHTS, overrides::WEIGHTS),
            (IKD_OVERRIDE_WEIGHTED, overrides::WEIGHTED),
            (IKD_OVERRIDE_JOINT_WEIGHTS, overrides::JOINT_WEIGHTS),
            (IKD_OVERRIDE_LIMIT_AVOIDANCE, overrides::LIMIT_AVOIDANCE),
            (IKD_OVERRIDE_POSTURE, overrides::POSTURE),
            (IKD_FLAG_IN_REGION, flags::IN_REGION),
            (IKD_FLAG_SCALED, flags::SCALED),
            (IKD_FLAG_CLIPPED, flags::CLIPPED),
            (IKD_STOP_CONVERGED, stop::CONVERGED),
            (IKD_STOP_TIMED_OUT, stop::TIMED_OUT),
            (IKD_STOP_OUT_OF_RESTARTS, stop::OUT_OF_RESTARTS),
        ];
        for (i, (ours, wire)) in pairs.into_iter().enumerate() {
            assert_eq!(ours, wire, "pair {i}");
        }
        let every_override = pairs[4..13].iter().fold(0, |all, (bit, _)| all | bit);
        assert_eq!(
            every_override,
            overrides::ALL,
            "every override bit has a C name"
        );
    }
}
