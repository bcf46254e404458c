//! Attaching a client to an instance (protocol version 2): create the boards of a fresh reply
//! tag, open the attach endpoint, ask the server to serve the boards, and wait for its answer.
//!
//! The answer takes milliseconds (the server opens both boards first, more on a loaded
//! machine), which can be longer than a control loop's step timeout. So an unanswered attach is
//! kept across calls, each waiting at most its own timeout, until [`ATTACH_PATIENCE`] has
//! passed; a client that sent a new attach request on every call instead might never connect.

use crate::boards::ClientBoards;
use crate::connection::{Connection, Pending};
use crate::{ClientError, WaitStrategy};
use iceoryx2::prelude::*;
use ikd_wire::codes::status;
use ikd_wire::{AttachRequest, AttachResponse, Endpoint, PROTOCOL_VERSION};
use std::time::{Duration, Instant};

/// How long an attach request may go unanswered, over however many calls, before the client
/// gives up on it (or its timeout, if longer).
pub const ATTACH_PATIENCE: Duration = Duration::from_secs(1);

/// A client the server serves: the boards the steps travel on and the attach endpoint's
/// ports, whose notifier and listener wake the server and the client for every step.
pub(crate) struct Attachment {
    pub boards: ClientBoards,
    pub connection: Connection<AttachRequest, AttachResponse>,
    /// The attach service's name, for errors.
    pub service: String,
}

/// An attach request sent, its answer not in yet.
pub(crate) struct Attaching {
    boards: ClientBoards,
    connection: Connection<AttachRequest, AttachResponse>,
    pending: Pending<AttachRequest, AttachResponse>,
    /// How long the answer may take, and when the client gives up on it.
    patience: Duration,
    gives_up: Instant,
}

/// What waiting for an attach answer came to.
pub(crate) enum Attached {
    Yes(Attachment),
    /// Not answered yet; keep waiting on the next call.
    NotYet(Attaching),
}

impl Attaching {
    /// Creates the boards of a fresh reply tag and sends the attach request. Fails at once if
    /// no server serves the instance.
    pub fn start(
        node: &Node<ipc::Service>,
        names: &Endpoint,
        instance: &str,
        wait: WaitStrategy,
        timeout: Duration,
    ) -> Result<Self, ClientError> {
        let reply_tag = crate::reply_tag::new_reply_tag();
        let boards = ClientBoards::create(node, instance, reply_tag)?;
        let connection = Connection::open(node, names, reply_tag, wait)?;
        let (pending, servers) = connection.send(AttachRequest {
            version: PROTOCOL_VERSION,
            wake: wait.wake_code(),
            reply_tag,
        })?;
        if servers == 0 {
            return Err(ClientError::NoServer {
                service: names.rpc.clone(),
                why: "no server is connected".into(),
            });
        }
        let patience = ATTACH_PATIENCE.max(timeout);
        Ok(Self {
            boards,
            connection,
            pending,
            patience,
            gives_up: Instant::now() + patience,
        })
    }

    /// Waits for the answer until `deadline` (or until the client gives up on it, if that is
    /// sooner). A refusal, a server that dropped the request, and giving up are errors.
    pub fn wait(
        self,
        service: &str,
        wait: WaitStrategy,
        deadline: Instant,
    ) -> Result<Attached, ClientError> {
        let pending = &self.pending;
        let response = self
            .connection
            .wait_for(wait, deadline.min(self.gives_up), || {
                let connected = pending.is_connected();
                match pending.receive() {
                    Ok(Some(response)) => Ok(Some(*response.payload())),
                    Ok(None) if !connected => Err(ClientError::NoServer {
                        service: service.to_string(),
                        why: "the server dropped the attach request unanswered".into(),
                    }),
                    Ok(None) => Ok(None),
                    Err(e) => Err(ClientError::ipc("receiving the attach response", e)),
                }
            })?;
        match response {
            Some(response) if response.status == status::OK => Ok(Attached::Yes(Attachment {
                boards: self.boards,
                connection: self.connection,
                service: service.to_string(),
            })),
            Some(response) => Err(ClientError::Unusable {
                service: service.to_string(),
                why: format!(
                    "the server refused to attach ({}): {}",
                    status::name(response.status),
                    response.detail_str()
                ),
            }),
            None if Instant::now() >= self.gives_up => Err(ClientError::Timeout {
                service: service.to_string(),
                after: self.patience,
            }),
            None => Ok(Attached::NotYet(self)),
        }
    }
}
