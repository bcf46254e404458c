//! One instance's steps as the serving thread sees them (protocol version 2): the attached
//! clients, whose steps arrive on their request boards and are answered on their reply
//! boards, and a notifier of the instance's response-ready service that wakes them. Clients
//! are attached and let go by the control thread (`crate::control`), which hands them over;
//! nothing here opens or closes a port.

use crate::attached::Attached;
use crate::endpoint::{open_response_ready, wake_client, Ports, WakeRequest};
use crate::{Limits, ServeError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::event;
use ikd_wire::{Endpoint, StepRequest, StepResponse};

pub struct StepEndpoint {
    names: Endpoint,
    _response_ready: event::PortFactory<ipc::Service>,
    notifier: Notifier<ipc::Service>,
    /// At most `max_clients` (the control thread hands over no more); allocated up front.
    /// Boxed as they travel: the control thread allocates and frees each client, this thread
    /// only moves pointers.
    #[allow(clippy::vec_box)]
    clients: Vec<Box<Attached>>,
    /// Whether a step was answered since [`StepEndpoint::take_stepped`] last asked.
    stepped: bool,
    /// Where each answer is computed before it is copied to its reply board.
    response: StepResponse,
    /// Carries the instance to every event logged while answering its steps.
    span: tracing::Span,
}

impl StepEndpoint {
    /// Opens the instance's response-ready service (the control thread's node created it with
    /// the same limits) and creates the notifier of the steps.
    pub fn open(
        node: &Node<ipc::Service>,
        instance: &str,
        names: Endpoint,
        limits: &Limits,
        ports: Ports,
    ) -> Result<Self, ServeError> {
        let response_ready = open_response_ready(node, &names.response_ready, limits, ports)?;
        let notifier = response_ready.notifier_builder().create().map_err(|e| {
            crate::endpoint::ipc_error("creating the notifier", &names.response_ready, e)
        })?;
        Ok(Self {
            names,
            _response_ready: response_ready,
            notifier,
            clients: Vec::with_capacity(limits.max_clients),
            stepped: false,
            response: StepResponse::zeroed(),
            span: tracing::info_span!("steps", instance),
        })
    }

    pub fn names(&self) -> &Endpoint {
        &self.names
    }

    /// Starts serving a client the control thread attached. Allocation-free: the control
    /// thread keeps the clients of an instance within `max_clients`, the capacity.
    pub fn add(&mut self, client: Box<Attached>) {
        debug_assert!(self.clients.len() < self.clients.capacity());
        self.clients.push(client);
    }

    /// Stops serving the client with `reply_tag` and returns it (to be dropped on the control
    /// thread). Allocation-free; the other clients keep their order.
    pub fn remove(&mut self, reply_tag: u64) -> Option<Box<Attached>> {
        let i = self
            .clients
            .iter()
            .position(|c| c.reply_tag() == reply_tag)?;
        Some(self.clients.remove(i))
    }

    /// Whether a step was answered since the last call.
    pub fn take_stepped(&mut self) -> bool {
        std::mem::take(&mut self.stepped)
    }

    /// Answers every attached client's new request with `answer`, copying each answer to the
    /// client's reply board and waking the client as it asked. Returns how many were
    /// answered. Allocation-free and lock-free: an idle client costs one atomic load.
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
            wake_client(&self.notifier, request.wake());
            answered += 1;
        }
        if answered > 0 {
            self.stepped = true;
        }
        answered
    }
}
