//! Service and port names. Every name a server or client uses is derived here, so the two
//! sides (and `docs/protocol.md`) cannot drift apart.

/// Longest instance name, in bytes (it must also fit `InstanceInfo::name`).
pub const MAX_INSTANCE_NAME: usize = crate::NAME_LEN;
/// Base name of the discovery endpoint.
pub const DISCOVERY_NAME: &str = "ikd/discovery";
/// The one event service every client notifies after sending a request (step or discovery),
/// with its endpoint's [`Endpoint::request_id`] as the event id: a server sleeps on a single
/// listener whatever the number of instances, and polls only the endpoints named in the
/// events it drained.
pub const REQUEST_READY_NAME: &str = "ikd/request-ready";
/// The event service a client notifies after sending a pose request, with the pose
/// endpoint's [`Endpoint::request_id`]: only the server's pose thread listens to it, so pose
/// traffic never wakes the thread that serves the steps.
pub const POSE_REQUEST_READY_NAME: &str = "ikd/pose-request-ready";
/// The request id of the discovery endpoint.
pub const DISCOVERY_REQUEST_ID: usize = 0;
/// Step and pose endpoints' request ids are `1 + fnv1a32(attach service name) % STEP_REQUEST_IDS`: 1 to 127.
pub const STEP_REQUEST_IDS: u32 = 127;
/// The largest request id (the event service's `event_id_max_value`).
pub const MAX_REQUEST_ID: usize = STEP_REQUEST_IDS as usize;
/// Response-ready listeners are named this prefix plus the reply tag in 16 lowercase hex digits.
pub const LISTENER_NAME_PREFIX: &str = "ikd-client-";
const LISTENER_NAME_LEN: usize = LISTENER_NAME_PREFIX.len() + 16;

/// The key of the one entry of a client's request and reply boards.
pub const BOARD_KEY: u64 = 0;
/// Readers of a client's board: the server (request board) or the client (reply board).
pub const BOARD_MAX_READERS: usize = 1;
/// Processes that may open a client's board: the client and its server, with room for a
/// server that died while attached and is still registered until dead-node cleanup.
pub const BOARD_MAX_NODES: usize = 4;

/// The three shared iceoryx2 services of one endpoint: a request-response service (the step
/// endpoint's attach service, a pose service, or discovery) and the two event services that
/// let either side sleep instead of polling.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Endpoint {
    /// Request-response service: `ikd/<instance>/attach`, `ikd/<instance>/pose`, or
    /// `ikd/discovery`.
    pub rpc: String,
    /// Event service a client notifies after sending a request ([`REQUEST_READY_NAME`], shared
    /// by the step and discovery endpoints, or [`POSE_REQUEST_READY_NAME`], shared by the pose
    /// endpoints), with [`Endpoint::request_id`] as the event id.
    pub request_ready: String,
    /// The event id of this endpoint's request-ready notifications (several step endpoints
    /// may share one: the server then polls each of them).
    pub request_id: usize,
    /// Event service a server notifies after answering (`ikd/<instance>/response-ready`,
    /// `ikd/<instance>/pose/response-ready`, or `ikd/discovery/response-ready`).
    pub response_ready: String,
}

/// The two blackboards of one attached client, which the client creates (so that they live
/// as long as it does) and whose one entry, [`BOARD_KEY`], carries its latest step:
/// `ikd/<instance>/client/<reply tag in 16 hex digits>/request` (a `StepRequest` the client
/// writes and the server reads) and `…/reply` (a `StepResponse` the server writes and the
/// client reads).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Boards {
    pub request: String,
    pub reply: String,
}

impl Boards {
    /// The boards of the client with `reply_tag` on `instance` (a valid instance name).
    pub fn of(instance: &str, reply_tag: u64) -> Self {
        let base = format!("ikd/{instance}/client/{reply_tag:016x}");
        Self {
            request: format!("{base}/request"),
            reply: format!("{base}/reply"),
        }
    }
}

/// An instance (or cell) name that cannot be used in service names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NameError {
    pub name: String,
    /// `"instance"` or `"cell"`.
    pub what: &'static str,
    pub why: &'static str,
}

impl std::fmt::Display for NameError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} name '{}' is invalid: {}",
            self.what, self.name, self.why
        )
    }
}

impl std::error::Error for NameError {}

impl Endpoint {
    fn new(rpc: String, response_ready: String, request_id: usize) -> Self {
        Self {
            rpc,
            request_ready: REQUEST_READY_NAME.to_string(),
            request_id,
            response_ready,
        }
    }

    /// The step endpoint of an instance: attach service `ikd/<instance>/attach`, wake-ups on
    /// `ikd/<instance>/response-ready`.
    pub fn step(instance: &str) -> Result<Self, NameError> {
        validate_instance_name(instance)?;
        let rpc = format!("ikd/{instance}/attach");
        let id = step_request_id(&rpc);
        Ok(Self::new(rpc, format!("ikd/{instance}/response-ready"), id))
    }

