//! The control plane, on a thread of its own (normal priority): attaching clients (answering
//! every instance's attach service, opening the clients' boards), answering discovery, and
//! letting go of departed clients. The serving thread (`crate::server`) only polls boards,
//! steps and answers: opening a client's two boards and creating its ports takes 0.5–3 ms,
//! which on the serving thread held up every instance's steps.
//!
//! Clients travel between the two threads over two bounded queues, neither of which ever
//! blocks or allocates on the serving side:
//! - [`Handover`]s to the serving thread: a client attached (its boards open, its ports
//!   created on the control thread's `ipc_threadsafe` node), or the reply tag of a client to
//!   let go of. The serving thread drains them on every pass of its loop, before it polls any
//!   board. A client is handed over *before* its attach is answered ok, so its first step
//!   always finds it served; a release is handed over before any attach that takes its place,
//!   so the serving thread never holds more than `max_clients` clients of an instance.
//! - Released clients back to the control thread, which drops them (dropping a client's ports
//!   takes 90–190 µs). The control thread has at most [`RETURNS`] releases outstanding, so the
//!   serving thread always finds room.
//!
//! The control thread does not listen to the request-ready service (it would wake on every
//! step): the serving thread, which does, unparks it when a drained notification names
//! discovery or an instance of which it found no new step (an attach request, most likely).
//! It also wakes every sweep interval and polls every endpoint then, so that a request whose
//! notification was lost, or merged with a step's, is answered too.
//!
//! Each instance's attached clients are known here by reply tag with their request board:
//! `max_clients`, re-attaching under the same tag, and noticing a departed client (its
//! request board has no writer any more: a lock-free check) are all decided here.

use crate::attached::{Attached, RequestBoard};
use crate::endpoint::{Control, ServedEndpoint};
use crate::fixed_text::write_text;
use crate::realtime::Scheduling;
use crate::ServeError;
use iceoryx2::prelude::*;
use ikd_wire::codes::{status, wake};
use ikd_wire::{
    AttachRequest, AttachResponse, DiscoveryRequest, DiscoveryResponse, PROTOCOL_VERSION,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TryRecvError, TrySendError};
use std::thread::Thread;
use std::time::{Duration, Instant};

/// Capacity of the queue of handovers to the serving thread. The serving thread drains it on
/// every pass of its loop, at least once a sweep interval; the control thread waits when it
/// is full.
pub const HANDOVERS: usize = 16;

/// Capacity of the queue of released clients back to the control thread, and the most
/// releases the control thread has outstanding.
pub const RETURNS: usize = 16;

/// Longest sleep between checks of the shutdown flag.
const TICK: Duration = Duration::from_millis(100);

/// How long the control thread waits before trying again to hand over to a full queue.
const FULL_RETRY: Duration = Duration::from_micros(100);

/// What the control thread hands to the serving thread. `endpoint` indexes the instances in
/// the order they are served. A client travels boxed (allocated and freed on the control
/// thread): it is 1.8 kB.
pub enum Handover {
    /// Serve this client from now on.
    Attach {
        endpoint: usize,
        client: Box<Attached>,
    },
    /// Stop serving the client with this reply tag, and hand it back.
    Release { endpoint: usize, reply_tag: u64 },
}

/// The serving thread's end of the two queues.
pub struct ServingLink {
    handovers: Receiver<Handover>,
    returns: SyncSender<Box<Attached>>,
    /// Set once the control thread runs.
    control: Option<Thread>,
}

/// The control thread's end of the two queues.
pub struct ControlLink {
    handovers: SyncSender<Handover>,
    returns: Receiver<Box<Attached>>,
    /// Releases handed over whose client has not come back yet (at most [`RETURNS`]).
    outstanding: usize,
}

/// The two ends of a new pair of queues.
pub fn link() -> (ControlLink, ServingLink) {
    let (handover_tx, handover_rx) = sync_channel(HANDOVERS);
    let (return_tx, return_rx) = sync_channel(RETURNS);
    (
        ControlLink {
            handovers: handover_tx,
            returns: return_rx,
            outstanding: 0,
        },
        ServingLink {
            handovers: handover_rx,
            returns: return_tx,
            control: None,
        },
    )
}

impl ServingLink {
    /// The thread to wake with [`ServingLink::nudge`].
    pub fn set_control(&mut self, thread: Thread) {
        self.control = Some(thread);
    }

    /// The next handover, if any. Allocation-free and lock-free (the queue is an array; the
    /// control thread never blocks on it, so there is no waiter to wake).
    pub fn next(&self) -> Option<Handover> {
        self.handovers.try_recv().ok()
    }

    /// Hands a released client back to the control thread, to be dropped there. There is
    /// always room (the control thread has at most [`RETURNS`] releases outstanding); were
    /// there none, or the control thread gone, the client would be dropped here.
    pub fn give_back(&self, client: Box<Attached>) {
        if let Err(e) = self.returns.try_send(client) {
            debug_assert!(matches!(e, TrySendError::Disconnected(_)));
        }
    }

