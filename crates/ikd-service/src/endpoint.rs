//! The server side of one request-response endpoint (an instance's attach or pose service,
//! or discovery): the server port and a response-ready notifier that wakes the requesters,
//! created on the thread that starts the server and used on the control thread
//! (`crate::control`) or the pose threads (`crate::pose`), hence `ipc_threadsafe` ports
//! (wire-identical to the clients' `ipc` ones). The serving thread wakes the clients of an instance's steps with
//! a notifier of its own on the same response-ready service (`crate::step_endpoint`).
//! Requests announce themselves on the one request-ready event service every endpoint shares
//! (`crate::wakeup`).

use crate::{Limits, ServeError};
use iceoryx2::active_request::ActiveRequest;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::server::ServerCreateError;
use iceoryx2::service::port_factory::{event, request_response};
use iceoryx2::service::Service;
use ikd_wire::codes::wake;
use ikd_wire::{
    listener_name, AttachRequest, DiscoveryRequest, Endpoint, PoseRequest, StepRequest,
};
use std::fmt::Debug;

/// How a request asks to be woken when its response is ready.
pub trait WakeRequest {
    /// `(wake, reply_tag)`.
    fn wake(&self) -> (u32, u64);
}

impl WakeRequest for StepRequest {
    fn wake(&self) -> (u32, u64) {
        (self.wake, self.reply_tag)
    }
}

impl WakeRequest for AttachRequest {
    fn wake(&self) -> (u32, u64) {
        (self.wake, self.reply_tag)
    }
}

impl WakeRequest for PoseRequest {
    fn wake(&self) -> (u32, u64) {
        (self.wake, self.reply_tag)
    }
}

impl WakeRequest for DiscoveryRequest {
    fn wake(&self) -> (u32, u64) {
        (self.wake, self.reply_tag)
    }
}

/// Whose service this is, for error messages.
#[derive(Debug, Clone, Copy)]
pub enum Owner<'a> {
    Instance(&'a str),
    Discovery,
}

/// The service type of the control and pose threads' ports, which are created on the thread
/// that starts the server and used on those threads.
pub type Control = ipc_threadsafe::Service;

/// Notifiers of an instance's response-ready service per server: the control thread's (attach
/// answers) and the serving thread's (steps).
pub const INSTANCE_NOTIFIERS_PER_SERVER: usize = 2;

/// A request received at a served endpoint, to be answered with [`respond`] (on any thread:
/// `ipc_threadsafe` requests may move). Dropped unanswered, it tells its client that no
/// response will come.
pub type Active<Req, Resp> = ActiveRequest<Control, Req, (), Resp, ()>;

/// A served endpoint. The port factories are kept so the services live as long as the ports.
pub struct ServedEndpoint<Req: Debug + ZeroCopySend, Resp: Debug + ZeroCopySend + 'static> {
    /// Carries the service name to every event logged while serving it.
    span: tracing::Span,
    _rpc: request_response::PortFactory<Control, Req, (), Resp, ()>,
    server: Server<Control, Req, (), Resp, ()>,
    response_ready: event::PortFactory<Control>,
    /// The response-ready service's name, for errors.
    response_ready_name: String,
    notifier: Notifier<Control>,
}

pub(crate) fn ipc_error(
    what: &'static str,
    service: &str,
    error: impl std::fmt::Display,
) -> ServeError {
    ServeError::Ipc {
        what,
        service: service.to_string(),
        error: error.to_string(),
    }
}

pub(crate) fn service_name(name: &str) -> Result<ServiceName, ServeError> {
    ServiceName::new(name).map_err(|e| ipc_error("naming", name, format!("{e:?}")))
}

/// How many client ports (and response-ready listeners) an endpoint's services allow, and how
/// many notifiers its response-ready service allows.
#[derive(Debug, Clone, Copy)]
pub struct Ports {
    pub clients: usize,
    pub notifiers: usize,
}

/// An endpoint's response-ready service: one listener per client port, `ports.notifiers`
/// notifiers. Opened by the control thread's node and by the serving thread's, alike.
pub fn open_response_ready<S: Service>(
    node: &Node<S>,
    name: &str,
    limits: &Limits,
    ports: Ports,
) -> Result<event::PortFactory<S>, ServeError> {
    node.service_builder(&service_name(name)?)
        .event()
        .max_notifiers(ports.notifiers)
        .max_listeners(ports.clients)
        .max_nodes(limits.max_nodes)
        .open_or_create()
        .map_err(|e| ipc_error("opening the event service", name, e))
}

