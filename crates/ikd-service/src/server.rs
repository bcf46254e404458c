//! The serving loop: every instance's steps on one thread (the data plane), attaching clients
//! and discovery on a second (the control plane, `crate::control`), pose solves on a third
//! and its workers (`crate::pose`), dead-node cleanup on another (`crate::housekeeping`). The serving thread polls boards, steps and answers, and
//! takes the clients the control thread hands over (and hands back those it lets go of) at
//! every pass; it opens and closes no port while serving.
//!
//! Clients announce each request (a step on their request board, or an attach or discovery
//! request) on the one shared request-ready event service with their endpoint's request id
//! (`crate::wakeup`): the loop drains that single listener and polls only the endpoints the
//! drained ids name, so a request costs the same however many instances are served. A drained
//! id that names discovery, or an instance of which no new step was found, wakes the control
//! thread (the request is an attach or discovery request, or an old one). Idle
//! waiting is hybrid: after an endpoint's last request the loop keeps polling it for `spin` (a
//! request arriving then is answered without a wake-up's latency), then sleeps on the listener.
//! Endpoints whose requests come periodically are anticipated instead (`crate::cadence`): the
//! loop sleeps until just before the next one is due and polls for it. While polling it checks
//! the endpoints it expects requests from directly (shared memory, no system call) and drains
//! the listener only every `DRAIN_EVERY`, for the others. A sweep of every endpoint every
//! `sweep_interval` answers a step whose notification never came (the control thread sweeps
//! its endpoints alike). Housekeeping (the latency summary, the signal check under load) runs
//! on its own clock, never per request.

use crate::cadence::{Cadence, Watch};
use crate::control::{self, AttachEndpoint, ControlPlane, Handover, ServingLink};
use crate::endpoint::{self as ep, Control, Owner, ServedEndpoint};
use crate::housekeeping;
use crate::instance::Instance;
use crate::pose::{PoseConfig, PosePlane};
use crate::realtime::{Realtime, Scheduling};
use crate::stats::Stats;
use crate::step_endpoint::StepEndpoint;
use crate::wakeup::{precise_timers, Ready, RequestReady, Woken};
use crate::ServeError;
use iceoryx2::config::Config;
use iceoryx2::prelude::*;
use ikd_profile::Robot;
use ikd_wire::codes::status;
use ikd_wire::{DiscoveryResponse, Endpoint, PROTOCOL_VERSION};
use std::collections::HashSet;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::ThreadId;
use std::time::{Duration, Instant};

/// Longest sleep between checks of the shutdown flag and of termination signals.
const TICK: Duration = Duration::from_millis(100);

/// While polling, how often the listener is drained for requests of endpoints not polled
/// directly. A drain is two system calls (about a µs each on a 2-vCPU Xeon VM, 2026-12-15) during which a request waits,
/// and it re-arms every client's notification as a system call: rare enough to keep both off
/// the path of the requests the loop expects, often enough that any other request waits for
/// less than a tenth of a 1 kHz controller's budget of 100 µs.
const DRAIN_EVERY: Duration = Duration::from_micros(10);

/// The most one late wake-up counts in the loop's estimate of how late its sleeps end: a
/// server preempted for milliseconds must not start waking milliseconds early.
const MAX_OVERSLEEP: Duration = Duration::from_micros(200);

/// Client ports of the discovery service (fixed: every server opens it alike).
const DISCOVERY_CLIENTS: usize = 64;

/// The QoS limits the server creates its services with. Clients must stay within them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Clients attached to one instance at once. Its attach service allows some more client
    /// ports (and its response-ready service as many listeners), see [`Limits::client_ports`].
    pub max_clients: usize,
    /// Processes (iceoryx2 nodes) that may open one service.
    pub max_nodes: usize,
    /// Server processes that may answer discovery at once.
    pub max_discovery_servers: usize,
    /// Connections of departed clients a server port keeps until their requests are drained
    /// (iceoryx2's `server_expired_connection_buffer`, 128 by default: its slots, ~3.6 kB
    /// each, were most of a server's memory). A departed client cannot take a response, so
    /// overflowing this only drops requests nobody waits for.
    pub expired_connections: usize,
    /// Client ports of an instance's pose service (and listeners of its response-ready
    /// service): pose clients plan rather than control, so fewer than the attach service's.
    pub max_pose_clients: usize,
}

