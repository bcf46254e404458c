//! The serving loop: every instance's endpoint plus discovery on one node and one thread.
//!
//! Clients announce each request on the one shared request-ready event service with their
//! endpoint's request id (`crate::wakeup`): the loop drains that single listener and polls only
//! the endpoints the drained ids name, so a request costs the same however many instances
//! are served. Idle waiting is hybrid: after the last request the loop keeps draining the
//! listener without blocking for `spin` (a request arriving then is answered without a
//! wake-up's latency), then sleeps on it. A sweep of every endpoint every `sweep_interval`
//! answers a request whose notification never came. Housekeeping (dead-node cleanup, the
//! latency summary, the signal check under load) runs on its own clock, never per request.

use crate::convert::instance_info;
use crate::endpoint::{Owner, ServedEndpoint};
use crate::instance::Instance;
use crate::stats::Stats;
use crate::wakeup::{Ready, RequestReady, Woken};
use crate::ServeError;
use iceoryx2::config::Config;
use iceoryx2::prelude::*;
use ikd_profile::Robot;
use ikd_wire::codes::status;
use ikd_wire::{
    DiscoveryRequest, DiscoveryResponse, Endpoint, StepRequest, StepResponse, PROTOCOL_VERSION,
};
use std::collections::HashSet;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

const _: () = assert!(ikd_solver::MAX_JOINTS == ikd_wire::MAX_JOINTS);
const _: () = assert!(ikd_solver::MAX_TASK_ROWS == ikd_wire::MAX_TASK_ROWS);

/// Longest sleep between checks of the shutdown flag and of termination signals.
const TICK: Duration = Duration::from_millis(100);

/// Client ports of the discovery service (fixed: every server opens it alike).
const DISCOVERY_CLIENTS: usize = 64;

/// The QoS limits the server creates its services with. Clients must stay within them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Client ports per step endpoint (and per discovery endpoint).
    pub max_clients: usize,
    /// Processes (iceoryx2 nodes) that may open one service.
    pub max_nodes: usize,
    /// Requests one client may have in flight per step endpoint.
    pub max_active_requests_per_client: usize,
    /// Server processes that may answer discovery at once.
    pub max_discovery_servers: usize,
    /// Connections of departed clients a server port keeps until their requests are drained
    /// (iceoryx2's `server_expired_connection_buffer`, 128 by default: its slots, ~3.6 kB
    /// each, were most of a server's memory). A departed client cannot take a response, so
    /// overflowing this only drops requests nobody waits for.
    pub expired_connections: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_clients: 16,
            max_nodes: 96,
            max_active_requests_per_client: 2,
            max_discovery_servers: 16,
            expired_connections: 4,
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
    /// How long to keep polling after the last request before sleeping (0: sleep at once).
    pub spin: Duration,
    /// Period of dead-node cleanup.
    pub cleanup_interval: Duration,
    /// Period of the sweep that polls every endpoint, whatever the notifications said.
    pub sweep_interval: Duration,
    /// Period of the per-instance latency summary log line.
    pub summary_interval: Duration,
    pub limits: Limits,
}

impl ServeConfig {
    /// Defaults for everything but the instances: iceoryx2's config lookup, 50 µs spin,
    /// cleanup every second, a summary every 10 s.
    pub fn new(instances: Vec<InstanceSpec>) -> Self {
        Self {
            instances,
            iceoryx: None,
            spin: Duration::from_micros(50),
            cleanup_interval: Duration::from_secs(1),
            sweep_interval: Duration::from_millis(10),
            summary_interval: Duration::from_secs(10),
            limits: Limits::default(),
        }
    }
}

/// Totals of one instance over a whole run.
#[derive(Debug, Clone)]
pub struct InstanceReport {
    pub name: String,
    pub stats: Stats,
}

/// The IPC side of a server.
struct Ports {
    /// One per instance, in the same order.
    steps: Vec<ServedEndpoint<StepRequest, StepResponse>>,
    discovery: ServedEndpoint<DiscoveryRequest, DiscoveryResponse>,
    /// The step endpoints (indices into `steps`) of each request id.
    by_id: Vec<Vec<usize>>,
}

/// A started server: services created, ports open, not yet serving.
pub struct Server {
    node: Node<ipc::Service>,
    ports: Ports,
    request_ready: RequestReady,
    instances: Vec<Instance>,
    directory: Box<DiscoveryResponse>,
    spin: Duration,
    cleanup_interval: Duration,
    sweep_interval: Duration,
    summary_interval: Duration,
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
    pub fn start(config: ServeConfig) -> Result<Self, ServeError> {
        let endpoints = check_names(&config.instances)?;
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
        let mut directory = Box::new(DiscoveryResponse::zeroed());
        directory.version = PROTOCOL_VERSION;
        directory.server_pid = std::process::id();
        directory.n_instances = config.instances.len() as u32;
        let mut steps = Vec::with_capacity(config.instances.len());
        let mut by_id = vec![Vec::new(); ikd_wire::MAX_REQUEST_ID + 1];
        let mut instances = Vec::with_capacity(config.instances.len());
        for ((spec, names), info) in config
            .instances
            .iter()
            .zip(endpoints)
            .zip(&mut directory.instances)
        {
            by_id[names.request_id].push(steps.len());
            steps.push(ServedEndpoint::open(
                &node,
                names,
                Owner::Instance(&spec.name),
                &limits,
                1,
                limits.max_active_requests_per_client,
            )?);
            *info = instance_info(&spec.name, &spec.robot);
            instances.push(Instance::new(spec.name.clone(), Arc::clone(&spec.robot)));
        }
        // Every server opens the shared discovery service with the same limits, whatever its
        // own options (an opener asking for more than the creator allowed would fail).
        let discovery_limits = Limits {
            max_clients: DISCOVERY_CLIENTS,
            ..Limits::default()
        };
        let discovery = ServedEndpoint::open(
            &node,
            Endpoint::discovery(),
            Owner::Discovery,
            &discovery_limits,
            discovery_limits.max_discovery_servers,
            1,
        )?;
        // Opened last: a client's notification then always finds every endpoint it may name.
        let request_ready = RequestReady::open(&node)?;
        // Installs iceoryx2's capture now (if no port did yet): from here on SIGINT/SIGTERM
        // mean a clean shutdown.
        termination_requested();
        for (instance, endpoint) in instances.iter().zip(&steps) {
            tracing::info!(
                instance = instance.name(),
                profile = instance.robot().name(),
                service = %endpoint.names().rpc,
                "serving"
            );
        }
        Ok(Self {
            node,
            ports: Ports {
                steps,
                discovery,
                by_id,
            },
            request_ready,
            instances,
            directory,
            spin: config.spin,
            cleanup_interval: config.cleanup_interval,
            sweep_interval: config.sweep_interval,
            summary_interval: config.summary_interval,
        })
    }

