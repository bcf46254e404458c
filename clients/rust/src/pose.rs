//! Pose solves through an instance's pose service (`ikd/<instance>/pose`, request-response):
//! the server solves them on worker threads, so they take milliseconds without holding up
//! anyone's steps.

use crate::connection::Connection;
use crate::{ClientError, WaitStrategy};
use iceoryx2::prelude::*;
use ikd_wire::{Endpoint, PoseRequest, PoseResponse, MAX_JOINTS, PROTOCOL_VERSION};
use std::time::{Duration, Instant};

/// The default tolerance of [`pose_request`]: position (m) and rotation (rad) errors below it.
pub const DEFAULT_POSE_TOLERANCE: f64 = 1e-5;
/// The default time budget of [`pose_request`] (the server caps what it grants).
pub const DEFAULT_POSE_TIMEOUT: Duration = Duration::from_millis(5);
/// The default [`PoseRequest::max_restarts`]: as many as the budget allows.
pub const DEFAULT_POSE_RESTARTS: u32 = u32::MAX;
/// The default [`PoseRequest::max_iterations`] of one attempt.
pub const DEFAULT_POSE_ITERATIONS: u32 = 100;

/// A pose request for the tip at `position` (m, base frame) with `rotation` (rows of the
/// rotation matrix base ← tip), starting from `seed` (`None`: the middle of the joint ranges),
/// with the default tolerance, budget, restarts and iterations (TRAC-IK's defaults: 1e-5,
/// 5 ms); change the fields for others.
pub fn pose_request(
    position: [f64; 3],
    rotation: [[f64; 3]; 3],
    seed: Option<&[f64]>,
) -> Result<PoseRequest, ClientError> {
    let seed = seed.unwrap_or(&[]);
    if seed.len() > MAX_JOINTS {
        return Err(ClientError::TooLarge {
            what: "seed",
            got: seed.len(),
            max: MAX_JOINTS,
        });
    }
    let mut req = PoseRequest::zeroed();
    req.version = PROTOCOL_VERSION;
    req.n_joints = seed.len() as u32;
    req.seed[..seed.len()].copy_from_slice(seed);
    req.position = position;
    for (i, row) in rotation.iter().enumerate() {
        req.rotation[3 * i..3 * i + 3].copy_from_slice(row);
    }
    req.tolerance = DEFAULT_POSE_TOLERANCE;
    req.timeout_ms = DEFAULT_POSE_TIMEOUT.as_secs_f64() * 1e3;
    req.max_restarts = DEFAULT_POSE_RESTARTS;
    req.max_iterations = DEFAULT_POSE_ITERATIONS;
    Ok(req)
}

/// An open pose endpoint of one instance.
pub(crate) struct PoseConnection {
    connection: Connection<PoseRequest, PoseResponse>,
    service: String,
}

impl PoseConnection {
    pub fn open(
        node: &Node<ipc::Service>,
        instance: &str,
        wait: WaitStrategy,
    ) -> Result<Self, ClientError> {
        let names = Endpoint::pose(instance).map_err(|e| ClientError::NoServer {
            service: instance.to_string(),
            why: e.to_string(),
        })?;
        let reply_tag = crate::reply_tag::new_reply_tag();
        Ok(Self {
            connection: Connection::open(node, &names, reply_tag, wait)?,
            service: names.rpc,
        })
    }

    /// Sends `req` as request `seq` and waits for its answer, whatever its status: `timeout`
    /// beyond the request's time budget.
    pub fn solve(
        &self,
        req: &PoseRequest,
        seq: u64,
        timeout: Duration,
        wait: WaitStrategy,
    ) -> Result<PoseResponse, ClientError> {
        let mut req = *req;
        req.version = PROTOCOL_VERSION;
        req.seq = seq;
        req.reply_tag = self.connection.reply_tag();
        req.wake = wait.wake_code();
        let budget = Duration::try_from_secs_f64(req.timeout_ms / 1e3).unwrap_or(Duration::ZERO);
        let deadline = Instant::now() + timeout + budget;
        let (pending, servers) = self.connection.send(req)?;
        if servers == 0 {
            return Err(ClientError::NoServer {
                service: self.service.clone(),
                why: "no server is connected".into(),
            });
        }
        let response = self.connection.wait_for(wait, deadline, || {
            let connected = pending.is_connected();
            match pending.receive() {
                Ok(Some(response)) => Ok(Some(*response.payload())),
                Ok(None) if !connected => Err(ClientError::NoServer {
                    service: self.service.clone(),
                    why: "the server dropped the pose request unanswered".into(),
                }),
                Ok(None) => Ok(None),
                Err(e) => Err(ClientError::ipc("receiving the pose response", e)),
            }
        })?;
        let response = response.ok_or_else(|| ClientError::Timeout {
            service: self.service.clone(),
            after: timeout + budget,
        })?;
        if response.version != PROTOCOL_VERSION || response.seq != seq {
            return Err(ClientError::Protocol(format!(
                "sent pose request {seq} (version {PROTOCOL_VERSION}), got the answer to {} (version {})",
                response.seq, response.version
            )));
        }
        Ok(response)
    }
}