impl Limits {
    /// Client ports of an instance's attach service, and listeners of its response-ready
    /// service: `max_clients` and a quarter more (at least 4), so that a client beyond
    /// `max_clients` can still create its ports and be told too_many_clients by the attach,
    /// and a newcomer is not refused its ports while a departed client's are not yet cleaned
    /// up. (Each client port costs the server's port about 3.6 kB.)
    pub fn client_ports(&self) -> usize {
        self.max_clients
            .saturating_add((self.max_clients / 4).max(Self::MIN_SPARE_CLIENT_PORTS))
    }

    /// The fewest client ports an attach service has beyond `max_clients`.
    pub const MIN_SPARE_CLIENT_PORTS: usize = 4;
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            // With the spare ports, 16 client ports per attach service. Each port costs the
            // server about 8 kB per instance: an idle 64-instance server uses 26.8 MB at 20
            // ports (max_clients 16), 24.8 MB at 16 and 23.1 MB at 12 (release, 2-vCPU EPYC
            // VM, 2026-12-18).
            max_clients: 12,
            max_nodes: 96,
            max_discovery_servers: 16,
            expired_connections: 4,
            max_pose_clients: 4,
        }
    }
}

/// One instance to serve: its name and robot (several instances may share one robot).
#[derive(Debug, Clone)]
pub struct InstanceSpec {
    pub name: String,
    pub robot: Arc<Robot>,
}

/// Everything `serve` needs.
#[derive(Debug, Clone)]
pub struct ServeConfig {
    pub instances: Vec<InstanceSpec>,
    /// The iceoryx2 configuration (namespace: root path and prefix) of every service; `None`
    /// uses iceoryx2's own lookup (`config/iceoryx2.toml`, then the user and system folders).
    pub iceoryx: Option<Config>,
    /// How long to keep polling an endpoint after its last request before sleeping (0: sleep
    /// at once). Not for an anticipated endpoint, whose next request is a period away.
    pub spin: Duration,
    /// How early to start polling for an anticipated request of a periodic client, and how
    /// long after it is due to keep polling (0: no anticipation; see `crate::cadence`).
    pub anticipate: Duration,
    /// Period of dead-node cleanup.
    pub cleanup_interval: Duration,
    /// Period of the sweep that polls every endpoint, whatever the notifications said.
    pub sweep_interval: Duration,
    /// Period of the per-instance latency summary log line.
    pub summary_interval: Duration,
    pub limits: Limits,
    /// Real-time scheduling of the serving thread (none by default). With a priority, keep
    /// `spin` and `anticipate` short: a real-time thread that polls nearly all the time is
    /// throttled by the kernel (see `crate::realtime`).
    pub realtime: Realtime,
    /// Serve echoing instances ([`Instance::echoing`]): the benchmarks' baseline.
    pub echo: bool,
    /// The pose workers, their queue and the longest time budget of a solve.
    pub pose: PoseConfig,
}

/// The serving defaults, one source for [`ServeConfig::new`], the flags of `ikd serve` and the
/// bench's record of how the server polled.
impl ServeConfig {
    pub const DEFAULT_SPIN: Duration = Duration::from_micros(50);
    pub const DEFAULT_ANTICIPATE: Duration = Duration::from_micros(50);
    pub const DEFAULT_CLEANUP_INTERVAL: Duration = Duration::from_secs(1);
    pub const DEFAULT_SWEEP_INTERVAL: Duration = Duration::from_millis(10);
    pub const DEFAULT_SUMMARY_INTERVAL: Duration = Duration::from_secs(10);

    /// Defaults for everything but the instances: iceoryx2's config lookup, the `DEFAULT_*`
    /// periods and windows, [`Limits::default`] and no real-time scheduling.
    pub fn new(instances: Vec<InstanceSpec>) -> Self {
        Self {
            instances,
            iceoryx: None,
            spin: Self::DEFAULT_SPIN,
            anticipate: Self::DEFAULT_ANTICIPATE,
            cleanup_interval: Self::DEFAULT_CLEANUP_INTERVAL,
            sweep_interval: Self::DEFAULT_SWEEP_INTERVAL,
            summary_interval: Self::DEFAULT_SUMMARY_INTERVAL,
            limits: Limits::default(),
            realtime: Realtime::default(),
            echo: false,
            pose: PoseConfig::default(),
        }
    }
}