    /// Serves until `shutdown` is set or SIGINT/SIGTERM arrives, then returns each instance's
    /// totals. Nothing a client sends ends this loop.
    pub fn run(mut self, shutdown: &AtomicBool) -> Result<Vec<InstanceReport>, ServeError> {
        let start = Instant::now();
        // Not spinning at first: nothing has been asked yet.
        let mut last_request: Option<Instant> = None;
        let mut spinning = false;
        let mut next_tick = start + TICK;
        let mut next_sweep = start + self.sweep_interval;
        let mut next_cleanup = start + self.cleanup_interval;
        let mut next_summary = start + self.summary_interval;
        while !shutdown.load(Ordering::Relaxed) {
            if spinning {
                self.request_ready.poll();
            } else {
                let timeout = next_tick
                    .min(next_sweep)
                    .saturating_duration_since(Instant::now());
                if let Woken::Interrupted = self.request_ready.wait(timeout)? {
                    if termination_requested() {
                        break;
                    }
                }
            }
            let ready = self.request_ready.ready();
            let mut answered = self
                .ports
                .answer_ready(ready, &mut self.instances, &self.directory);
            let mut now = Instant::now();
            if now >= next_sweep {
                next_sweep = now + self.sweep_interval;
                let swept = self.ports.answer_all(&mut self.instances, &self.directory);
                if swept > 0 {
                    tracing::debug!(swept, "answered requests no notification announced");
                }
                answered += swept;
            }
            if answered > 0 {
                last_request = Some(now);
            }
            if now >= next_tick {
                next_tick = now + TICK;
                if termination_requested() {
                    break;
                }
                if now >= next_cleanup {
                    next_cleanup = now + self.cleanup_interval;
                    self.node.try_cleanup_dead_nodes();
                }
                if now >= next_summary {
                    next_summary = now + self.summary_interval;
                    log_summaries(&mut self.instances);
                }
                now = Instant::now();
            }
            spinning = last_request.is_some_and(|t| now.duration_since(t) < self.spin);
            if spinning {
                std::hint::spin_loop();
            }
        }
        log_summaries(&mut self.instances);
        tracing::info!("shutting down");
        Ok(self
            .instances
            .iter()
            .map(|i| InstanceReport {
                name: i.name().to_string(),
                stats: i.stats().clone(),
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
    /// Answers every waiting request of the endpoints `ready` names (and clears it); returns
    /// how many. Allocation-free: it runs for every batch of requests.
    fn answer_ready(
        &self,
        ready: &mut Ready,
        instances: &mut [Instance],
        directory: &DiscoveryResponse,
    ) -> usize {
        let mut answered = 0;
        ready.take(|id| {
            if id == ikd_wire::DISCOVERY_REQUEST_ID {
                answered += self.answer_discovery(directory);
            }
            for &i in &self.by_id[id] {
                answered += answer_step(&self.steps[i], &mut instances[i]);
            }
        });
        answered
    }

    /// Answers every waiting request of every endpoint; returns how many.
    fn answer_all(&self, instances: &mut [Instance], directory: &DiscoveryResponse) -> usize {
        let mut answered = 0;
        for (endpoint, instance) in self.steps.iter().zip(instances) {
            answered += answer_step(endpoint, instance);
        }
        answered + self.answer_discovery(directory)
    }

    fn answer_discovery(&self, directory: &DiscoveryResponse) -> usize {
        self.discovery
            .answer_pending(|req, resp| answer_discovery(directory, req, resp))
    }
}

fn answer_step(
    endpoint: &ServedEndpoint<StepRequest, StepResponse>,
    instance: &mut Instance,
) -> usize {
    endpoint.answer_pending(|req, resp| {
        instance.handle(req, resp);
        tracing::debug!(
            seq = req.seq,
            status = status::name(resp.status),
            solve_ns = resp.solve_ns,
            "step"
        );
    })
}

/// One line per instance that handled requests since the last summary.
fn log_summaries(instances: &mut [Instance]) {
    for instance in instances {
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

/// The discovery answer: this server's directory, or BAD_VERSION with no entries.
fn answer_discovery(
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

/// Starts a server and serves until `shutdown` is set or SIGINT/SIGTERM arrives.
pub fn serve(
    config: ServeConfig,
    shutdown: &AtomicBool,
) -> Result<Vec<InstanceReport>, ServeError> {
    Server::start(config)?.run(shutdown)
}