impl<Req, Resp> ServedEndpoint<Req, Resp>
where
    Req: Debug + ZeroCopySend + WakeRequest,
    Resp: Debug + ZeroCopySend + Default + 'static,
{
    /// Opens (or creates) the endpoint's services and its ports. `max_servers` is 1 for an
    /// attach endpoint (one owner per instance) and larger for discovery (every server answers).
    pub fn open(
        node: &Node<Control>,
        names: &Endpoint,
        owner: Owner<'_>,
        limits: &Limits,
        max_servers: usize,
        ports: Ports,
        max_active_requests: usize,
    ) -> Result<Self, ServeError> {
        let rpc = node
            .service_builder(&service_name(&names.rpc)?)
            .request_response::<Req, Resp>()
            .max_servers(max_servers)
            .max_clients(ports.clients)
            .max_nodes(limits.max_nodes)
            .max_active_requests_per_client(max_active_requests)
            .max_response_buffer_size(1)
            .max_loaned_requests(1)
            .open_or_create()
            .map_err(|e| ipc_error("opening the request-response service", &names.rpc, e))?;
        let server = rpc
            .server_builder()
            .create()
            .map_err(|e| match (e, owner) {
                (ServerCreateError::ExceedsMaxSupportedServers, Owner::Instance(instance)) => {
                    ServeError::AlreadyServed {
                        instance: instance.to_string(),
                        service: names.rpc.clone(),
                    }
                }
                (e, _) => ipc_error("creating the server port", &names.rpc, e),
            })?;
        let response_ready = open_response_ready(node, &names.response_ready, limits, ports)?;
        let notifier = response_ready
            .notifier_builder()
            .create()
            .map_err(|e| ipc_error("creating the notifier", &names.response_ready, e))?;
        Ok(Self {
            span: tracing::info_span!("endpoint", service = %names.rpc),
            _rpc: rpc,
            server,
            response_ready,
            response_ready_name: names.response_ready.clone(),
            notifier,
        })
    }

    /// Hands every request waiting at the server port to `take`; returns how many. IPC
    /// failures are logged and end the batch; they never panic.
    ///
    /// The loop calls this on every pass for the endpoints it polls directly, so an empty
    /// endpoint costs one shared-memory check: the span is entered only once a request is in.
    pub fn take_pending(&self, mut take: impl FnMut(Active<Req, Resp>)) -> usize {
        let mut taken = 0;
        let mut span = None;
        loop {
            let received = self.server.receive();
            if !matches!(received, Ok(None)) {
                span.get_or_insert_with(|| self.span.enter());
            }
            match received {
                Ok(Some(active)) => take(active),
                Ok(None) => return taken,
                Err(e) => {
                    tracing::warn!(error = ?e, "receiving a request failed");
                    return taken;
                }
            }
            taken += 1;
        }
    }

    /// Answers every request waiting at the server port with `answer`, writing the response
    /// in place in shared memory, and wakes each requester as it asked. Returns how many
    /// requests were answered.
    pub fn answer_pending(&self, mut answer: impl FnMut(&Req, &mut Resp)) -> usize {
        self.take_pending(|active| respond(&self.notifier, active, &mut answer))
    }

    /// The endpoint's own notifier, which wakes the requesters of the answers [`respond`]s.
    pub fn notifier(&self) -> &Notifier<Control> {
        &self.notifier
    }

    /// Another notifier of the endpoint's response-ready service, for a thread that answers
    /// requests of this endpoint beside the one that receives them.
    pub fn extra_notifier(&self) -> Result<Notifier<Control>, ServeError> {
        self.response_ready
            .notifier_builder()
            .create()
            .map_err(|e| ipc_error("creating a notifier", &self.response_ready_name, e))
    }
}

/// Answers `active` with `answer`, writing the response in place in shared memory, and wakes
/// its requester with `notifier` as it asked. IPC failures are logged, never panic.
pub fn respond<Req, Resp>(
    notifier: &Notifier<Control>,
    active: Active<Req, Resp>,
    answer: impl FnOnce(&Req, &mut Resp),
) where
    Req: Debug + ZeroCopySend + WakeRequest,
    Resp: Debug + ZeroCopySend + Default + 'static,
{
    let loan = match active.loan_uninit() {
        Ok(loan) => loan,
        Err(e) => {
            tracing::warn!(error = ?e, "loaning a response failed");
            return;
        }
    };
    let mut response = loan.write_payload(Resp::default());
    answer(active.payload(), response.payload_mut());
    if let Err(e) = response.send() {
        // The client went away (timed out, or was killed) before its answer.
        tracing::debug!(error = ?e, "sending a response failed");
    }
    wake_client(notifier, active.payload().wake());
}

/// Wakes the client of a request answered as it asked: its own listener, every listener, or
/// none.
pub fn wake_client<S: Service>(notifier: &Notifier<S>, (mode, tag): (u32, u64)) {
    let result = match mode {
        wake::TAGGED => {
            let name = listener_name(tag);
            let mut result = Ok(());
            notifier.for_each_listener(|listener, details| {
                if details.listener_name.as_str().as_bytes() == name {
                    result = listener.notify();
                    CallbackProgression::Stop
                } else {
                    CallbackProgression::Continue
                }
            });
            result
        }
        wake::BROADCAST => notifier.notify().map(|_| ()),
        _ => Ok(()),
    };
    if let Err(e) = result {
        tracing::debug!(error = ?e, "waking a client failed");
    }
}
