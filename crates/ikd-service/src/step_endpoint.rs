//! One instance's step endpoint (protocol version 2): the attach service through which
//! clients connect, the response-ready notifier that wakes them, and the attached clients,
//! whose steps arrive on their request boards and are answered on their reply boards.

use crate::attached::Attached;
use crate::endpoint::{Owner, ServedEndpoint, WakeRequest};
use crate::fixed_text::write_text;
use crate::{Limits, ServeError};
use iceoryx2::prelude::*;
use ikd_wire::codes::{status, wake};
use ikd_wire::{
    AttachRequest, AttachResponse, Endpoint, StepRequest, StepResponse, PROTOCOL_VERSION,
};

pub struct StepEndpoint {
    instance: String,
    attach: ServedEndpoint<AttachRequest, AttachResponse>,
    /// At most `max_clients`; allocated up front.
    clients: Vec<Attached>,
    max_clients: usize,
    /// Where each answer is computed before it is copied to its reply board.
    response: StepResponse,
    /// Carries the instance to every event logged while answering its steps.
    span: tracing::Span,
}

/// Why an attach request is refused: its status and detail.
type Refused = (u32, String);

impl StepEndpoint {
    /// Creates the instance's attach and response-ready services. Fails if another server
    /// already serves the instance.
    pub fn open(
        node: &Node<ipc::Service>,
        instance: &str,
        names: Endpoint,
        limits: &Limits,
    ) -> Result<Self, ServeError> {
        let attach = ServedEndpoint::open(node, names, Owner::Instance(instance), limits, 1, 1)?;
        Ok(Self {
            instance: instance.to_string(),
            attach,
            clients: Vec::with_capacity(limits.max_clients),
            max_clients: limits.max_clients,
            response: StepResponse::zeroed(),
            span: tracing::info_span!("steps", instance),
        })
    }

    pub fn names(&self) -> &Endpoint {
        self.attach.names()
    }

    /// Answers the waiting attach requests, opening each new client's boards (this
    /// allocates: it happens once per connection, never per step). Returns how many.
    pub fn answer_attach(&mut self, node: &Node<ipc::Service>) -> usize {
        let Self {
            instance,
            attach,
            clients,
            max_clients,
            ..
        } = self;
        attach.answer_pending(|req, resp| {
            *resp = AttachResponse::zeroed();
            resp.version = PROTOCOL_VERSION;
            resp.reply_tag = req.reply_tag;
            resp.status = match attach_client(node, instance, clients, *max_clients, req) {
                Ok(()) => status::OK,
                Err((code, detail)) => {
                    tracing::warn!(
                        instance = instance.as_str(),
                        reply_tag = format_args!("{:016x}", req.reply_tag),
                        status = status::name(code),
                        detail,
                        "attach refused"
                    );
                    write_text(&mut resp.detail, &detail);
                    code
                }
            };
        })
    }

    /// Answers every attached client's new request with `answer`, copying each answer to the
    /// client's reply board and waking the client as it asked. Returns how many were
    /// answered. Allocation-free: an idle client costs one atomic load.
    pub fn answer_steps(
        &mut self,
        mut answer: impl FnMut(&StepRequest, &mut StepResponse),
    ) -> usize {
        let mut answered = 0;
        let mut span = None;
        for client in &mut self.clients {
            let Some(request) = client.new_request() else {
                continue;
            };
            span.get_or_insert_with(|| self.span.enter());
            answer(&request, &mut self.response);
            client.reply(&self.response);
            self.attach.wake(request.wake());
            answered += 1;
        }
        answered
    }

    /// Lets go of the clients whose request board has no writer any more (disconnected, or
    /// dead and cleaned up). Returns how many.
    pub fn release_abandoned(&mut self) -> usize {
        let before = self.clients.len();
        let instance = self.instance.as_str();
        self.clients.retain(|client| {
            let abandoned = client.is_abandoned();
            if abandoned {
                tracing::info!(
                    instance,
                    reply_tag = format_args!("{:016x}", client.reply_tag()),
                    "client detached"
                );
            }
            !abandoned
        });
        before - self.clients.len()
    }
}

/// Attaches the client `req` names, unless it is attached already.
/// An attach refusal's detail travels in 96 bytes: the board and what is wrong with it come
/// first (iceoryx2's error variant without its type's name), what the server was doing last.
fn board_detail(e: &ServeError) -> String {
    match e {
        ServeError::Ipc {
            what,
            service,
            error,
        } => {
            let variant = error.rsplit("::").next().unwrap_or(error);
            format!("{service}: {variant} ({what})")
        }
        other => other.to_string(),
    }
}

fn attach_client(
    node: &Node<ipc::Service>,
    instance: &str,
    clients: &mut Vec<Attached>,
    max_clients: usize,
    req: &AttachRequest,
) -> Result<(), Refused> {
    if req.version != PROTOCOL_VERSION {
        return Err((
            status::BAD_VERSION,
            format!(
                "version is {}, this server speaks {PROTOCOL_VERSION}",
                req.version
            ),
        ));
    }
    if !wake::ALL.contains(&req.wake) {
        return Err((
            status::INVALID_SETTING,
            format!(
                "wake {} is not 0 (none), 1 (tagged) or 2 (broadcast)",
                req.wake
            ),
        ));
    }
    if req.reply_tag == 0 {
        return Err((status::NO_BOARDS, "reply_tag must not be 0".into()));
    }
    if clients.iter().any(|c| c.reply_tag() == req.reply_tag) {
        return Ok(());
    }
    if clients.len() >= max_clients {
        // Make room for the newcomer if some attached client is gone.
        node.try_cleanup_dead_nodes();
        clients.retain(|c| !c.is_abandoned());
    }
    if clients.len() >= max_clients {
        return Err((
            status::TOO_MANY_CLIENTS,
            format!("'{instance}' already serves {max_clients} clients (ikd serve --max-clients)"),
        ));
    }
    let opening = std::time::Instant::now();
    let client = Attached::open(node, instance, req.reply_tag)
        .map_err(|e| (status::NO_BOARDS, board_detail(&e)))?;
    // Opening the boards holds up the serving loop, every instance's steps included: logged,
    // so that a deployment sees what a connecting client costs.
    tracing::info!(
        instance,
        reply_tag = format_args!("{:016x}", req.reply_tag),
        open_us = opening.elapsed().as_micros() as u64,
        "client attached"
    );
    clients.push(client);
    Ok(())
}
