//! Reading a wire request for an instance, and the wire status of every refusal.
//!
//! Only what is wire-specific is checked here: the version, the wake and mode codes, `n_joints` and
//! `n_rows` (which size the request's arrays), the override bits and the weighted mask. Every
//! number is the solver's to check ([`Solver::resolve`]); its errors are plain data, so a
//! refusal costs no allocation either way, and [`solve_status`] maps them to wire statuses.
//! The order of the checks, and so which status a request with several faults gets, is part
//! of the protocol (`docs/protocol.md`): the checks here, then the solver's.

use ikd_codec::{decode_mode, decode_overrides, UnknownMode};
use ikd_solver::{Overrides, SolveError, Solver};
use ikd_wire::codes::{overrides as bit, status, wake};
use ikd_wire::{PoseRequest, StepRequest, MAX_JOINTS, PROTOCOL_VERSION};
use std::fmt;

/// Why a request was refused.
#[derive(Debug, Clone, PartialEq)]
pub enum Refusal {
    BadVersion(u32),
    UnknownWake(u32),
    UnknownMode(u32),
    WrongJointCount {
        expected: usize,
        got: u32,
    },
    WrongTaskSize {
        expected: usize,
        got: u32,
    },
    UnknownOverrideBits(u32),
    WeightedBeyondTask {
        mask: u32,
        rows: usize,
    },
    /// The solver refused the request's numbers (or failed on them).
    Solver(SolveError),
}

/// A request that passed the wire checks: what the solver needs besides q and dx.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Checked {
    /// The request's dt, or the profile's period for dt = 0.
    pub dt: f64,
    pub overrides: Overrides,
}

/// The wire status of a solver error.
pub fn solve_status(e: &SolveError) -> u32 {
    match e {
        SolveError::WrongJointCount { .. } => status::WRONG_JOINT_COUNT,
        SolveError::WrongTaskSize { .. } => status::WRONG_TASK_SIZE,
        SolveError::NonFinite { .. } | SolveError::Overflow { .. } => status::NON_FINITE,
        SolveError::InvalidSetting { .. }
        | SolveError::Conflict { .. }
        | SolveError::NotARotation { .. } => status::INVALID_SETTING,
        SolveError::OutOfRange { .. } => status::OUT_OF_RANGE,
        SolveError::UnknownMode(_)
        | SolveError::TooManyJoints(_)
        | SolveError::LimitCount { .. }
        | SolveError::SvdFailed => status::INTERNAL,
    }
}

impl Refusal {
    /// The wire status of this refusal.
    pub fn status(&self) -> u32 {
        match self {
            Refusal::BadVersion(_) => status::BAD_VERSION,
            Refusal::UnknownMode(_) => status::UNKNOWN_MODE,
            Refusal::WrongJointCount { .. } => status::WRONG_JOINT_COUNT,
            Refusal::WrongTaskSize { .. } => status::WRONG_TASK_SIZE,
            Refusal::UnknownWake(_)
            | Refusal::UnknownOverrideBits(_)
            | Refusal::WeightedBeyondTask { .. } => status::INVALID_SETTING,
            Refusal::Solver(e) => solve_status(e),
        }
    }
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Refusal::BadVersion(v) => write!(
                f,
                "request version {v}, this server speaks version {PROTOCOL_VERSION}"
            ),
            Refusal::UnknownWake(w) => {
                write!(f, "wake {w} is not 0 (none), 1 (tagged) or 2 (broadcast)")
            }
            Refusal::UnknownMode(m) => write!(
                f,
                "mode {m} is not 0 (default), 1 (pinv), 2 (dls) or 3 (wdls)"
            ),
            Refusal::WrongJointCount { expected, got } => {
                write!(f, "n_joints is {got}, this instance has {expected} joints")
            }
            Refusal::WrongTaskSize { expected, got } => write!(
                f,
                "n_rows is {got}, this instance's task has {expected} rows"
            ),
            Refusal::UnknownOverrideBits(bits) => {
                write!(f, "override bits {bits:#x} are not defined")
            }
            Refusal::WeightedBeyondTask { mask, rows } => write!(
                f,
                "weighted_mask {mask:#x} names rows beyond the task's {rows}"
            ),
            Refusal::Solver(e) => write!(f, "{e}"),
        }
    }
}

impl From<SolveError> for Refusal {
    fn from(e: SolveError) -> Self {
        Refusal::Solver(e)
    }
}