/// Totals of one instance over a whole run.
#[derive(Debug, Clone)]
pub struct InstanceReport {
    pub name: String,
    pub stats: Stats,
}

/// The IPC side of the serving thread.
struct Ports {
    /// One per instance, in the same order.
    steps: Vec<StepEndpoint>,
    /// The step endpoints (indices into `steps`) of each request id.
    by_id: Vec<Vec<usize>>,
    /// Clients from and back to the control thread.
    link: ServingLink,
}

/// One served instance as the loop sees it: its solver state and the timing of its requests.
struct Slot {
    instance: Instance,
    cadence: Cadence,
}

/// The loop's two polling windows (see [`ServeConfig`]).
#[derive(Debug, Clone, Copy)]
struct Windows {
    spin: Duration,
    lead: Duration,
}

/// When the requests being answered were found, and when they arrived as far as the loop can
/// tell (earlier, when a wake-up found them).
#[derive(Debug, Clone, Copy)]
struct Seen {
    found: Instant,
    arrived: Instant,
}

/// What polling the expected endpoints found.
struct Watched {
    answered: usize,
    /// Some endpoint is to be polled now: keep polling rather than sleep.
    polling: bool,
    /// The earliest anticipation window still to open.
    opens: Option<Instant>,
}

/// A started server: services created, ports open, not yet serving.
pub struct Server {
    ports: Ports,
    request_ready: RequestReady,
    /// The node of the serving thread's services and ports: kept while serving.
    _node: Node<ipc::Service>,
    /// The control thread's ports and nodes, moved to it by [`Server::run`].
    control: Option<ControlPlane>,
    /// The pose threads' ports and node, moved to them by [`Server::run`].
    pose: Option<PosePlane>,
    /// One per instance, in the order of `ports.steps`.
    slots: Vec<Slot>,
    windows: Windows,
    /// The namespace, for the cleanup thread's node.
    iceoryx: Config,
    cleanup_interval: Duration,
    sweep_interval: Duration,
    summary_interval: Duration,
    realtime: Realtime,
    /// The thread `realtime` was applied to.
    started_on: ThreadId,
}

fn check_names(instances: &[InstanceSpec]) -> Result<Vec<Endpoint>, ServeError> {
    if instances.is_empty() {
        return Err(ServeError::NoInstances);
    }
    if instances.len() > ikd_wire::MAX_INSTANCES {
        return Err(ServeError::TooManyInstances {
            count: instances.len(),
        });
    }
    let mut seen = HashSet::new();
    instances
        .iter()
        .map(|spec| {
            if !seen.insert(spec.name.as_str()) {
                return Err(ServeError::DuplicateInstance(spec.name.clone()));
            }
            Ok(Endpoint::step(&spec.name)?)
        })
        .collect()
}

/// Whether SIGINT or SIGTERM arrived. iceoryx2 installs a handler that captures them (so they
/// no longer end the process) and reports them here; a check consumes the signal.
fn termination_requested() -> bool {
    iceoryx2_bb_posix::signal::SignalHandler::termination_requested()
}

