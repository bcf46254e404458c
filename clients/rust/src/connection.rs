//! The client side of one endpoint (an instance's attach service, or discovery): the
//! request-response client port, the notifier of the shared request-ready service that wakes
//! the server (with the endpoint's request id as the event id, so the server polls only this
//! endpoint), and (unless spinning) the client's own response-ready listener, named after its
//! reply tag so the server wakes only this client. A step uses the notifier and the listener
//! too; its payloads travel on the client's boards (`crate::boards`).

use crate::{ClientError, ClientOptions, WaitStrategy};
use iceoryx2::pending_response::PendingResponse;
use iceoryx2::port::client::Client as ClientPort;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::event::EventOpenError;
use iceoryx2::service::builder::request_response::RequestResponseOpenError;
use iceoryx2::service::port_factory::{event, request_response};
use ikd_wire::{listener_name, Endpoint};
use std::fmt::Debug;
use std::time::Instant;

pub(crate) type Pending<Req, Resp> = PendingResponse<ipc::Service, Req, (), Resp, ()>;

/// An open endpoint. The port factories are kept so the services outlive the ports.
pub(crate) struct Connection<Req: Debug + ZeroCopySend, Resp: Debug + ZeroCopySend + 'static> {
    _rpc: request_response::PortFactory<ipc::Service, Req, (), Resp, ()>,
    port: ClientPort<ipc::Service, Req, (), Resp, ()>,
    _request_ready: event::PortFactory<ipc::Service>,
    notifier: Notifier<ipc::Service>,
    request_id: EventId,
    /// Names the listener (and, for a step endpoint, the boards).
    reply_tag: u64,
    _response_ready: Option<event::PortFactory<ipc::Service>>,
    listener: Option<Listener<ipc::Service>>,
}

/// A node for `name` in the namespace `options` selects.
pub(crate) fn create_node(
    name: &str,
    options: &ClientOptions,
) -> Result<Node<ipc::Service>, ClientError> {
    let name = NodeName::new(name).map_err(|e| ClientError::ipc("naming the node", e))?;
    let mut builder = NodeBuilder::new().name(&name);
    if let Some(config) = &options.iceoryx {
        builder = builder.config(config);
    }
    builder
        .create::<ipc::Service>()
        .map_err(|e| ClientError::ipc("creating the node", e))
}

fn service_name(name: &str) -> Result<ServiceName, ClientError> {
    ServiceName::new(name).map_err(|e| ClientError::ipc("naming a service", e))
}

/// A service that is not (or no longer, or not yet) there.
fn no_server(service: &str, state: impl Debug) -> ClientError {
    ClientError::NoServer {
        service: service.to_string(),
        why: format!("the service is not available ({state:?}); is `ikd serve` running in this iceoryx2 namespace?"),
    }
}

fn open_event(
    node: &Node<ipc::Service>,
    name: &str,
) -> Result<event::PortFactory<ipc::Service>, ClientError> {
    node.service_builder(&service_name(name)?)
        .event()
        .open()
        .map_err(|e| match e {
            EventOpenError::DoesNotExist
            | EventOpenError::IsMarkedForDestruction
            | EventOpenError::HangsInCreation => no_server(name, e),
            e => ClientError::Unusable {
                service: name.to_string(),
                why: format!("{e:?}"),
            },
        })
}

