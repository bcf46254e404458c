//! Listing served instances through the discovery endpoint. Every running server answers a
//! discovery request with the instances it owns; the client gathers the answers of all
//! servers connected when it sent.

use crate::connection::{create_node, Connection};
use crate::{ClientError, ClientOptions};
use iceoryx2::prelude::*;
use ikd_wire::codes::{status, task};
use ikd_wire::{DiscoveryRequest, DiscoveryResponse, Endpoint, InstanceInfo, PROTOCOL_VERSION};
use std::time::Instant;

/// Position and speed limits of one joint (±∞ / +∞ when unlimited).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointRange {
    pub lower: f64,
    pub upper: f64,
    pub velocity: f64,
}

/// One served instance, as its server describes it.
#[derive(Debug, Clone, PartialEq)]
pub struct InstanceDescription {
    pub name: String,
    pub profile: String,
    /// Task component labels, e.g. `"ang y tool"` (`"?"` for a code this client does not know).
    pub task: Vec<String>,
    pub joints: Vec<JointRange>,
    /// The URDF names of the joints, in the order of `q`.
    pub joint_names: Vec<String>,
    pub rate_hz: f64,
    /// Process id of the server that serves it.
    pub server_pid: u32,
    /// The wire entry all of the above was read from, for bindings that hand its layout on
    /// as it is (the C client's `ikd_instance_info`).
    pub info: InstanceInfo,
}

impl InstanceDescription {
    pub(crate) fn from_wire(info: &InstanceInfo, server_pid: u32) -> Self {
        let n = (info.n_joints as usize).min(ikd_wire::MAX_JOINTS);
        let m = (info.n_rows as usize).min(ikd_wire::MAX_TASK_ROWS);
        Self {
            name: info.name_str().into_owned(),
            profile: info.profile_str().into_owned(),
            task: info.task[..m]
                .iter()
                .map(|&code| task::label(code).unwrap_or("?").to_string())
                .collect(),
            joints: (0..n)
                .map(|j| JointRange {
                    lower: info.lower[j],
                    upper: info.upper[j],
                    velocity: info.velocity[j],
                })
                .collect(),
            joint_names: (0..n)
                .map(|j| info.joint_name_str(j).into_owned())
                .collect(),
            rate_hz: info.rate_hz,
            server_pid,
            info: *info,
        }
    }
}

/// Asks every connected server for its instances (within `options.timeout`), sorted by name.
pub(crate) fn discover(
    node: &Node<ipc::Service>,
    options: &ClientOptions,
    reply_tag: u64,
) -> Result<Vec<InstanceDescription>, ClientError> {
    let deadline = Instant::now() + options.timeout;
    let connection: Connection<DiscoveryRequest, DiscoveryResponse> =
        Connection::open(node, &Endpoint::discovery(), reply_tag, options.wait)?;
    let request = DiscoveryRequest {
        version: PROTOCOL_VERSION,
        wake: options.wait.wake_code(),
        seq: 1,
        reply_tag,
    };
    let (pending, servers) = connection.send(request)?;
    let mut found = Vec::new();
    let mut answers = 0;
    // A killed server still counts as connected: it never answers, and the wait ends at the
    // deadline with what the live servers said.
    connection.wait_for(options.wait, deadline, || {
        while let Some(response) = pending
            .receive()
            .map_err(|e| ClientError::ipc("receiving discovery", e))?
        {
            answers += 1;
            if response.status == status::OK && response.seq == request.seq {
                found.extend(
                    response
                        .instances()
                        .iter()
                        .map(|info| InstanceDescription::from_wire(info, response.server_pid)),
                );
            }
        }
        Ok((answers >= servers).then_some(()))
    })?;
    found.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(found)
}

/// Lists the instances of every running server (a node of its own; see [`crate::Client::describe`]
/// to ask through an existing client).
pub fn list_instances(options: &ClientOptions) -> Result<Vec<InstanceDescription>, ClientError> {
    let node = create_node("ikd-discover", options)?;
    discover(&node, options, crate::reply_tag::new_reply_tag())
}
