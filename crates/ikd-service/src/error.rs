use crate::RealtimeError;
use ikd_wire::NameError;

/// Why a server could not start or stopped serving.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error("no instances to serve")]
    NoInstances,
    #[error("{count} instances requested; one server serves at most {max}", max = ikd_wire::MAX_INSTANCES)]
    TooManyInstances { count: usize },
    #[error(transparent)]
    BadName(#[from] NameError),
    #[error("instance '{0}' is listed twice")]
    DuplicateInstance(String),
    #[error(
        "instance '{instance}' is already served by another process ({service} allows one server)"
    )]
    AlreadyServed { instance: String, service: String },
    #[error(transparent)]
    Realtime(#[from] RealtimeError),
    #[error("{0}")]
    InvalidConfig(&'static str),
    #[error("{what} failed for {service}: {error}")]
    Ipc {
        what: &'static str,
        service: String,
        error: String,
    },
}