impl<Req, Resp> Connection<Req, Resp>
where
    Req: Debug + ZeroCopySend + Copy,
    Resp: Debug + ZeroCopySend + 'static,
{
    /// Opens an endpoint a server created; never creates one (a client must not fix the
    /// limits of a service, nor keep a dead server's service alive by creating it).
    pub fn open(
        node: &Node<ipc::Service>,
        names: &Endpoint,
        reply_tag: u64,
        wait: WaitStrategy,
    ) -> Result<Self, ClientError> {
        let rpc = node
            .service_builder(&service_name(&names.rpc)?)
            .request_response::<Req, Resp>()
            .open()
            .map_err(|e| match e {
                RequestResponseOpenError::DoesNotExist
                | RequestResponseOpenError::IsMarkedForDestruction
                | RequestResponseOpenError::HangsInCreation => no_server(&names.rpc, e),
                e => ClientError::Unusable {
                    service: names.rpc.clone(),
                    why: format!("{e:?}"),
                },
            })?;
        let port = rpc
            .client_builder()
            .create()
            .map_err(|e| ClientError::Unusable {
                service: names.rpc.clone(),
                why: format!("{e:?}"),
            })?;
        let request_ready = open_event(node, &names.request_ready)?;
        let notifier = request_ready
            .notifier_builder()
            .create()
            .map_err(|e| ClientError::ipc("creating the request-ready notifier", e))?;
        let (response_ready, listener) = match wait {
            WaitStrategy::Spin => (None, None),
            WaitStrategy::Event | WaitStrategy::Hybrid { .. } => {
                let factory = open_event(node, &names.response_ready)?;
                let name = listener_name(reply_tag);
                let name = std::str::from_utf8(&name).expect("listener names are ASCII");
                let listener = factory
                    .listener_builder()
                    .name(
                        &PortName::new(name)
                            .map_err(|e| ClientError::ipc("naming the listener", e))?,
                    )
                    .create()
                    .map_err(|e| ClientError::ipc("creating the response-ready listener", e))?;
                (Some(factory), Some(listener))
            }
        };
        Ok(Self {
            _rpc: rpc,
            port,
            _request_ready: request_ready,
            notifier,
            request_id: EventId::new(names.request_id),
            reply_tag,
            _response_ready: response_ready,
            listener,
        })
    }

    /// Sends `req`, wakes the server(s), and returns the pending response and how many
    /// servers received the request (0: none is connected).
    pub fn send(&self, req: Req) -> Result<(Pending<Req, Resp>, usize), ClientError> {
        let pending = self
            .port
            .send_copy(req)
            .map_err(|e| ClientError::ipc("sending the request", e))?;
        let servers = pending.number_of_server_connections();
        if servers > 0 {
            self.notify();
        }
        Ok((pending, servers))
    }

    pub fn reply_tag(&self) -> u64 {
        self.reply_tag
    }

    /// Tells the server(s) that a request of this endpoint is waiting.
    pub fn notify(&self) {
        // A lost wake-up only costs latency: the server sweeps every endpoint regularly.
        let _ = self.notifier.notify_with_custom_event_id(self.request_id);
    }

    /// Polls `poll` until it yields or `deadline` passes (`None`), waiting as `wait` says.
    ///
    /// Spinning yields the CPU between polls (`sched_yield`): on a machine with few cores the
    /// server that must answer may be runnable on this very CPU (the scheduler puts a woken
    /// client next to the server that woke it), and a client spinning without yielding would
    /// keep it from running until the spin ends.
    pub fn wait_for<T>(
        &self,
        wait: WaitStrategy,
        deadline: Instant,
        mut poll: impl FnMut() -> Result<Option<T>, ClientError>,
    ) -> Result<Option<T>, ClientError> {
        let start = Instant::now();
        let spin_until = match wait {
            WaitStrategy::Spin => deadline,
            WaitStrategy::Event => start,
            WaitStrategy::Hybrid { spin } => start + spin,
        };
        loop {
            if let Some(value) = poll()? {
                return Ok(Some(value));
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            match &self.listener {
                Some(listener) if now >= spin_until => {
                    // Stale notifications (from a response that was polled before its
                    // wake-up arrived) end this wait early; the loop then polls again.
                    match listener.timed_wait(|_| {}, deadline - now) {
                        Ok(_) => {}
                        Err(ListenerWaitError::InterruptSignal) => {
                            return Err(ClientError::Interrupted)
                        }
                        Err(e) => return Err(ClientError::ipc("waiting for the response", e)),
                    }
                }
                _ => std::thread::yield_now(),
            }
        }
    }
}
