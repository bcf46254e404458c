//! Checking a wire request against an instance before it reaches the solver.
//!
//! The solver checks its input too, but it reports refusals as allocated strings. Everything a
//! client can get wrong is caught here first, as plain data ([`Refusal`]) that is formatted
//! straight into the response, so bad requests cost no allocation either. The order of the
//! checks, and so which status a request with several faults gets, is part of the protocol.

use ikd_solver::{Mode, Overrides, SolveError, Solver, MAX_TASK_ROWS};
use ikd_wire::codes::{mode, overrides as bit, status};
use ikd_wire::{StepRequest, PROTOCOL_VERSION};
use std::fmt;

/// Slack on the joint-range check, equal to the solver's own: a servo sitting on its end stop
/// may read a hair beyond it.
const RANGE_SLACK: f64 = 1e-9;

/// Why a request was refused.
#[derive(Debug, Clone, PartialEq)]
pub enum Refusal {
    BadVersion(u32),
    UnknownMode(u32),
    WrongJointCount {
        expected: usize,
        got: u32,
    },
    WrongTaskSize {
        expected: usize,
        got: u32,
    },
    NonFinite {
        field: &'static str,
        index: Option<usize>,
        value: f64,
    },
    UnknownOverrideBits(u32),
    Conflict(&'static str, &'static str),
    OutOfDomain {
        field: &'static str,
        index: Option<usize>,
        value: f64,
        rule: &'static str,
    },
    WeightedBeyondTask {
        mask: u32,
        rows: usize,
    },
    OutOfRange {
        joint: usize,
        value: f64,
        lower: f64,
        upper: f64,
    },
    /// The solver refused input that passed every check above.
    Solver(SolveError),
}

/// A request that passed every check: what the solver needs besides q and dx.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Checked {
    pub dt: f64,
    pub overrides: Overrides,
}

impl Refusal {
    /// The wire status of this refusal.
    pub fn status(&self) -> u32 {
        match self {
            Refusal::BadVersion(_) => status::BAD_VERSION,
            Refusal::UnknownMode(_) => status::UNKNOWN_MODE,
            Refusal::WrongJointCount { .. } => status::WRONG_JOINT_COUNT,
            Refusal::WrongTaskSize { .. } => status::WRONG_TASK_SIZE,
            Refusal::NonFinite { .. } => status::NON_FINITE,
            Refusal::UnknownOverrideBits(_)
            | Refusal::Conflict(..)
            | Refusal::OutOfDomain { .. }
            | Refusal::WeightedBeyondTask { .. } => status::INVALID_SETTING,
            Refusal::OutOfRange { .. } => status::OUT_OF_RANGE,
            Refusal::Solver(_) => status::INTERNAL,
        }
    }
}

/// `name` or `name[i]`.
struct Field(&'static str, Option<usize>);

impl fmt::Display for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.1 {
            Some(i) => write!(f, "{}[{i}]", self.0),
            None => f.write_str(self.0),
        }
    }
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Refusal::BadVersion(v) => {
                write!(
                    f,
                    "request version {v}, this server speaks version {PROTOCOL_VERSION}"
                )
            }
            Refusal::UnknownMode(m) => {
                write!(
                    f,
                    "mode {m} is not 0 (default), 1 (pinv), 2 (dls) or 3 (wdls)"
                )
            }
            Refusal::WrongJointCount { expected, got } => {
                write!(f, "n_joints is {got}, this instance has {expected} joints")
            }
            Refusal::WrongTaskSize { expected, got } => {
                write!(
                    f,
                    "n_rows is {got}, this instance's task has {expected} rows"
                )
            }
            Refusal::NonFinite {
                field,
                index,
                value,
            } => {
                write!(f, "{} is {value}", Field(field, *index))
            }
            Refusal::UnknownOverrideBits(bits) => {
                write!(f, "override bits {bits:#x} are not defined")
            }
            Refusal::Conflict(a, b) => write!(f, "overrides {a} and {b} exclude each other"),
            Refusal::OutOfDomain {
                field,
                index,
                value,
                rule,
            } => {
                write!(f, "{}={value} but must be {rule}", Field(field, *index))
            }
            Refusal::WeightedBeyondTask { mask, rows } => {
                write!(
                    f,
                    "weighted_mask {mask:#x} names rows beyond the task's {rows}"
                )
            }
            Refusal::OutOfRange {
                joint,
                value,
                lower,
                upper,
            } => {
                write!(f, "q[{joint}]={value} outside [{lower}, {upper}]")
            }
            Refusal::Solver(e) => write!(f, "{e}"),
        }
    }
}

fn finite(field: &'static str, index: Option<usize>, value: f64) -> Result<(), Refusal> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Refusal::NonFinite {
            field,
            index,
            value,
        })
    }
}

fn all_finite(field: &'static str, values: &[f64]) -> Result<(), Refusal> {
    values
        .iter()
        .enumerate()
        .try_for_each(|(i, &v)| finite(field, Some(i), v))
}

