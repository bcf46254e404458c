//! The payloads of the discovery service (`ikd/discovery`): which instances a server serves
//! and what each looks like. Several server processes may answer one request (the service
//! allows several servers), each with the instances it owns.

use crate::{MAX_JOINTS, MAX_TASK_ROWS};
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use std::borrow::Cow;

/// Capacity of the instance and profile name fields, NUL terminator included when shorter.
pub const NAME_LEN: usize = 32;
/// Capacity of a joint name field, NUL terminator included when shorter: URDF joint names
/// with a robot's prefix run past [`NAME_LEN`] (`ur_manipulator_shoulder_pan_joint`).
pub const JOINT_NAME_LEN: usize = 64;
/// Most instances one server process serves (and lists in one response).
pub const MAX_INSTANCES: usize = 64;

/// "Which instances do you serve?"
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("ikd_discovery_request_v4")]
pub struct DiscoveryRequest {
    /// [`crate::PROTOCOL_VERSION`].
    pub version: u32,
    /// [`crate::codes::wake`], as in a step request.
    pub wake: u32,
    /// Echoed in the response.
    pub seq: u64,
    /// With `wake` = TAGGED, names the listener to notify.
    pub reply_tag: u64,
}

/// One served instance.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
pub struct InstanceInfo {
    /// Instance name (UTF-8, NUL-padded): the `<instance>` of its service names.
    pub name: [u8; NAME_LEN],
    /// Name of the robot profile it runs (UTF-8, NUL-padded).
    pub profile: [u8; NAME_LEN],
    /// n, the joint count a request must carry.
    pub n_joints: u32,
    /// m, the task size a request must carry.
    pub n_rows: u32,
    /// The robot's control rate; 1 / rate_hz is the default δt.
    pub rate_hz: f64,
    /// Task component codes, one per row ([`crate::codes::task`]); 0 beyond m.
    pub task: [u8; MAX_TASK_ROWS],
    pub _pad0: [u8; 2],
    /// Joint position ranges (rad or m); −∞ / +∞ for an unlimited joint.
    pub lower: [f64; MAX_JOINTS],
    pub upper: [f64; MAX_JOINTS],
    /// Joint speed limits; +∞ for none.
    pub velocity: [f64; MAX_JOINTS],
    /// The URDF names of the joint variables, in the order of `q` (UTF-8, NUL-padded; a name
    /// longer than the field is cut at a character boundary); empty beyond n.
    pub joint_names: [[u8; JOINT_NAME_LEN]; MAX_JOINTS],
}

/// The instances of one server process.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("ikd_discovery_response_v4")]
pub struct DiscoveryResponse {
    /// The server's [`crate::PROTOCOL_VERSION`].
    pub version: u32,
    /// [`crate::codes::status`]: OK, or BAD_VERSION (then `instances` is empty).
    pub status: u32,
    /// The request's `seq`.
    pub seq: u64,
    /// Process id of the answering server.
    pub server_pid: u32,
    /// Entries of `instances` used.
    pub n_instances: u32,
    pub instances: [InstanceInfo; MAX_INSTANCES],
}

impl InstanceInfo {
    /// All fields zero.
    pub const fn zeroed() -> Self {
        Self {
            name: [0; NAME_LEN],
            profile: [0; NAME_LEN],
            n_joints: 0,
            n_rows: 0,
            rate_hz: 0.0,
            task: [0; MAX_TASK_ROWS],
            _pad0: [0; 2],
            lower: [0.0; MAX_JOINTS],
            upper: [0.0; MAX_JOINTS],
            velocity: [0.0; MAX_JOINTS],
            joint_names: [[0; JOINT_NAME_LEN]; MAX_JOINTS],
        }
    }

    /// The name of joint `j` as text (empty beyond `MAX_JOINTS`).
    pub fn joint_name_str(&self, j: usize) -> Cow<'_, str> {
        self.joint_names
            .get(j)
            .map_or(Cow::Borrowed(""), |field| crate::text::until_nul(field))
    }

    /// `name` as text.
    pub fn name_str(&self) -> Cow<'_, str> {
        crate::text::until_nul(&self.name)
    }

    /// `profile` as text.
    pub fn profile_str(&self) -> Cow<'_, str> {
        crate::text::until_nul(&self.profile)
    }
}

impl DiscoveryResponse {
    /// All fields zero.
    pub const fn zeroed() -> Self {
        Self {
            version: 0,
            status: 0,
            seq: 0,
            server_pid: 0,
            n_instances: 0,
            instances: [InstanceInfo::zeroed(); MAX_INSTANCES],
        }
    }

    /// The used entries (at most [`MAX_INSTANCES`] whatever `n_instances` claims).
    pub fn instances(&self) -> &[InstanceInfo] {
        let n = (self.n_instances as usize).min(MAX_INSTANCES);
        &self.instances[..n]
    }
}

// iceoryx2 default-initialises payloads it loans, hence Default = zeroed.
impl Default for InstanceInfo {
    fn default() -> Self {
        Self::zeroed()
    }
}

impl Default for DiscoveryResponse {
    fn default() -> Self {
        Self::zeroed()
    }
}
