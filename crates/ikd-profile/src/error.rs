use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{path}: key `{key}`: {message}")]
    BadValue {
        path: PathBuf,
        key: String,
        message: String,
    },
    #[error("no robot '{name}' (no {dir}/{name}/profile.toml, and it is not a URDF file); known robots: {known}")]
    UnknownRobot {
        name: String,
        dir: PathBuf,
        known: String,
    },
    #[error("{}", in_file(path, source))]
    Model {
        path: PathBuf,
        source: ikd_model::ModelError,
    },
    #[error("{path}: {source}")]
    Solver {
        path: PathBuf,
        source: ikd_solver::SolveError,
    },
}

/// A model error with the file it is about, named once: errors about the file as a whole
/// name it themselves.
fn in_file(path: &std::path::Path, error: &ikd_model::ModelError) -> String {
    if error.names_file() {
        error.to_string()
    } else {
        format!("{}: {error}", path.display())
    }
}
