//! The local transport of [`crate::Client`]: one served instance over iceoryx2 shared memory.

use crate::attach::{Attached, Attaching, Attachment};
use crate::connection::create_node;
use crate::discovery::{discover, InstanceDescription};
use crate::pose::PoseConnection;
use crate::reply_tag::new_reply_tag;
use crate::{ClientError, ClientOptions, WaitStrategy};
use iceoryx2::prelude::*;
use ikd_wire::{Endpoint, PoseRequest, PoseResponse, StepRequest, StepResponse, PROTOCOL_VERSION};
use std::time::{Duration, Instant};

/// A connection to one instance's step endpoint. It survives its server: after a timeout or
/// a lost server it drops its boards and ports, and the next call attaches afresh (with a
/// new reply tag), so the same client resumes once a server serves the instance again.
///
/// A step allocates nothing: the request is copied onto the client's request board, the
/// server notified, and the answer read off its reply board.
pub(crate) struct LocalClient {
    instance: String,
    names: Endpoint,
    node: Node<ipc::Service>,
    options: ClientOptions,
    /// Names this client's discovery listener.
    reply_tag: u64,
    seq: u64,
    /// Set once the server has answered an attach request.
    attachment: Option<Attachment>,
    /// An attach request still unanswered (only while `attachment` is `None`).
    attaching: Option<Attaching>,
    /// The instance's pose endpoint, opened by the first [`Client::ik`].
    pose: Option<PoseConnection>,
    pose_seq: u64,
}

impl LocalClient {
    /// Connects to `instance` (attaching to its server); fails at once if no server serves
    /// it, or if the server does not answer within its timeout or [`crate::ATTACH_PATIENCE`],
    /// whichever is longer.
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
            attaching: None,
            pose: None,
            pose_seq: 0,
        };
        loop {
            let error = match client.ensure_attached() {
                Ok(_) => return Ok(client),
                Err(e) => e,
            };
            // A timeout with the attach still pending: its patience is not used up yet.
            if !(matches!(error, ClientError::Timeout { .. }) && client.attaching.is_some()) {
                return Err(error);
            }
        }
    }

    /// The attachment, attaching first if there is none: sends an attach request unless one
    /// is pending, and waits for its answer for at most the timeout. An answer still missing
    /// then is a `Timeout` error, and the next call waits on for the same answer.
    fn ensure_attached(&mut self) -> Result<&mut Attachment, ClientError> {
        // `if let Some(a) = &mut self.attachment { return Ok(a) }` is refused by today's
        // borrow checker (the borrow would extend over the insert below).
        #[allow(clippy::unnecessary_unwrap)]
        if self.attachment.is_some() {
            return Ok(self.attachment.as_mut().expect("checked just above"));
        }
        let (timeout, wait) = (self.options.timeout, self.options.wait);
        let deadline = Instant::now() + timeout;
        let pending = match self.attaching.take() {
            Some(pending) => Ok(pending),
            None => Attaching::start(&self.node, &self.names, &self.instance, wait, timeout),
        };
        match pending.and_then(|p| p.wait(&self.names.rpc, wait, deadline)) {
            Ok(Attached::Yes(attachment)) => Ok(self.attachment.insert(attachment)),
            Ok(Attached::NotYet(pending)) => {
                self.attaching = Some(pending);
                Err(ClientError::Timeout {
                    service: self.names.rpc.clone(),
                    after: timeout,
                })
            }
            Err(e) => {
                // A killed server is cleaned up, so the next attempt sees only live ones.
                self.node.try_cleanup_dead_nodes();
                Err(e)
            }
        }
    }

    /// One step; the server's answer whatever its status. The timeout counts from after
    /// attaching, if this call had to (re)attach.
    pub fn step(&mut self, req: &StepRequest) -> Result<StepResponse, ClientError> {
        // iceoryx2 captures SIGINT/SIGTERM once it is loaded, so a caller stepping in a loop
        // would never stop on Ctrl-C: surface the signal as an error instead.
        if iceoryx2_bb_posix::signal::SignalHandler::termination_requested() {
            return Err(ClientError::Interrupted);
        }
        self.seq += 1;
        let (seq, timeout, wait) = (self.seq, self.options.timeout, self.options.wait);
        let result = exchange(self.ensure_attached()?, req, seq, timeout, wait);
        if result.as_ref().is_err_and(ClientError::is_connection_lost) {
            // Forgets the boards and ports; the next call attaches afresh. Dead nodes (a
            // killed server) are cleaned up so that it sees only live servers; this costs
            // tens of µs, only on failures.
            self.attachment = None;
            self.node.try_cleanup_dead_nodes();
        }
        result
    }

    /// One pose solve on the server's pose workers; the server's answer whatever its status.
    /// The client waits its timeout beyond the request's time budget.
    pub fn ik(&mut self, req: &PoseRequest) -> Result<PoseResponse, ClientError> {
        if iceoryx2_bb_posix::signal::SignalHandler::termination_requested() {
            return Err(ClientError::Interrupted);
        }
        self.pose_seq += 1;
        let (timeout, wait) = (self.options.timeout, self.options.wait);
        let pose = match &mut self.pose {
            Some(pose) => pose,
            slot => slot.insert(PoseConnection::open(&self.node, &self.instance, wait)?),
        };
        let result = pose.solve(req, self.pose_seq, timeout, wait);
        if result.as_ref().is_err_and(ClientError::is_connection_lost) {
            // The next call opens the endpoint afresh, among live servers only.
            self.pose = None;
            self.node.try_cleanup_dead_nodes();
        }
        result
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

/// Writes `req` as step `seq` on the boards and waits for its answer.
fn exchange(
    attachment: &mut Attachment,
    req: &StepRequest,
    seq: u64,
    timeout: Duration,
    wait: WaitStrategy,
) -> Result<StepResponse, ClientError> {
    let Attachment {
        boards,
        connection,
        service,
    } = attachment;
    let deadline = Instant::now() + timeout;
    let mut req = *req;
    req.version = PROTOCOL_VERSION;
    req.seq = seq;
    req.reply_tag = connection.reply_tag();
    req.wake = wait.wake_code();
    boards.write(&req);
    connection.notify();
    let response = connection.wait_for(wait, deadline, || {
        // Read the server's presence first: a server that answers and then shuts down lets
        // go of the board after writing, so the answer is then visible.
        let served = boards.has_server();
        match boards.reply_to(seq) {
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