fn domain(
    ok: bool,
    field: &'static str,
    index: Option<usize>,
    value: f64,
    rule: &'static str,
) -> Result<(), Refusal> {
    if ok {
        Ok(())
    } else {
        Err(Refusal::OutOfDomain {
            field,
            index,
            value,
            rule,
        })
    }
}

/// Checks `req` for `solver` (whose default period is `default_dt`), in protocol order:
/// version, mode, joint count, task size, finiteness, settings, joint ranges.
pub fn check(req: &StepRequest, solver: &Solver, default_dt: f64) -> Result<Checked, Refusal> {
    if req.version != PROTOCOL_VERSION {
        return Err(Refusal::BadVersion(req.version));
    }
    let mode = match req.mode {
        mode::DEFAULT => None,
        mode::PINV => Some(Mode::Pinv),
        mode::DLS => Some(Mode::Dls),
        mode::WDLS => Some(Mode::Wdls),
        other => return Err(Refusal::UnknownMode(other)),
    };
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
    let has = |b: u32| req.overrides & b != 0;

    all_finite("q", &req.q[..n])?;
    all_finite("dx", &req.dx[..m])?;
    finite("dt", None, req.dt)?;
    let flagged = [
        (bit::LAMBDA, "lambda", req.lambda),
        (bit::LAMBDA_MAX, "lambda_max", req.lambda_max),
        (bit::EPSILON, "epsilon", req.epsilon),
        (bit::W_MIN, "w_min", req.w_min),
    ];
    for (b, field, value) in flagged {
        if has(b) {
            finite(field, None, value)?;
        }
    }
    if has(bit::WEIGHTS) {
        all_finite("weights", &req.weights[..m])?;
    }

    if req.overrides & !bit::ALL != 0 {
        return Err(Refusal::UnknownOverrideBits(req.overrides & !bit::ALL));
    }
    if has(bit::LAMBDA) && has(bit::LAMBDA_MAX) {
        return Err(Refusal::Conflict("lambda", "lambda_max"));
    }
    if has(bit::WEIGHTS) && has(bit::W_MIN) {
        return Err(Refusal::Conflict("weights", "w_min"));
    }
    if has(bit::WEIGHTS) && has(bit::WEIGHTED) {
        return Err(Refusal::Conflict("weights", "weighted"));
    }
    domain(
        req.dt >= 0.0,
        "dt",
        None,
        req.dt,
        ">= 0 (0 = profile period)",
    )?;
    if has(bit::LAMBDA) {
        domain(req.lambda >= 0.0, "lambda", None, req.lambda, ">= 0")?;
    }
    if has(bit::LAMBDA_MAX) {
        domain(
            req.lambda_max >= 0.0,
            "lambda_max",
            None,
            req.lambda_max,
            ">= 0",
        )?;
    }
    if has(bit::EPSILON) {
        domain(req.epsilon > 0.0, "epsilon", None, req.epsilon, "> 0")?;
    }
    if has(bit::W_MIN) {
        let ok = req.w_min > 0.0 && req.w_min <= 1.0;
        domain(ok, "w_min", None, req.w_min, "in (0, 1]")?;
    }
    if has(bit::WEIGHTS) {
        for (i, &w) in req.weights[..m].iter().enumerate() {
            domain(w > 0.0, "weights", Some(i), w, "> 0")?;
        }
    }
    if has(bit::WEIGHTED) && req.weighted_mask >> m != 0 {
        return Err(Refusal::WeightedBeyondTask {
            mask: req.weighted_mask,
            rows: m,
        });
    }

    for (joint, (&value, limit)) in req.q[..n].iter().zip(solver.limits().joints()).enumerate() {
        if let Some((lower, upper)) = limit.position {
            if value < lower - RANGE_SLACK || value > upper + RANGE_SLACK {
                return Err(Refusal::OutOfRange {
                    joint,
                    value,
                    lower,
                    upper,
                });
            }
        }
    }

    Ok(Checked {
        dt: if req.dt == 0.0 { default_dt } else { req.dt },
        overrides: overrides(req, mode, m),
    })
}

/// The solver overrides a checked request asks for.
fn overrides(req: &StepRequest, mode: Option<Mode>, rows: usize) -> Overrides {
    let has = |b: u32| req.overrides & b != 0;
    let value = |b: u32, v: f64| has(b).then_some(v);
    let mut weights = [1.0; MAX_TASK_ROWS];
    weights[..rows].copy_from_slice(&req.weights[..rows]);
    let mut weighted = [false; MAX_TASK_ROWS];
    for (r, w) in weighted.iter_mut().enumerate() {
        *w = req.weighted_mask & (1 << r) != 0;
    }
    Overrides {
        mode,
        lambda: value(bit::LAMBDA, req.lambda),
        lambda_max: value(bit::LAMBDA_MAX, req.lambda_max),
        epsilon: value(bit::EPSILON, req.epsilon),
        w_min: value(bit::W_MIN, req.w_min),
        weights: has(bit::WEIGHTS).then_some(weights),
        weighted: has(bit::WEIGHTED).then_some(weighted),
    }
}
