use ikd_wire::codes::status;
use std::time::Duration;

/// Why a call through the service failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClientError {
    /// No server answers for this service (not started, shut down, or its services are gone).
    #[error("no server for '{service}' ({why}): is `ikd serve` running with this instance, in the same iceoryx2 namespace?")]
    NoServer { service: String, why: String },
    /// No response within the timeout: the server is dead (iceoryx2 does not notice a killed
    /// process) or overloaded. The next call reconnects.
    #[error("no response from '{service}' within {after:?}")]
    Timeout { service: String, after: Duration },
    /// The server answered with a refusal.
    #[error("refused ({}): {detail}", status::name(*.status))]
    Rejected { status: u32, detail: String },
    /// The service exists but cannot be used: another protocol (payload types), or its
    /// limits (clients, nodes) are exhausted.
    #[error("'{service}' cannot be used: {why}")]
    Unusable { service: String, why: String },
    /// A response that does not belong to the request (wrong seq or version).
    #[error("protocol violation: {0}")]
    Protocol(String),
    /// The input does not fit the wire's fixed capacities.
    #[error("{what} has {got} entries; the wire carries at most {max}")]
    TooLarge {
        what: &'static str,
        got: usize,
        max: usize,
    },
    /// SIGINT or SIGTERM arrived (iceoryx2 captures them, so they do not end the process):
    /// the caller should stop.
    #[error("interrupted by a signal")]
    Interrupted,
    #[error("{what} failed: {error}")]
    Ipc { what: &'static str, error: String },
}

impl ClientError {
    pub(crate) fn ipc(what: &'static str, error: impl std::fmt::Debug) -> Self {
        ClientError::Ipc {
            what,
            error: format!("{error:?}"),
        }
    }

    /// The wire status of a refusal, `None` for every other failure.
    pub fn status(&self) -> Option<u32> {
        match self {
            ClientError::Rejected { status, .. } => Some(*status),
            _ => None,
        }
    }

    /// Whether the failure concerns the connection (so the client dropped it and will
    /// reconnect on the next call) rather than this request.
    pub fn is_connection_lost(&self) -> bool {
        matches!(
            self,
            ClientError::NoServer { .. } | ClientError::Timeout { .. } | ClientError::Ipc { .. }
        )
    }
}