impl Server {
    /// Creates the node, every instance's services and the discovery endpoint. Fails if any
    /// instance is already served elsewhere, naming it; nothing is served then.
    ///
    /// The real-time settings are applied first, to the calling thread (the serving thread,
    /// unless [`Server::run`] is called on another, which then applies them again), so a value
    /// the OS refuses fails here, before any service exists.
    pub fn start(config: ServeConfig) -> Result<Self, ServeError> {
        let endpoints = check_names(&config.instances)?;
        let scheduling = Scheduling::before(&config.realtime);
        config.realtime.apply()?;
        if config.realtime.is_set() {
            tracing::info!(realtime = ?config.realtime, "real-time settings applied");
        }
        let limits = config.limits;
        let mut iceoryx = config
            .iceoryx
            .clone()
            .unwrap_or_else(|| Config::global_config().clone());
        iceoryx
            .defaults
            .request_response
            .server_expired_connection_buffer = limits.expired_connections;
        let node = NodeBuilder::new()
            .name(&"ikd-serve".try_into().expect("a valid node name"))
            .config(&iceoryx)
            .create::<ipc::Service>()
            .map_err(|e| node_error("creating the node", e))?;
        // The control thread's ports are created here and used there: `ipc_threadsafe`,
        // whose ports may move between threads (wire-identical to `ipc`).
        let control_node = NodeBuilder::new()
            .name(&"ikd-serve-control".try_into().expect("a valid node name"))
            .config(&iceoryx)
            .create::<Control>()
            .map_err(|e| node_error("creating the control node", e))?;
        // Clients' boards are opened on a node of their own that skips iceoryx2's dead-node
        // scan on every open: the boards are fresh (their client just created them), dead
        // nodes are cleaned up by the cleanup thread, and the scan was 40 % of the time an
        // attach took (about 2.8 -> 1.7 ms in release on a 2-vCPU AMD EPYC VM, 2026-12-16).
        let mut boards_config = iceoryx.clone();
        boards_config.global.service.cleanup_dead_nodes_on_open = false;
        let boards_node = NodeBuilder::new()
            .name(&"ikd-serve-boards".try_into().expect("a valid node name"))
            .config(&boards_config)
            .create::<Control>()
            .map_err(|e| node_error("creating the boards node", e))?;
        // Services are created in the order a client uses them backwards: request-ready
        // (every client notifies it), then the instances' endpoints, then discovery, so
        // that a client that can discover an instance finds everything it needs to reach
        // it (a server seen half-started otherwise refuses a client with DoesNotExist).
        let request_ready = RequestReady::open(&node, ikd_wire::REQUEST_READY_NAME)?;
        let mut directory = Box::new(DiscoveryResponse::zeroed());
        directory.version = PROTOCOL_VERSION;
        directory.server_pid = std::process::id();
        directory.n_instances = config.instances.len() as u32;
        let mut steps = Vec::with_capacity(config.instances.len());
        let mut attach = Vec::with_capacity(config.instances.len());
        let mut by_id = vec![Vec::new(); ikd_wire::MAX_REQUEST_ID + 1];
        let mut slots = Vec::with_capacity(config.instances.len());
        // One server per attach service; a notifier per server and thread on its
        // response-ready service (plus a server's worth, so that a restarted server is not
        // refused while a dead one is still registered).
        let instance_ports = ep::Ports {
            clients: limits.client_ports(),
            notifiers: 2 * ep::INSTANCE_NOTIFIERS_PER_SERVER,
        };
        for ((spec, names), info) in config
            .instances
            .iter()
            .zip(endpoints)
            .zip(&mut directory.instances)
        {
            by_id[names.request_id].push(steps.len());
            let served = ServedEndpoint::open(
                &control_node,
                &names,
                Owner::Instance(&spec.name),
                &limits,
                1,
                instance_ports,
                1,
            )?;
            attach.push(AttachEndpoint::new(&spec.name, served, limits.max_clients));
            steps.push(StepEndpoint::open(
                &node,
                &spec.name,
                names,
                &limits,
                instance_ports,
            )?);
            let instance = Instance::new(spec.name.clone(), Arc::clone(&spec.robot));
            let instance = if config.echo {
                instance.echoing()
            } else {
                instance
            };
            *info = instance.info();
            slots.push(Slot {
                instance,
                cadence: Cadence::default(),
            });
        }
        let pose = PosePlane::open(
            &iceoryx,
            &config.instances,
            &limits,
            config.pose,
            config.sweep_interval,
            scheduling,
        )?;
        // Every server opens the shared discovery service with the same limits, whatever its
        // own options (an opener asking for more than the creator allowed would fail).
        let discovery_limits = Limits {
            max_clients: DISCOVERY_CLIENTS,
            ..Limits::default()
        };
        let discovery = ServedEndpoint::open(
            &control_node,
            &Endpoint::discovery(),
            Owner::Discovery,
            &discovery_limits,
            discovery_limits.max_discovery_servers,
            ep::Ports {
                clients: DISCOVERY_CLIENTS,
                notifiers: discovery_limits.max_discovery_servers + 1,
            },
            1,
        )?;
        // Installs iceoryx2's capture now (if no port did yet): from here on SIGINT/SIGTERM
        // mean a clean shutdown.
        termination_requested();
        for (slot, endpoint) in slots.iter().zip(&steps) {
            tracing::info!(
                instance = slot.instance.name(),
                profile = slot.instance.robot().name(),
                service = %endpoint.names().rpc,
                "serving"
            );
        }
        let (control_link, serving_link) = control::link();
        Ok(Self {
            ports: Ports {
                steps,
                by_id,
                link: serving_link,
            },
            request_ready,
            _node: node,
            control: Some(ControlPlane {
                attach,
                discovery,
                directory,
                link: control_link,
                boards_node,
                _node: control_node,
                sweep_interval: config.sweep_interval,
                cleanup_interval: config.cleanup_interval,
                scheduling,
            }),
            pose: Some(pose),
            slots,
            windows: Windows {
                spin: config.spin,
                lead: config.anticipate,
            },
            iceoryx,
            cleanup_interval: config.cleanup_interval,
            sweep_interval: config.sweep_interval,
            summary_interval: config.summary_interval,
            realtime: config.realtime,
            started_on: std::thread::current().id(),
        })
    }

