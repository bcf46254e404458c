//! [`Client`]: steps one served instance.

use crate::boards::ClientBoards;
use crate::connection::{create_node, Connection};
use crate::discovery::{discover, InstanceDescription};
use crate::{ClientError, ClientOptions};
use iceoryx2::prelude::*;
use ikd_wire::codes::status;
use ikd_wire::{
    AttachRequest, AttachResponse, Endpoint, StepRequest, StepResponse, MAX_JOINTS, MAX_TASK_ROWS,
    PROTOCOL_VERSION,
};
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

/// One attachment to an instance: the boards the steps travel on and the attach endpoint's
/// ports, whose notifier and listener wake the server and this client for every step.
struct Attachment {
    boards: ClientBoards,
    connection: Connection<AttachRequest, AttachResponse>,
}

/// A connection to one instance's step endpoint. It survives its server: after a timeout or
/// a lost server it drops its boards and ports, and the next call attaches afresh (with a
/// new reply tag), so the same client resumes once a server serves the instance again.
///
/// A step allocates nothing: the request is copied onto the client's request board, the
/// server notified, and the answer read off its reply board.
pub struct Client {
    instance: String,
    names: Endpoint,
    node: Node<ipc::Service>,
    options: ClientOptions,
    /// Names this client's discovery listener.
    reply_tag: u64,
    seq: u64,
    attachment: Option<Attachment>,
}

impl Client {
    /// Connects to `instance` (attaching to its server); fails at once if no server serves
    /// it, or within the timeout if the server does not answer.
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
            attachment: None,
        };
        client.ensure_attached()?;
        Ok(client)
    }

    pub fn instance(&self) -> &str {
        &self.instance
    }

    pub fn options(&self) -> &ClientOptions {
        &self.options
    }

    /// Attaches afresh if the last attachment was dropped.
    fn ensure_attached(&mut self) -> Result<(), ClientError> {
        if self.attachment.is_none() {
            let result = self.attach();
            if result.as_ref().is_err_and(ClientError::is_connection_lost) {
                self.node.try_cleanup_dead_nodes();
            }
            self.attachment = Some(result?);
        }
        Ok(())
    }

    /// Creates the boards of a fresh reply tag and asks the server to serve them.
    fn attach(&self) -> Result<Attachment, ClientError> {
        let reply_tag = new_reply_tag();
        let wait = self.options.wait;
        let boards = ClientBoards::create(&self.node, &self.instance, reply_tag)?;
        let connection: Connection<AttachRequest, AttachResponse> =
            Connection::open(&self.node, &self.names, reply_tag, wait)?;
        let deadline = Instant::now() + self.options.timeout;
        let service = &self.names.rpc;
        let request = AttachRequest {
            version: PROTOCOL_VERSION,
            wake: wait.wake_code(),
            reply_tag,
        };
        let (pending, servers) = connection.send(request)?;
        if servers == 0 {
            return Err(ClientError::NoServer {
                service: service.clone(),
                why: "no server is connected".into(),
            });
        }
        let response = connection.wait_for(wait, deadline, || {
            let connected = pending.is_connected();
            match pending.receive() {
                Ok(Some(response)) => Ok(Some(*response.payload())),
                Ok(None) if !connected => Err(ClientError::NoServer {
                    service: service.clone(),
                    why: "the server dropped the attach request unanswered".into(),
                }),
                Ok(None) => Ok(None),
                Err(e) => Err(ClientError::ipc("receiving the attach response", e)),
            }
        })?;
        let response = response.ok_or_else(|| ClientError::Timeout {
            service: service.clone(),
            after: self.options.timeout,
        })?;
        match response.status {
            status::OK => Ok(Attachment { boards, connection }),
            code => Err(ClientError::Unusable {
                service: service.clone(),
                why: format!(
                    "the server refused to attach ({}): {}",
                    status::name(code),
                    response.detail_str()
                ),
            }),
        }
    }

    /// Forgets the attachment after a failure. Dead nodes (a killed server) are cleaned up
    /// so the next attach sees only live servers; this costs tens of µs, only on failures.
    fn disconnect(&mut self) {
        self.attachment = None;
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
        self.ensure_attached()?;
        let (timeout, wait) = (self.options.timeout, self.options.wait);
        let deadline = Instant::now() + timeout;
        let attachment = self.attachment.as_mut().expect("just attached");
        self.seq += 1;
        let mut req = *req;
        req.version = PROTOCOL_VERSION;
        req.seq = self.seq;
        req.reply_tag = attachment.connection.reply_tag();
        req.wake = wait.wake_code();
        attachment.boards.write(&req);
        attachment.connection.notify();
        let service = &self.names.rpc;
        let Attachment { boards, connection } = attachment;
        let response = connection.wait_for(wait, deadline, || {
            // Read the server's presence first: a server that answers and then shuts down
            // lets go of the board after writing, so the answer is then visible.
            let served = boards.has_server();
            match boards.reply_to(req.seq) {
                Some(response) => Ok(Some(response)),
                None if !served => Err(ClientError::NoServer {
                    service: service.clone(),
                    why: "the server let go of this client unanswered (it shut down)".into(),
                }),
                None => Ok(None),
            }
        })?;
        // Lazily: the error's service name is a String, and a step must not allocate.
        let response = response.ok_or_else(|| ClientError::Timeout {
            service: service.clone(),
            after: timeout,
        })?;
        if response.version != PROTOCOL_VERSION {
            return Err(ClientError::Protocol(format!(
                "sent version {PROTOCOL_VERSION}, got a reply of version {}",
                response.version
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
