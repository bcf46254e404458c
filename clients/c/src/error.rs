//! The error codes every function returns, and what a failure carries until its message is
//! recorded.

use client::ClientError;
use ikd_wire::codes::status;
use std::ffi::{c_char, CString};
use std::fmt;
use std::sync::OnceLock;

/// The result of a call: `IKD_OK`, a refusal by the server (the wire's status codes, 1 to 11,
/// as `docs/protocol.md` lists them), or a failure on the client's side (100 and up). The
/// message of a failure is read with `ikd_client_error_message` (calls on a handle) or
/// `ikd_last_error_message` (calls without one).
#[repr(i32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ikd_error {
    IKD_OK = 0,
    /// The server speaks another protocol version.
    IKD_ERR_BAD_VERSION = 1,
    /// `n_joints` is not the instance's joint count.
    IKD_ERR_WRONG_JOINT_COUNT = 2,
    /// `n_rows` is not the instance's task size.
    IKD_ERR_WRONG_TASK_SIZE = 3,
    /// A used number (q, dx, dt, a flagged override, a pose) is NaN or infinite.
    IKD_ERR_NON_FINITE = 4,
    /// A setting is out of its domain, or override bits conflict.
    IKD_ERR_INVALID_SETTING = 5,
    /// A joint position is outside its range.
    IKD_ERR_OUT_OF_RANGE = 6,
    /// `mode` is not one of the `IKD_MODE_…` codes.
    IKD_ERR_UNKNOWN_MODE = 7,
    /// The solver failed on valid input.
    IKD_ERR_INTERNAL = 8,
    /// The instance already serves as many clients as it allows.
    IKD_ERR_TOO_MANY_CLIENTS = 9,
    /// The server could not open the client's boards.
    IKD_ERR_NO_BOARDS = 10,
    /// The server's pose queue is full: ask again later.
    IKD_ERR_BUSY = 11,
    /// A required pointer is NULL (or misaligned for its type).
    IKD_ERR_NULL = 100,
    /// An argument is malformed: a string that is not UTF-8, an invalid instance name, an
    /// unknown wait strategy, a zero timeout.
    IKD_ERR_INVALID_ARGUMENT = 101,
    /// More joints, task rows or seed entries than the wire carries (16, 6, 16).
    IKD_ERR_TOO_LARGE = 102,
    /// No server serves the instance (not started, shut down, or another namespace).
    IKD_ERR_NO_SERVER = 103,
    /// No answer within the timeout: the server is dead or stopped. The next call reconnects.
    IKD_ERR_TIMEOUT = 104,
    /// The service exists but cannot be used (another protocol, or its limits are exhausted).
    IKD_ERR_UNUSABLE = 105,
    /// An answer that does not belong to the request.
    IKD_ERR_PROTOCOL = 106,
    /// SIGINT or SIGTERM arrived (iceoryx2 captures them): the caller should stop.
    IKD_ERR_INTERRUPTED = 107,
    /// An iceoryx2 operation failed.
    IKD_ERR_IPC = 108,
    /// The iceoryx2 config file cannot be read.
    IKD_ERR_CONFIG = 109,
    /// A bug inside the library (a caught panic); destroy the handle.
    IKD_ERR_PANIC = 110,
    /// A handle used from a thread other than the one that connected it (iceoryx2's ports
    /// are single-threaded); nothing was done.
    IKD_ERR_WRONG_THREAD = 111,
}

use ikd_error::*;

/// The refusal codes in wire order: `REFUSALS[s - 1]` is wire status `s`.
const REFUSALS: [ikd_error; 11] = [
    IKD_ERR_BAD_VERSION,
    IKD_ERR_WRONG_JOINT_COUNT,
    IKD_ERR_WRONG_TASK_SIZE,
    IKD_ERR_NON_FINITE,
    IKD_ERR_INVALID_SETTING,
    IKD_ERR_OUT_OF_RANGE,
    IKD_ERR_UNKNOWN_MODE,
    IKD_ERR_INTERNAL,
    IKD_ERR_TOO_MANY_CLIENTS,
    IKD_ERR_NO_BOARDS,
    IKD_ERR_BUSY,
];

/// The names of the client-side codes, NUL-terminated (the refusals are named after the
/// wire's statuses).
const CLIENT_SIDE: [(ikd_error, &str); 12] = [
    (IKD_ERR_NULL, "null\0"),
    (IKD_ERR_INVALID_ARGUMENT, "invalid_argument\0"),
    (IKD_ERR_TOO_LARGE, "too_large\0"),
    (IKD_ERR_NO_SERVER, "no_server\0"),
    (IKD_ERR_TIMEOUT, "timeout\0"),
    (IKD_ERR_UNUSABLE, "unusable\0"),
    (IKD_ERR_PROTOCOL, "protocol\0"),
    (IKD_ERR_INTERRUPTED, "interrupted\0"),
    (IKD_ERR_IPC, "ipc\0"),
    (IKD_ERR_CONFIG, "config\0"),
    (IKD_ERR_PANIC, "panic\0"),
    (IKD_ERR_WRONG_THREAD, "wrong_thread\0"),
];