    /// Serves until `shutdown` is set or SIGINT/SIGTERM arrives, then returns each instance's
    /// totals. Nothing a client sends ends this loop. The control plane (`crate::control`), the
    /// pose threads (`crate::pose`) and dead-node cleanup (`crate::housekeeping`) run
    /// meanwhile on threads of their own.
    pub fn run(mut self, shutdown: &AtomicBool) -> Result<Vec<InstanceReport>, ServeError> {
        if std::thread::current().id() != self.started_on {
            self.realtime.apply()?;
        }
        let (Some(control), Some(pose)) = (self.control.take(), self.pose.take()) else {
            return Err(node_error(
                "starting the control thread",
                "the server ran before",
            ));
        };
        let (cleanup_done, control_done) = (AtomicBool::new(false), AtomicBool::new(false));
        let pose_done = AtomicBool::new(false);
        let (iceoryx, interval, done) =
            (self.iceoryx.clone(), self.cleanup_interval, &cleanup_done);
        std::thread::scope(|scope| {
            let (control_done, pose_done) = (&control_done, &pose_done);
            let pose = std::thread::Builder::new()
                .name("ikd-pose".into())
                // Small: with --lock-memory (mlockall) a thread's whole stack is resident.
                .stack_size(1024 * 1024)
                .spawn_scoped(scope, move || pose.run(pose_done))
                .map_err(|e| node_error("starting the pose thread", e))?;
            let control = std::thread::Builder::new()
                .name("ikd-control".into())
                .stack_size(1024 * 1024)
                .spawn_scoped(scope, move || control.run(control_done))
                .map_err(|e| {
                    // The scope waits for the pose thread, which stops at its next tick.
                    pose_done.store(true, Ordering::Relaxed);
                    node_error("starting the control thread", e)
                })?;
            self.ports.link.set_control(control.thread().clone());
            let cleanup = std::thread::Builder::new()
                .name("ikd-cleanup".into())
                .stack_size(512 * 1024)
                .spawn_scoped(scope, move || {
                    housekeeping::clean_dead_nodes(&iceoryx, interval, done)
                });
            if let Err(e) = &cleanup {
                tracing::warn!(error = %e, "no cleanup thread: dead clients are not cleaned up");
            }
            let served = self.serve(shutdown);
            control_done.store(true, Ordering::Relaxed);
            pose_done.store(true, Ordering::Relaxed);
            cleanup_done.store(true, Ordering::Relaxed);
            control.thread().unpark();
            if control.join().is_err() {
                tracing::warn!("the control thread panicked");
            }
            if pose.join().is_err() {
                tracing::warn!("the pose thread panicked");
            }
            if let Ok(thread) = cleanup {
                match thread.join() {
                    Ok(Ok(())) => {}
                    Ok(Err(e)) => tracing::warn!(error = %e, "dead-node cleanup failed"),
                    Err(_) => tracing::warn!("the cleanup thread panicked"),
                }
            }
            served
        })
    }

