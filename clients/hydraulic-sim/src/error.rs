use std::path::PathBuf;

/// Why a scenario could not be loaded, flown or written. A breakdown of the simulated arm is
/// not an error: it is a result, recorded in the case's summary.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{path}: `{key}`: {message}")]
    BadValue {
        path: PathBuf,
        key: String,
        message: String,
    },
    #[error("no scenario '{name}' (neither a file nor one of: {known})")]
    UnknownScenario { name: String, known: String },
    #[error(transparent)]
    Profile(#[from] ikd_profile::ProfileError),
    /// The step source could not be reached (service gone, timeout): the run cannot go on.
    #[error("case '{case}' at t = {time:.2} s: the step source failed: {message}")]
    Source {
        case: String,
        time: f64,
        message: String,
    },
    #[error("plot {path}: {message}")]
    Plot { path: PathBuf, message: String },
}