    /// The pose endpoint of an instance: request-response service `ikd/<instance>/pose`,
    /// announced on [`POSE_REQUEST_READY_NAME`], wake-ups on
    /// `ikd/<instance>/pose/response-ready`.
    pub fn pose(instance: &str) -> Result<Self, NameError> {
        validate_instance_name(instance)?;
        let rpc = format!("ikd/{instance}/pose");
        let id = step_request_id(&rpc);
        Ok(Self {
            request_ready: POSE_REQUEST_READY_NAME.to_string(),
            ..Self::new(rpc.clone(), format!("{rpc}/response-ready"), id)
        })
    }

    /// The discovery endpoint: `ikd/discovery`.
    pub fn discovery() -> Self {
        Self::new(
            DISCOVERY_NAME.to_string(),
            format!("{DISCOVERY_NAME}/response-ready"),
            DISCOVERY_REQUEST_ID,
        )
    }
}

/// 32-bit FNV-1a of `bytes` (offset basis 2166136261, prime 16777619).
pub fn fnv1a32(bytes: &[u8]) -> u32 {
    bytes.iter().fold(0x811c_9dc5_u32, |hash, &b| {
        (hash ^ u32::from(b)).wrapping_mul(0x0100_0193)
    })
}

/// The request id of a step or pose endpoint: `1 + fnv1a32(rpc) % 127`, `rpc` its
/// request-response service's name.
pub fn step_request_id(rpc: &str) -> usize {
    1 + (fnv1a32(rpc.as_bytes()) % STEP_REQUEST_IDS) as usize
}

/// 1 to [`MAX_INSTANCE_NAME`] bytes of ASCII letters, digits, `_`, `-` or `.`: one path
/// segment of a service name, and short enough for the discovery entry.
fn validate_instance_name(name: &str) -> Result<(), NameError> {
    validate_segment(name, "instance")
}

/// The rule of instance (and cell) names; `what` names the kind in the error.
pub(crate) fn validate_segment(name: &str, what: &'static str) -> Result<(), NameError> {
    let fail = |why| {
        Err(NameError {
            name: name.to_string(),
            what,
            why,
        })
    };
    if name.is_empty() {
        return fail("it is empty");
    }
    if name.len() > MAX_INSTANCE_NAME {
        return fail("it is longer than 32 bytes");
    }
    if !name
        .bytes()
        .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.'))
    {
        return fail("only ASCII letters, digits, '_', '-' and '.' are allowed");
    }
    Ok(())
}

/// The name of the response-ready listener a client with this reply tag waits on, as ASCII
/// bytes (no allocation: the server compares it on every tagged response).
pub fn listener_name(reply_tag: u64) -> [u8; LISTENER_NAME_LEN] {
    const HEX: &[u8; 16] = b"0123456789abcdef";
    let mut name = [0u8; LISTENER_NAME_LEN];
    let prefix = LISTENER_NAME_PREFIX.as_bytes();
    name[..prefix.len()].copy_from_slice(prefix);
    for (i, byte) in name[prefix.len()..].iter_mut().enumerate() {
        let nibble = (reply_tag >> (60 - 4 * i)) & 0xf;
        *byte = HEX[nibble as usize];
    }
    name
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_endpoint_names_derive_from_the_instance() {
        let e = Endpoint::step("left").unwrap();
        assert_eq!(e.rpc, "ikd/left/attach");
        assert_eq!(e.request_ready, "ikd/request-ready");
        assert_eq!(Endpoint::discovery().request_ready, "ikd/request-ready");
        assert_eq!(Endpoint::discovery().request_id, 0);
        assert!((1..=MAX_REQUEST_ID).contains(&e.request_id));
        assert_eq!(e.response_ready, "ikd/left/response-ready");
        let pose = Endpoint::pose("left").unwrap();
        assert_eq!(pose.rpc, "ikd/left/pose");
        assert_eq!(pose.request_ready, "ikd/pose-request-ready");
        assert_eq!(pose.response_ready, "ikd/left/pose/response-ready");
        assert_eq!(pose.request_id, step_request_id("ikd/left/pose"));
        assert_eq!(
            Endpoint::discovery().response_ready,
            "ikd/discovery/response-ready"
        );
    }

    #[test]
    fn boards_are_named_by_instance_and_reply_tag() {
        let b = Boards::of("left", 0x3a2f_0000_0001);
        assert_eq!(b.request, "ikd/left/client/00003a2f00000001/request");
        assert_eq!(b.reply, "ikd/left/client/00003a2f00000001/reply");
    }

    #[test]
    fn bad_instance_names_are_refused() {
        for bad in ["", "a/b", "with space", &"x".repeat(33)] {
            assert!(Endpoint::step(bad).is_err(), "{bad:?}");
        }
        assert!(Endpoint::step(&"x".repeat(32)).is_ok());
    }

    #[test]
    fn fnv1a32_matches_the_reference_vectors() {
        assert_eq!(fnv1a32(b""), 0x811c_9dc5);
        assert_eq!(fnv1a32(b"a"), 0xe40c_292c);
        assert_eq!(fnv1a32(b"foobar"), 0xbf9c_f968);
    }

    #[test]
    fn listener_name_is_prefix_plus_hex_tag() {
        assert_eq!(
            &listener_name(0x0123_4567_89ab_cdef),
            b"ikd-client-0123456789abcdef"
        );
        assert_eq!(&listener_name(1), b"ikd-client-0000000000000001");
    }
}