    /// Wakes the control thread: a request may wait at an attach or the discovery service, or
    /// a released client was handed back. Allocation-free; a system call only if the control
    /// thread sleeps.
    pub fn nudge(&self) {
        if let Some(control) = &self.control {
            control.unpark();
        }
    }
}

impl ControlLink {
    /// Hands `handover` to the serving thread, waiting while the queue is full; gives up (and
    /// returns it) if the serving thread is gone or `done` is set.
    fn hand_over(&self, mut handover: Handover, done: &AtomicBool) -> Result<(), Handover> {
        loop {
            match self.handovers.try_send(handover) {
                Ok(()) => return Ok(()),
                Err(TrySendError::Full(back)) if !done.load(Ordering::Relaxed) => {
                    handover = back;
                    std::thread::sleep(FULL_RETRY);
                }
                Err(TrySendError::Full(back) | TrySendError::Disconnected(back)) => {
                    return Err(back)
                }
            }
        }
    }

    /// Asks the serving thread to let go of a client, unless [`RETURNS`] releases are
    /// outstanding or the queue is full (then it is asked again later). Whether it was asked.
    fn release(&mut self, endpoint: usize, reply_tag: u64) -> bool {
        if self.outstanding >= RETURNS {
            return false;
        }
        let sent = self
            .handovers
            .try_send(Handover::Release {
                endpoint,
                reply_tag,
            })
            .is_ok();
        self.outstanding += usize::from(sent);
        sent
    }

    /// Drops the clients the serving thread handed back.
    fn collect(&mut self) {
        loop {
            match self.returns.try_recv() {
                Ok(client) => {
                    drop(client);
                    self.outstanding = self.outstanding.saturating_sub(1);
                }
                Err(TryRecvError::Empty | TryRecvError::Disconnected) => return,
            }
        }
    }
}

/// An attached client as the control thread knows it.
struct Record {
    reply_tag: u64,
    board: RequestBoard,
}

/// One instance's attach service and its attached clients.
pub struct AttachEndpoint {
    instance: String,
    attach: ServedEndpoint<AttachRequest, AttachResponse>,
    /// At most `max_clients`, in the order they attached.
    records: Vec<Record>,
    max_clients: usize,
}

/// Why an attach request is refused: its status and detail.
type Refused = (u32, String);

impl AttachEndpoint {
    pub fn new(
        instance: &str,
        attach: ServedEndpoint<AttachRequest, AttachResponse>,
        max_clients: usize,
    ) -> Self {
        Self {
            instance: instance.to_string(),
            attach,
            records: Vec::with_capacity(max_clients),
            max_clients,
        }
    }

