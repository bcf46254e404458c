//! The server's one request-ready listener. Every client, whatever endpoint it calls, notifies
//! the shared event service `ikd/request-ready` after sending a request, with its endpoint's
//! request id as the event id (`ikd_wire::Endpoint::request_id`). The server sleeps on this
//! single listener and, when woken, polls only the endpoints whose ids it drained: the cost of
//! a request no longer grows with the number of instances served.
//!
//! Notifications of one id are counted, never lost, but several endpoints may share an id
//! (ids are a hash of the endpoint name), and every server in the namespace hears every
//! client's notification: an id names the endpoints *to poll*, not a request that surely is
//! there. A foreign or misbehaving client that does not notify is still answered by the
//! server's periodic sweep of every endpoint.

use crate::endpoint::{ipc_error, service_name};
use crate::ServeError;
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::event;
use ikd_wire::{MAX_REQUEST_ID, REQUEST_READY_NAME};

/// Limits of the shared request-ready service. They do not depend on any server's options:
/// whichever server creates the service fixes them, and a server that asked for more when
/// opening it would fail to start.
pub const REQUEST_READY_NOTIFIERS: usize = 4096;
/// One listener per server.
pub const REQUEST_READY_LISTENERS: usize = 16;
/// Processes (each ikd Rust client is one node) that may hold the service open.
pub const REQUEST_READY_NODES: usize = 1024;

/// Which endpoints the drained notifications name: a flag per request id.
pub struct Ready {
    flags: [bool; MAX_REQUEST_ID + 1],
    any: bool,
}

impl Ready {
    fn new() -> Self {
        Self {
            flags: [false; MAX_REQUEST_ID + 1],
            any: false,
        }
    }

    fn mark(&mut self, id: usize) {
        if let Some(flag) = self.flags.get_mut(id) {
            *flag = true;
            self.any = true;
        }
    }

    /// Calls `f` with every marked id and clears the marks.
    pub fn take(&mut self, mut f: impl FnMut(usize)) {
        if !std::mem::take(&mut self.any) {
            return;
        }
        for (id, flag) in self.flags.iter_mut().enumerate() {
            if std::mem::take(flag) {
                f(id);
            }
        }
    }
}

/// The listener and its service (kept so the service lives as long as the listener).
pub struct RequestReady {
    _service: event::PortFactory<ipc::Service>,
    listener: Listener<ipc::Service>,
    ready: Ready,
}

/// What a wait ended with.
pub enum Woken {
    /// Notifications were drained (or none arrived before the timeout).
    Events,
    /// A signal interrupted the wait.
    Interrupted,
}

impl RequestReady {
    pub fn open(node: &Node<ipc::Service>) -> Result<Self, ServeError> {
        let service = node
            .service_builder(&service_name(REQUEST_READY_NAME)?)
            .event()
            .event_id_max_value(MAX_REQUEST_ID)
            .max_notifiers(REQUEST_READY_NOTIFIERS)
            .max_listeners(REQUEST_READY_LISTENERS)
            .max_nodes(REQUEST_READY_NODES)
            .open_or_create()
            .map_err(|e| ipc_error("opening the event service", REQUEST_READY_NAME, e))?;
        let listener = service
            .listener_builder()
            .create()
            .map_err(|e| ipc_error("creating the listener", REQUEST_READY_NAME, e))?;
        Ok(Self {
            _service: service,
            listener,
            ready: Ready::new(),
        })
    }

    /// Drains the pending notifications without blocking.
    pub fn poll(&mut self) -> &mut Ready {
        let ready = &mut self.ready;
        if let Err(e) = self.listener.try_wait(|a| ready.mark(a.id.as_value())) {
            tracing::warn!(error = ?e, "draining request-ready notifications failed");
        }
        &mut self.ready
    }

    /// Sleeps until a notification arrives or `timeout` passes, then drains them all.
    pub fn wait(&mut self, timeout: std::time::Duration) -> Result<Woken, ServeError> {
        let ready = &mut self.ready;
        match self
            .listener
            .timed_wait(|a| ready.mark(a.id.as_value()), timeout)
        {
            Ok(_) => Ok(Woken::Events),
            Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal) => {
                Ok(Woken::Interrupted)
            }
            Err(e) => Err(ipc_error("waiting", REQUEST_READY_NAME, e)),
        }
    }

    pub fn ready(&mut self) -> &mut Ready {
        &mut self.ready
    }
}
