use std::fmt;

/// Why a step or a solver set-up was refused. Every variant is a caller error except
/// `SvdFailed`, which faer reports only for non-converging input (never seen on finite data).
///
/// Plain data: every variant but [`SolveError::UnknownMode`] (which only text parsing
/// produces) is `&'static str`s and numbers, so a refused step allocates nothing, and
/// [`Display`](fmt::Display) only `write!`s, so it can be formatted into a fixed buffer.
///
/// A step's input is checked in this order, and the first fault is reported: counts
/// (`WrongJointCount`, `WrongTaskSize`), finiteness of q, dx, dt and then of every setting
/// value (`NonFinite`), conflicting overrides (`Conflict`), setting domains, dt first
/// (`InvalidSetting`), joint ranges (`OutOfRange`). Weights that make W·J non-finite are an
/// `InvalidSetting` found when W·J is formed, i.e. after every check above; finite input
/// that overflows inside the step is an `Overflow`, found last.
#[derive(Debug, Clone, PartialEq)]
pub enum SolveError {
    /// q does not have one entry per joint.
    WrongJointCount { expected: usize, got: usize },
    /// dx does not have one entry per task row.
    WrongTaskSize { expected: usize, got: usize },
    /// `what` (or its entry `index`) is NaN or infinite.
    NonFinite {
        what: &'static str,
        index: Option<usize>,
        value: f64,
    },
    /// `setting` (or its entry `index`) is `value`, which breaks `rule` (e.g. `"> 0"`).
    InvalidSetting {
        setting: &'static str,
        index: Option<usize>,
        value: f64,
        rule: &'static str,
    },
    /// Overrides `a` and `b` exclude each other (a fixed and a singular-region value of the
    /// same quantity).
    Conflict { a: &'static str, b: &'static str },
    /// `q[joint]` is outside the joint's range (by more than the range slack). The joint's
    /// name is the caller's to add: the solver reports only its index.
    OutOfRange {
        joint: usize,
        value: f64,
        lower: f64,
        upper: f64,
    },
    /// A mode name that is not `pinv`, `dls` or `wdls` (from text only, never on a step).
    UnknownMode(String),
    /// The chain has more joints than ikd serves.
    TooManyJoints(usize),
    /// A solver was given a number of joint limits other than the chain's joint count.
    LimitCount { limits: usize, joints: usize },
    /// The step overflowed: finite input whose magnitudes (dx, W, a mimic joint's
    /// multiplier) exceed what f64 arithmetic through the step can hold, so that the report's
    /// `what` came out NaN or infinite. Nothing non-finite is ever reported as a result.
    Overflow { what: &'static str },
    /// A pose's rotation is not a rotation matrix: max |RᵀR − I| is `defect` (+∞ for a
    /// determinant that is not positive), above [`ikd_model::ROTATION_TOLERANCE`].
    NotARotation { defect: f64 },
    /// The SVD did not converge.
    SvdFailed,
}

/// A number for a message: plain decimal in the usual range, scientific notation outside it
/// (`1e308`, not 309 digits).
struct Num(f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || !a.is_finite() || (1e-4..1e16).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

impl fmt::Display for SolveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SolveError::WrongJointCount { expected, got } => {
                write!(f, "q has {got} entries, the chain has {expected} joints")
            }
            SolveError::WrongTaskSize { expected, got } => {
                write!(
                    f,
                    "dx has {got} entries, the task has {expected} components"
                )
            }
            SolveError::NonFinite { what, index, value } => match index {
                Some(i) => write!(f, "{what} is not finite ({what}[{i}] is {value})"),
                None => write!(f, "{what} is not finite ({value})"),
            },
            SolveError::InvalidSetting {
                setting,
                index,
                value,
                rule,
            } => match index {
                Some(i) => write!(
                    f,
                    "{setting} must be {rule} ({setting}[{i}] is {})",
                    Num(*value)
                ),
                None => write!(f, "{setting} must be {rule}, not {}", Num(*value)),
            },
            SolveError::Conflict { a, b } => write!(
                f,
                "{a} and {b} exclude each other (fixed vs. singular-region value)"
            ),
            SolveError::OutOfRange {
                joint,
                value,
                lower,
                upper,
            } => write!(
                f,
                "q[{joint}]={} is outside its range [{lower}, {upper}]",
                Num(*value)
            ),
            SolveError::UnknownMode(text) => {
                write!(f, "unknown mode '{text}' (pinv, dls or wdls)")
            }
            SolveError::TooManyJoints(n) => write!(
                f,
                "the chain has {n} joints; ikd serves at most {}",
                crate::MAX_JOINTS
            ),
            SolveError::LimitCount { limits, joints } => {
                write!(f, "{limits} joint limits for a {joints}-joint chain")
            }
            SolveError::Overflow { what } => write!(
                f,
                "{what} is not finite although every input is: the arithmetic overflows f64 (too large a dx, weight or mimic multiplier)"
            ),
            SolveError::NotARotation { defect } if defect.is_finite() => write!(
                f,
                "the rotation is not a rotation matrix: max |RᵀR − I| is {defect:.1e} (at most {})",
                Num(ikd_model::ROTATION_TOLERANCE)
            ),
            SolveError::NotARotation { .. } => {
                f.write_str("the rotation is not a rotation matrix: its determinant is not +1")
            }
            SolveError::SvdFailed => f.write_str("the SVD did not converge"),
        }
    }
}

impl std::error::Error for SolveError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_value_and_the_rule() {
        let e = SolveError::InvalidSetting {
            setting: "lambda",
            index: None,
            value: -1.0,
            rule: ">= 0",
        };
        assert_eq!(e.to_string(), "lambda must be >= 0, not -1");
        let e = SolveError::InvalidSetting {
            setting: "weights",
            index: Some(2),
            value: 1e308,
            rule: "> 0",
        };
        assert_eq!(e.to_string(), "weights must be > 0 (weights[2] is 1e308)");
        let e = SolveError::NonFinite {
            what: "q",
            index: Some(3),
            value: f64::NAN,
        };
        assert_eq!(e.to_string(), "q is not finite (q[3] is NaN)");
        let e = SolveError::OutOfRange {
            joint: 1,
            value: -2.0,
            lower: -1.2,
            upper: 1.2,
        };
        assert_eq!(e.to_string(), "q[1]=-2 is outside its range [-1.2, 1.2]");
    }
}