/// Checks the wire-specific part of `req` for `solver` (whose default period is
/// `default_dt`), in protocol order: version, wake, mode, joint count, task size, override
/// bits, weighted mask. The numbers are left to [`Solver::resolve`].
pub fn check(req: &StepRequest, solver: &Solver, default_dt: f64) -> Result<Checked, Refusal> {
    if req.version != PROTOCOL_VERSION {
        return Err(Refusal::BadVersion(req.version));
    }
    if !wake::ALL.contains(&req.wake) {
        return Err(Refusal::UnknownWake(req.wake));
    }
    let mode = decode_mode(req.mode).map_err(|UnknownMode(code)| Refusal::UnknownMode(code))?;
    // The instance's counts are within the wire arrays' capacity (MAX_JOINTS, MAX_TASK_ROWS),
    // so equal counts also make `req.q[..n]` and `req.dx[..m]` valid.
    let (n, m) = (solver.joints(), solver.rows());
    if req.n_joints as usize != n {
        return Err(Refusal::WrongJointCount {
            expected: n,
            got: req.n_joints,
        });
    }
    if req.n_rows as usize != m {
        return Err(Refusal::WrongTaskSize {
            expected: m,
            got: req.n_rows,
        });
    }
    if req.overrides & !bit::ALL != 0 {
        return Err(Refusal::UnknownOverrideBits(req.overrides & !bit::ALL));
    }
    if req.overrides & bit::WEIGHTED != 0 && req.weighted_mask >> m != 0 {
        return Err(Refusal::WeightedBeyondTask {
            mask: req.weighted_mask,
            rows: m,
        });
    }
    Ok(Checked {
        // 0 asks for the profile's period; a negative or non-finite dt goes on to the solver,
        // which refuses it.
        dt: if req.dt == 0.0 { default_dt } else { req.dt },
        overrides: decode_overrides(req, mode, m, n),
    })
}

/// Checks the wire-specific part of a pose request for `solver`, in protocol order: version,
/// wake, seed length (`n_joints`, 0 for no seed), time budget (`timeout_ms`, which becomes a
/// `Duration`). The rest is the solver's ([`Solver::check_pose`]).
pub fn check_pose(req: &PoseRequest, solver: &Solver) -> Result<(), Refusal> {
    if req.version != PROTOCOL_VERSION {
        return Err(Refusal::BadVersion(req.version));
    }
    if !wake::ALL.contains(&req.wake) {
        return Err(Refusal::UnknownWake(req.wake));
    }
    // Within the wire's capacity too, so that `req.seed[..n_joints]` is valid.
    if req.n_joints != 0 && req.n_joints as usize != solver.joints() {
        debug_assert!(solver.joints() <= MAX_JOINTS);
        return Err(Refusal::WrongJointCount {
            expected: solver.joints(),
            got: req.n_joints,
        });
    }
    if !req.timeout_ms.is_finite() {
        return Err(Refusal::Solver(SolveError::NonFinite {
            what: "timeout_ms",
            index: None,
            value: req.timeout_ms,
        }));
    }
    if req.timeout_ms <= 0.0 {
        return Err(Refusal::Solver(SolveError::InvalidSetting {
            setting: "timeout_ms",
            index: None,
            value: req.timeout_ms,
            rule: "> 0",
        }));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use ikd_solver::{Mode, MAX_TASK_ROWS};

    #[test]
    fn overrides_survive_the_wire() {
        let robot = crate::tr400();
        let mut weights = [1.0; MAX_TASK_ROWS];
        weights[..5].copy_from_slice(&[1.0, 0.5, 1.0, 2.0, 1.0]);
        let cases = [
            Overrides::default(),
            Overrides {
                mode: Some(Mode::Dls),
                lambda: Some(0.1),
                epsilon: Some(0.3),
                ..Default::default()
            },
            Overrides {
                mode: Some(Mode::Wdls),
                weights: Some(weights),
                ..Default::default()
            },
            Overrides {
                lambda_max: Some(0.2),
                w_min: Some(0.1),
                weighted: Some([false, true, false, false, false, false]),
                ..Default::default()
            },
        ];
        for o in cases {
            let mut req = StepRequest::zeroed();
            req.version = PROTOCOL_VERSION;
            req.n_joints = 5;
            req.n_rows = 5;
            req.q[4] = 1.0;
            ikd_codec::encode_overrides(&o, &mut req);
            let checked = check(&req, robot.solver(), robot.dt()).unwrap();
            assert_eq!(checked.overrides, o);
        }
    }

    #[test]
    fn every_solver_error_has_its_status() {
        let cases = [
            (
                SolveError::WrongJointCount {
                    expected: 5,
                    got: 4,
                },
                status::WRONG_JOINT_COUNT,
            ),
            (
                SolveError::WrongTaskSize {
                    expected: 5,
                    got: 4,
                },
                status::WRONG_TASK_SIZE,
            ),
            (
                SolveError::NonFinite {
                    what: "q",
                    index: Some(0),
                    value: f64::NAN,
                },
                status::NON_FINITE,
            ),
            (
                SolveError::InvalidSetting {
                    setting: "lambda",
                    index: None,
                    value: -1.0,
                    rule: ">= 0",
                },
                status::INVALID_SETTING,
            ),
            (
                SolveError::Conflict {
                    a: "lambda",
                    b: "lambda_max",
                },
                status::INVALID_SETTING,
            ),
            (
                SolveError::OutOfRange {
                    joint: 1,
                    value: 2.0,
                    lower: -1.0,
                    upper: 1.0,
                },
                status::OUT_OF_RANGE,
            ),
            (SolveError::Overflow { what: "dq" }, status::NON_FINITE),
            (
                SolveError::NotARotation { defect: 0.5 },
                status::INVALID_SETTING,
            ),
            (SolveError::SvdFailed, status::INTERNAL),
            (SolveError::TooManyJoints(17), status::INTERNAL),
        ];
        for (e, code) in cases {
            assert_eq!(Refusal::Solver(e.clone()).status(), code, "{e:?}");
        }
    }
}