    /// The serving loop of [`Server::run`].
    fn serve(&mut self, shutdown: &AtomicBool) -> Result<Vec<InstanceReport>, ServeError> {
        precise_timers();
        let start = Instant::now();
        let mut next_drain = start;
        let mut next_tick = start + TICK;
        let mut next_sweep = start + self.sweep_interval;
        let mut next_summary = start + self.summary_interval;
        // How late timed sleeps end here (smoothed): a sleep until an anticipation window
        // opens ends this much earlier, so the loop is polling when the window opens.
        let mut oversleep = Duration::ZERO;
        while !shutdown.load(Ordering::Relaxed) {
            let now = Instant::now();
            let watched = self
                .ports
                .answer_watched(&mut self.slots, now, self.windows);
            let mut wake = next_tick.min(next_sweep);
            if let Some(opens) = watched.opens {
                wake = wake.min(opens.checked_sub(oversleep).unwrap_or(opens));
            }
            // Polling, or too close to an anticipation window to sleep before it.
            let polling = watched.polling || wake <= now;
            // When the requests drained below arrived, as far as the loop can tell: now if it
            // was polling; after a sleep, about one wake-up earlier (but not before the sleep
            // began), so that anticipation windows are placed on the arrivals, not on the
            // late moments a wake-up found them at.
            let mut arrived = None;
            if polling {
                if now >= next_drain {
                    next_drain = now + DRAIN_EVERY;
                    self.request_ready.poll();
                }
            } else {
                arrived = Some(now);
                match self.request_ready.wait(wake - now)? {
                    Woken::Interrupted if termination_requested() => break,
                    Woken::TimedOut => {
                        let late = Instant::now().saturating_duration_since(wake);
                        oversleep = (oversleep * 7 + late.min(MAX_OVERSLEEP)) / 8;
                    }
                    Woken::Interrupted | Woken::Events => {}
                }
            }
            // Clients the control thread attached or lets go of, before any board is polled:
            // an attach is answered ok only once its client is in the queue.
            self.ports.take_handovers();
            let ready = self.request_ready.ready();
            let now = Instant::now();
            let seen = Seen {
                found: now,
                arrived: arrived.map_or(now, |slept| {
                    now.checked_sub(oversleep).unwrap_or(now).max(slept)
                }),
            };
            self.ports
                .answer_ready(ready, &mut self.slots, seen, self.windows);
            if now >= next_sweep {
                next_sweep = now + self.sweep_interval;
                let seen = Seen {
                    found: now,
                    arrived: now,
                };
                let swept = self.ports.answer_all(&mut self.slots, seen, self.windows);
                if swept > 0 {
                    tracing::debug!(swept, "answered requests no notification announced");
                }
            }
            if now >= next_tick {
                next_tick = now + TICK;
                if termination_requested() {
                    break;
                }
                if now >= next_summary {
                    next_summary = now + self.summary_interval;
                    log_summaries(&mut self.slots);
                }
            }
            if polling {
                std::hint::spin_loop();
            }
        }
        log_summaries(&mut self.slots);
        tracing::info!("shutting down");
        Ok(self
            .slots
            .iter()
            .map(|s| InstanceReport {
                name: s.instance.name().to_string(),
                stats: s.instance.stats().clone(),
            })
            .collect())
    }
}

/// A failure of the server's own node or loop (not of one service).
fn node_error(what: &'static str, e: impl std::fmt::Display) -> ServeError {
    ServeError::Ipc {
        what,
        service: "ikd-serve".into(),
        error: e.to_string(),
    }
}

impl Ports {
    /// Answers the requests of the endpoints expected now: each one inside its anticipation
    /// window, and each one not anticipated that was asked within the poll window. Polled
    /// directly (shared memory, no system call), every pass of the loop while any is expected.
    fn answer_watched(&mut self, slots: &mut [Slot], now: Instant, windows: Windows) -> Watched {
        let mut watched = Watched {
            answered: 0,
            polling: false,
            opens: None,
        };
        for (i, slot) in slots.iter_mut().enumerate() {
            match slot.cadence.watch(now, windows.lead, windows.spin) {
                Watch::Poll => {
                    watched.polling = true;
                    let seen = Seen {
                        found: now,
                        arrived: now,
                    };
                    watched.answered += answer_steps(&mut self.steps[i], slot, seen, windows);
                }
                Watch::Opens(t) => watched.opens = Some(watched.opens.map_or(t, |o| o.min(t))),
                Watch::Idle => {}
            }
        }
        watched
    }

