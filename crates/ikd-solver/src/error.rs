/// Why a step or a solver set-up was refused. Every variant is a caller error except
/// `SvdFailed`, which faer reports only for non-converging input (never seen on finite data).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    #[error("q has {got} entries, the chain has {expected} joints")]
    WrongJointCount { expected: usize, got: usize },
    #[error("dx has {got} entries, the task has {expected} components")]
    WrongTaskSize { expected: usize, got: usize },
    #[error("{what} is not finite (NaN or infinite)")]
    NonFinite { what: &'static str },
    #[error("joint {joint} ('{name}') at {value} is outside its range [{lower}, {upper}]")]
    OutOfRange {
        joint: usize,
        name: String,
        value: f64,
        lower: f64,
        upper: f64,
    },
    #[error("invalid setting: {0}")]
    InvalidSetting(String),
    #[error("the chain has {0} joints; ikd serves at most {max}", max = crate::MAX_JOINTS)]
    TooManyJoints(usize),
    #[error("the SVD did not converge")]
    SvdFailed,
}
