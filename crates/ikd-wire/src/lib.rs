//! The ikd wire protocol: the shared-memory payload types of the iceoryx2 services, their
//! constants, and the names those services live under (and the Zenoh keys of the remote
//! endpoints, whose payloads are the same types as bytes). Nothing else lives here (no
//! conversions, no IPC code), so that a client in any language needs only this crate's layout,
//! which `docs/protocol.md` documents field by field.
//!
//! Every type is `#[repr(C)]` with explicit padding and holds only integers and `f64`s: any
//! bit pattern a foreign client writes is a valid value, which the server then checks.

mod attach;
pub mod codes;
mod discovery;
mod names;
mod pose;
mod remote;
mod step;
mod text;

pub use attach::{AttachRequest, AttachResponse};
/// The bound of [`payload_bytes`] and [`payload_from_bytes`]: every payload type implements it.
pub use bytemuck::Pod;
pub use discovery::{
    DiscoveryRequest, DiscoveryResponse, InstanceInfo, JOINT_NAME_LEN, MAX_INSTANCES, NAME_LEN,
};
pub use names::{
    fnv1a32, listener_name, step_request_id, Boards, Endpoint, NameError, BOARD_KEY,
    BOARD_MAX_NODES, BOARD_MAX_READERS, DISCOVERY_NAME, DISCOVERY_REQUEST_ID, LISTENER_NAME_PREFIX,
    MAX_INSTANCE_NAME, MAX_REQUEST_ID, POSE_REQUEST_READY_NAME, REQUEST_READY_NAME,
    STEP_REQUEST_IDS,
};
pub use pose::{PoseRequest, PoseResponse};
pub use remote::{
    check_cell_name, parse_liveliness_key, payload_bytes, payload_from_bytes, RemoteDescription,
    RemoteKeys, REMOTE_DISCOVERY_SELECTOR, REMOTE_ROOT,
};
pub use step::{StepRequest, StepResponse, DETAIL_LEN};

/// Version of the protocol (services and payload layouts); a request carrying another version
/// is refused with [`codes::status::BAD_VERSION`]. The iceoryx2 type names carry it too
/// (`..._v4`). Version 1 sent steps over request-response; version 2 sends them on
/// blackboards (see [`Boards`]); version 3 adds the pose service ([`Endpoint::pose`]);
/// version 4 adds the joint names to discovery ([`InstanceInfo::joint_names`]).
pub const PROTOCOL_VERSION: u32 = 4;
/// Joint capacity of a request or response (the solver's limit; `ikd-codec` asserts they agree).
pub const MAX_JOINTS: usize = 16;
/// Task-row capacity (the full twist).
pub const MAX_TASK_ROWS: usize = 6;