    /// Answers the waiting attach requests, opening each new client's boards and handing the
    /// client to the serving thread before answering ok. Returns how many were answered.
    fn answer(
        &mut self,
        endpoint: usize,
        node: &Node<Control>,
        link: &mut ControlLink,
        done: &AtomicBool,
    ) -> usize {
        let Self {
            instance,
            attach,
            records,
            max_clients,
        } = self;
        let mut clients = Clients {
            instance,
            endpoint,
            records,
            max_clients: *max_clients,
        };
        attach.answer_pending(|req, resp| {
            *resp = AttachResponse::zeroed();
            resp.version = PROTOCOL_VERSION;
            resp.reply_tag = req.reply_tag;
            resp.status = match clients.attach(node, link, done, req) {
                Ok(()) => status::OK,
                Err((code, detail)) => {
                    tracing::warn!(
                        instance = clients.instance,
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

    /// Lets go of the clients whose request board has no writer any more.
    fn release_abandoned(&mut self, endpoint: usize, link: &mut ControlLink) -> usize {
        Clients {
            instance: &self.instance,
            endpoint,
            records: &mut self.records,
            max_clients: self.max_clients,
        }
        .release_abandoned(link)
    }
}

/// One instance's attached clients, borrowed apart from its attach port.
struct Clients<'a> {
    instance: &'a str,
    endpoint: usize,
    records: &'a mut Vec<Record>,
    max_clients: usize,
}

impl Clients<'_> {
    /// Attaches the client `req` names, unless it is attached already.
    fn attach(
        &mut self,
        node: &Node<Control>,
        link: &mut ControlLink,
        done: &AtomicBool,
        req: &AttachRequest,
    ) -> Result<(), Refused> {
        let instance = self.instance;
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
        if self.records.iter().any(|r| r.reply_tag == req.reply_tag) {
            return Ok(());
        }
        if self.records.len() >= self.max_clients {
            // Make room for the newcomer if some attached client is gone.
            node.try_cleanup_dead_nodes();
            link.collect();
            self.release_abandoned(link);
        }
        if self.records.len() >= self.max_clients {
            return Err((
                status::TOO_MANY_CLIENTS,
                format!(
                    "'{instance}' already serves {} clients (ikd serve --max-clients)",
                    self.max_clients
                ),
            ));
        }
        let opening = Instant::now();
        let (client, board) = Attached::open(node, instance, req.reply_tag)
            .map_err(|e| (status::NO_BOARDS, board_detail(&e)))?;
        let open_us = opening.elapsed().as_micros() as u64;
        let handover = Handover::Attach {
            endpoint: self.endpoint,
            client: Box::new(client),
        };
        if link.hand_over(handover, done).is_err() {
            return Err((status::NO_BOARDS, "the server is shutting down".into()));
        }
        self.records.push(Record {
            reply_tag: req.reply_tag,
            board,
        });
        // Opening the boards delays this attach answer (and the control thread's other
        // requests), never a step: logged, so that a deployment sees what a connecting client
        // costs.
        tracing::info!(
            instance,
            reply_tag = format_args!("{:016x}", req.reply_tag),
            open_us,
            "client attached"
        );
        Ok(())
    }

    /// Lets go of the clients whose request board has no writer any more (disconnected, or
    /// dead and cleaned up). Returns how many.
    fn release_abandoned(&mut self, link: &mut ControlLink) -> usize {
        let before = self.records.len();
        let (instance, endpoint) = (self.instance, self.endpoint);
        self.records.retain(|record| {
            if !record.board.is_abandoned() || !link.release(endpoint, record.reply_tag) {
                return true;
            }
            tracing::info!(
                instance,
                reply_tag = format_args!("{:016x}", record.reply_tag),
                "client detached"
            );
            false
        });
        before - self.records.len()
    }
}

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

/// Everything the control thread owns. Fields are dropped in order: ports, then the queues
/// (with any client still in them), then the nodes.
pub struct ControlPlane {
    /// One per instance, in the order they are served.
    pub attach: Vec<AttachEndpoint>,
    pub discovery: ServedEndpoint<DiscoveryRequest, DiscoveryResponse>,
    pub directory: Box<DiscoveryResponse>,
    pub link: ControlLink,
    /// Opens the boards of attaching clients (no dead-node scan on open: see `Server::start`).
    pub boards_node: Node<Control>,
    /// The node of the attach and discovery services.
    pub _node: Node<Control>,
    pub sweep_interval: Duration,
    pub cleanup_interval: Duration,
    /// What the control thread's scheduling goes back to when the serving thread's is
    /// real-time (the control thread inherits it).
    pub scheduling: Option<Scheduling>,
}

impl ControlPlane {
    /// Serves the control plane until `done` is set: woken by the serving thread's nudges,
    /// and every sweep interval on its own.
    pub fn run(mut self, done: &AtomicBool) {
        if let Some(scheduling) = &self.scheduling {
            scheduling.restore();
        }
        yield_to_the_data_plane();
        let mut next_release = Instant::now() + self.cleanup_interval;
        while !done.load(Ordering::Relaxed) {
            self.link.collect();
            self.answer_all(done);
            let now = Instant::now();
            if now >= next_release {
                // The cleanup thread removed dead clients' ports; let go of them.
                next_release = now + self.cleanup_interval;
                for (i, endpoint) in self.attach.iter_mut().enumerate() {
                    endpoint.release_abandoned(i, &mut self.link);
                }
            }
            let wake = (now + self.sweep_interval).min(next_release);
            std::thread::park_timeout(wake.saturating_duration_since(Instant::now()).min(TICK));
        }
    }

    /// Answers every waiting attach and discovery request; returns how many.
    fn answer_all(&mut self, done: &AtomicBool) -> usize {
        let mut answered = 0;
        for (i, endpoint) in self.attach.iter_mut().enumerate() {
            answered += endpoint.answer(i, &self.boards_node, &mut self.link, done);
        }
        let directory = &self.directory;
        answered
            + self
                .discovery
                .answer_pending(|req, resp| discovery_answer(directory, req, resp))
    }
}

/// The discovery answer: this server's directory, or BAD_VERSION with no entries.
fn discovery_answer(
    directory: &DiscoveryResponse,
    req: &DiscoveryRequest,
    resp: &mut DiscoveryResponse,
) {
    if req.version == PROTOCOL_VERSION {
        *resp = *directory;
    } else {
        *resp = DiscoveryResponse::zeroed();
        resp.version = PROTOCOL_VERSION;
        resp.status = status::BAD_VERSION;
        resp.server_pid = directory.server_pid;
    }
    resp.seq = req.seq;
}

/// Nice value of the control thread: below the serving thread's (0), so that on a machine
/// whose cores are all busy the control plane's work (opening and closing a newcomer's boards
/// and ports, a millisecond or more of CPU per attach) takes CPU only that the data plane
/// leaves. Attaching is then slower under full load, never the steps.
const CONTROL_NICE: i32 = 10;

/// Lowers the calling thread to [`CONTROL_NICE`] (a refusal is logged).
fn yield_to_the_data_plane() {
    if let Err(error) = crate::realtime::set_thread_nice(CONTROL_NICE) {
        tracing::warn!(%error, "the control thread keeps the serving thread's nice value");
    }
}