impl ikd_error {
    /// The code of a wire status (a status this version does not know is a protocol error).
    fn of_status(code: u32) -> Self {
        match code {
            status::OK => IKD_OK,
            _ => REFUSALS
                .get((code as usize).wrapping_sub(1))
                .copied()
                .unwrap_or(IKD_ERR_PROTOCOL),
        }
    }

    /// The code's name: the wire status's (`"wrong_joint_count"`) or the client side's
    /// (`"timeout"`), `"unknown"` for any other number.
    pub(crate) fn name(code: i32) -> *const c_char {
        // Built once from the wire's names, so that the two cannot differ.
        static STATUS: OnceLock<Vec<CString>> = OnceLock::new();
        let statuses = STATUS.get_or_init(|| {
            status::ALL
                .iter()
                .map(|(_, name)| CString::new(*name).expect("status names have no NUL"))
                .collect()
        });
        if let Some(name) = usize::try_from(code).ok().and_then(|c| statuses.get(c)) {
            return name.as_ptr();
        }
        CLIENT_SIDE
            .iter()
            .find(|(c, _)| *c as i32 == code)
            .map_or("unknown\0", |(_, name)| name)
            .as_ptr()
            .cast()
    }
}

/// Why a call failed, until its message is recorded (formatting it then, in place).
#[derive(Debug)]
pub(crate) enum Failure {
    Client(ClientError),
    Null(&'static str),
    Argument(&'static str),
    WrongThread,
    Config(std::io::Error),
}

impl Failure {
    pub fn code(&self) -> ikd_error {
        match self {
            Failure::Null(_) => IKD_ERR_NULL,
            Failure::Argument(_) => IKD_ERR_INVALID_ARGUMENT,
            Failure::WrongThread => IKD_ERR_WRONG_THREAD,
            Failure::Config(_) => IKD_ERR_CONFIG,
            Failure::Client(e) => match e {
                ClientError::Rejected { status, .. } => ikd_error::of_status(*status),
                ClientError::NoServer { .. } => IKD_ERR_NO_SERVER,
                ClientError::Timeout { .. } => IKD_ERR_TIMEOUT,
                ClientError::Unusable { .. } => IKD_ERR_UNUSABLE,
                ClientError::Protocol(_) => IKD_ERR_PROTOCOL,
                ClientError::TooLarge { .. } => IKD_ERR_TOO_LARGE,
                ClientError::Interrupted => IKD_ERR_INTERRUPTED,
                ClientError::Ipc { .. } => IKD_ERR_IPC,
            },
        }
    }
}

impl From<ClientError> for Failure {
    fn from(e: ClientError) -> Self {
        Failure::Client(e)
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::Client(e) => write!(f, "{e}"),
            Failure::Null(what) => write!(f, "{what} is NULL or misaligned"),
            Failure::Argument(why) => f.write_str(why),
            Failure::WrongThread => f.write_str(
                "the client handle belongs to the thread that connected it; call it from there",
            ),
            Failure::Config(e) => write!(f, "{e}"),
        }
    }
}

/// A caught panic, as a message.
pub(crate) struct Panic(pub Box<dyn std::any::Any + Send>);

impl fmt::Display for Panic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = (self.0.downcast_ref::<&str>().copied())
            .or_else(|| self.0.downcast_ref::<String>().map(String::as_str))
            .unwrap_or("no message");
        write!(
            f,
            "internal error in libikd_client (a bug; please report): {what}"
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CStr;

    #[test]
    fn refusal_codes_are_the_wire_statuses() {
        for (code, name) in status::ALL {
            let ours = ikd_error::of_status(code);
            assert_eq!(ours as i32 as u32, code, "{name}");
            // SAFETY: `name` returns static NUL-terminated strings.
            let named = unsafe { CStr::from_ptr(ikd_error::name(ours as i32)) };
            assert_eq!(named.to_str().unwrap(), name);
        }
        assert_eq!(ikd_error::of_status(99), IKD_ERR_PROTOCOL);
        assert_eq!(ikd_error::of_status(0), IKD_OK);
        let timeout = unsafe { CStr::from_ptr(ikd_error::name(IKD_ERR_TIMEOUT as i32)) };
        assert_eq!(timeout.to_str(), Ok("timeout"));
        let unknown = unsafe { CStr::from_ptr(ikd_error::name(-3)) };
        assert_eq!(unknown.to_str(), Ok("unknown"));
    }
}
