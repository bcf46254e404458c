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
//!
//! The pose thread (`crate::pose`) listens alike to `ikd/pose-request-ready`, which pose
//! clients notify instead, so that pose requests never wake the serving thread.
//!
//! Draining costs system calls (the listener reads its socket), and a notifier only writes to
//! the socket when the previous notification was drained: so a server that drains rarely while
//! it polls makes every client's notification a few atomic operations instead of a system call.

use crate::endpoint::{ipc_error, service_name};
use crate::ServeError;
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::event;
use iceoryx2::service::Service;
use iceoryx2_bb_posix::file_descriptor::FileDescriptorBased;
use ikd_wire::MAX_REQUEST_ID;

/// Limits of the shared request-ready services (steps and pose alike). They do not depend on any server's options:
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
pub struct RequestReady<S: Service = ipc::Service> {
    /// The service's name, for errors.
    name: &'static str,
    _service: event::PortFactory<S>,
    listener: Listener<S>,
    ready: Ready,
}

/// What a wait ended with.
pub enum Woken {
    /// Notifications were drained.
    Events,
    /// The timeout passed with nothing to drain.
    TimedOut,
    /// A signal interrupted the wait.
    Interrupted,
}

impl<S: Service> RequestReady<S> {
    /// Opens (or creates) the request-ready service `name` and a listener.
    pub fn open(node: &Node<S>, name: &'static str) -> Result<Self, ServeError> {
        let service = node
            .service_builder(&service_name(name)?)
            .event()
            .event_id_max_value(MAX_REQUEST_ID)
            .max_notifiers(REQUEST_READY_NOTIFIERS)
            .max_listeners(REQUEST_READY_LISTENERS)
            .max_nodes(REQUEST_READY_NODES)
            .open_or_create()
            .map_err(|e| ipc_error("opening the event service", name, e))?;
        let listener = service
            .listener_builder()
            .create()
            .map_err(|e| ipc_error("creating the listener", name, e))?;
        Ok(Self {
            name,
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

    /// Sleeps until a notification arrives (then drains them all) or `timeout` passes.
    ///
    /// The sleep is a `ppoll` on the listener's socket, not the listener's own timed wait: that
    /// one sets a socket receive timeout, which the kernel counts in scheduler ticks (4 ms at
    /// HZ = 250), far too coarse to wake shortly before an anticipated request. A pending
    /// notification has its datagram in the socket (the notifier writes one whenever the
    /// previous notification was drained), so the socket is readable exactly when there is
    /// something to drain.
    pub fn wait(&mut self, timeout: std::time::Duration) -> Result<Woken, ServeError>
    where
        Listener<S>: FileDescriptorBased,
    {
        // SAFETY: the descriptor belongs to `self.listener`, which outlives this call.
        let fd = unsafe { self.listener.file_descriptor().native_handle() };
        let mut pollfd = libc::pollfd {
            fd,
            events: libc::POLLIN,
            revents: 0,
        };
        let timeout = libc::timespec {
            tv_sec: libc::time_t::try_from(timeout.as_secs()).unwrap_or(libc::time_t::MAX),
            // Below 10⁹: fits every c_long.
            tv_nsec: timeout.subsec_nanos() as libc::c_long,
        };
        // SAFETY: one valid pollfd, a valid timespec, no signal mask change.
        let rc = unsafe { libc::ppoll(&mut pollfd, 1, &timeout, std::ptr::null()) };
        if rc < 0 {
            let error = std::io::Error::last_os_error();
            if error.kind() == std::io::ErrorKind::Interrupted {
                return Ok(Woken::Interrupted);
            }
            return Err(ipc_error("waiting", self.name, error));
        }
        if rc == 0 {
            return Ok(Woken::TimedOut);
        }
        self.poll();
        Ok(Woken::Events)
    }

    pub fn ready(&mut self) -> &mut Ready {
        &mut self.ready
    }
}

/// Makes the calling thread's timed sleeps end on time: Linux lets a timer fire up to the
/// thread's timer slack late (50 µs by default) to batch wake-ups, which would make a server
/// that wakes shortly before an anticipated request wake after it.
pub fn precise_timers() {
    // SAFETY: PR_SET_TIMERSLACK takes one integer and changes only this thread's slack.
    let rc = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1_000 as libc::c_ulong, 0, 0, 0) };
    if rc != 0 {
        tracing::debug!(error = %std::io::Error::last_os_error(), "timer slack unchanged");
    }
}
