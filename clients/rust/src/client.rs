//! [`Client`]: steps one served instance.

use crate::connection::{create_node, Connection};
use crate::discovery::{discover, InstanceDescription};
use crate::{ClientError, ClientOptions};
use iceoryx2::prelude::*;
use ikd_wire::codes::status;
use ikd_wire::{Endpoint, StepRequest, StepResponse, MAX_JOINTS, MAX_TASK_ROWS, PROTOCOL_VERSION};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Instant;

/// A reply tag unique among live processes: the pid and a per-process counter.
pub(crate) fn new_reply_tag() -> u64 {
    static NEXT: AtomicU32 = AtomicU32::new(1);
    (u64::from(std::process::id()) << 32) | u64::from(NEXT.fetch_add(1, Ordering::Relaxed))
}

/// A step request for `q` and `dx` with every setting left at the instance's defaults.
pub fn step_request(q: &[f64], dx: &[f64]) -> Result<StepRequest, ClientError> {
    let too_large = |what, got, max| ClientError::TooLarge { what, got, max };
    if q.len() > MAX_JOINTS {
        return Err(too_large("q", q.len(), MAX_JOINTS));
    }
    if dx.len() > MAX_TASK_ROWS {
        return Err(too_large("dx", dx.len(), MAX_TASK_ROWS));
    }
    let mut req = StepRequest::zeroed();
    req.version = PROTOCOL_VERSION;
    req.n_joints = q.len() as u32;
    req.n_rows = dx.len() as u32;
    req.q[..q.len()].copy_from_slice(q);
    req.dx[..dx.len()].copy_from_slice(dx);
    Ok(req)
}

/// A connection to one instance's step endpoint. It survives its server: after a timeout or
/// a lost server it drops its ports, and the next call opens them afresh, so the same client
/// resumes once a server serves the instance again.
pub struct Client {
    instance: String,
    names: Endpoint,
    node: Node<ipc::Service>,
    options: ClientOptions,
    reply_tag: u64,
    seq: u64,
    connection: Option<Connection<StepRequest, StepResponse>>,
}

impl Client {
    /// Connects to `instance`; fails at once if no server serves it.
    pub fn connect(instance: &str, options: ClientOptions) -> Result<Self, ClientError> {
        let names = Endpoint::step(instance).map_err(|e| ClientError::NoServer {
            service: instance.to_string(),
            why: e.to_string(),
        })?;
        let node = create_node("ikd-client", &options)?;
        let mut client = Self {
            instance: instance.to_string(),
            names,
            node,
            options,
            reply_tag: new_reply_tag(),
            seq: 0,
            connection: None,
        };
        client.ensure_connected()?;
        Ok(client)
    }

    pub fn instance(&self) -> &str {
        &self.instance
    }

    pub fn options(&self) -> &ClientOptions {
        &self.options
    }

    /// Opens the connection if the last one was dropped.
    fn ensure_connected(&mut self) -> Result<(), ClientError> {
        if self.connection.is_none() {
            let connection =
                Connection::open(&self.node, &self.names, self.reply_tag, self.options.wait)?;
            self.connection = Some(connection);
        }
        Ok(())
    }

    /// Forgets the connection after a failure. Dead nodes (a killed server) are cleaned up
    /// so the next open sees only live servers; this costs tens of µs, only on failures.
    fn disconnect(&mut self) {
        self.connection = None;
        self.node.try_cleanup_dead_nodes();
    }

    /// One step. `req.seq`, `version`, `wake` and `reply_tag` are set by the client; the
    /// rest is sent as given. A refusal is `Err(Rejected)`; an `Ok` response has status OK.
    pub fn step(&mut self, req: &StepRequest) -> Result<StepResponse, ClientError> {
        let result = self.exchange(req);
        if result.as_ref().is_err_and(ClientError::is_connection_lost) {
            self.disconnect();
        }
        let resp = result?;
        if resp.status != status::OK {
            return Err(ClientError::Rejected {
                status: resp.status,
                detail: resp.detail_str().into_owned(),
            });
        }
        Ok(resp)
    }

    fn exchange(&mut self, req: &StepRequest) -> Result<StepResponse, ClientError> {
        // iceoryx2 captures SIGINT/SIGTERM once it is loaded, so a caller stepping in a loop
        // would never stop on Ctrl-C: surface the signal as an error instead.
        if iceoryx2_bb_posix::signal::SignalHandler::termination_requested() {
            return Err(ClientError::Interrupted);
        }
        self.seq += 1;
        let mut req = *req;
        req.version = PROTOCOL_VERSION;
        req.seq = self.seq;
        req.reply_tag = self.reply_tag;
        req.wake = self.options.wait.wake_code();
        let (timeout, wait) = (self.options.timeout, self.options.wait);
        let deadline = Instant::now() + timeout;
        self.ensure_connected()?;
        let connection = self.connection.as_ref().expect("just connected");
        let service = &self.names.rpc;
        let (pending, servers) = connection.send(req)?;
        if servers == 0 {
            return Err(ClientError::NoServer {
                service: service.clone(),
                why: "no server is connected".into(),
            });
        }
        let response = connection.wait_for(wait, deadline, || {
            // Read the connection state first: the server disconnects right after
            // responding, so a response sent before the disconnect is then visible.
            let connected = pending.is_connected();
            match pending.receive() {
                Ok(Some(response)) => Ok(Some(*response.payload())),
                Ok(None) if !connected => Err(ClientError::NoServer {
                    service: service.clone(),
                    why: "the server dropped the request unanswered".into(),
                }),
                Ok(None) => Ok(None),
                Err(e) => Err(ClientError::ipc("receiving the response", e)),
            }
        })?;
        let response = response.ok_or(ClientError::Timeout {
            service: service.clone(),
            after: timeout,
        })?;
        if response.seq != req.seq || response.version != PROTOCOL_VERSION {
            return Err(ClientError::Protocol(format!(
                "sent seq {} (version {PROTOCOL_VERSION}), got seq {} (version {})",
                req.seq, response.seq, response.version
            )));
        }
        Ok(response)
    }

    /// The served description of this client's instance (via discovery).
    pub fn describe(&self) -> Result<InstanceDescription, ClientError> {
        discover(&self.node, &self.options, self.reply_tag)?
            .into_iter()
            .find(|d| d.name == self.instance)
            .ok_or_else(|| ClientError::NoServer {
                service: self.names.rpc.clone(),
                why: "no server lists this instance".into(),
            })
    }
}