    /// Answers every waiting step of the endpoints `ready` names (and clears it); returns
    /// how many. Wakes the control thread if an id names discovery, or endpoints none of
    /// which had a new step since their id was last drained: what was announced is an attach
    /// or discovery request (or an old step). Allocation-free: it runs for every batch of
    /// requests.
    fn answer_ready(
        &mut self,
        ready: &mut Ready,
        slots: &mut [Slot],
        seen: Seen,
        windows: Windows,
    ) -> usize {
        let mut answered = 0;
        let mut nudge = false;
        ready.take(|id| {
            if id == ikd_wire::DISCOVERY_REQUEST_ID {
                nudge = true;
            }
            let mut stepped = false;
            for &i in &self.by_id[id] {
                answered += answer_steps(&mut self.steps[i], &mut slots[i], seen, windows);
                stepped |= self.steps[i].take_stepped();
            }
            nudge |= !stepped && !self.by_id[id].is_empty();
        });
        if nudge {
            self.link.nudge();
        }
        answered
    }

    /// Answers every waiting step of every endpoint; returns how many.
    fn answer_all(&mut self, slots: &mut [Slot], seen: Seen, windows: Windows) -> usize {
        let mut answered = 0;
        for (endpoint, slot) in self.steps.iter_mut().zip(slots) {
            answered += answer_steps(endpoint, slot, seen, windows);
        }
        answered
    }

    /// Takes the clients the control thread handed over, and hands back those it lets go
    /// of. Allocation-free; an empty queue costs two atomic loads.
    fn take_handovers(&mut self) {
        let mut handed_back = false;
        while let Some(handover) = self.link.next() {
            match handover {
                Handover::Attach { endpoint, client } => self.steps[endpoint].add(client),
                Handover::Release {
                    endpoint,
                    reply_tag,
                } => {
                    let client = self.steps[endpoint].remove(reply_tag);
                    debug_assert!(client.is_some(), "released a client never handed over");
                    if let Some(client) = client {
                        self.link.give_back(client);
                        handed_back = true;
                    }
                }
            }
        }
        if handed_back {
            self.link.nudge();
        }
    }
}

/// Answers the new steps of one instance's attached clients and records their timing (their
/// estimated arrival).
fn answer_steps(
    endpoint: &mut StepEndpoint,
    slot: &mut Slot,
    seen: Seen,
    windows: Windows,
) -> usize {
    let answered = endpoint.answer_steps(|req, resp| {
        slot.instance.handle(req, resp);
        tracing::debug!(
            seq = req.seq,
            status = status::name(resp.status),
            solve_ns = resp.solve_ns,
            "step"
        );
    });
    if answered > 0 {
        slot.cadence.arrived(seen.arrived, seen.found, windows.lead);
    }
    answered
}

/// One line per instance that handled requests since the last summary.
fn log_summaries(slots: &mut [Slot]) {
    for instance in slots.iter_mut().map(|s| &mut s.instance) {
        let window = instance.take_window();
        if window.requests() == 0 {
            continue;
        }
        let h = window.solve_ns();
        tracing::info!(
            instance = instance.name(),
            requests = window.requests(),
            ok = window.ok(),
            refused = window.requests() - window.ok(),
            p50_us = h.quantile(0.5) as f64 / 1e3,
            p99_us = h.quantile(0.99) as f64 / 1e3,
            max_us = h.max() as f64 / 1e3,
            "solve latency"
        );
    }
}

/// Starts a server and serves until `shutdown` is set or SIGINT/SIGTERM arrives.
pub fn serve(
    config: ServeConfig,
    shutdown: &AtomicBool,
) -> Result<Vec<InstanceReport>, ServeError> {
    Server::start(config)?.run(shutdown)
}
