//! The serving loop: every instance's endpoint plus discovery on one node and one thread.
//!
//! Idle waiting is hybrid: after the last request the loop keeps polling for `spin` (a
//! request arriving then is answered without a wake-up's latency), then sleeps on a WaitSet
//! of the request-ready listeners. Housekeeping (dead-node cleanup, the latency summary, the
//! signal check under load) runs on its own clock, never per request.

use crate::convert::instance_info;
use crate::endpoint::{Owner, ServedEndpoint};
use crate::instance::Instance;
use crate::stats::Stats;
use crate::ServeError;
use iceoryx2::config::Config;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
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
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_clients: 64,
            max_nodes: 96,
            max_active_requests_per_client: 4,
            max_discovery_servers: 16,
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

/// The IPC side of a server, borrowed by the WaitSet while the instances change.
struct Ports {
    /// One per instance, in the same order.
    steps: Vec<ServedEndpoint<StepRequest, StepResponse>>,
    discovery: ServedEndpoint<DiscoveryRequest, DiscoveryResponse>,
}

/// A started server: services created, ports open, not yet serving.
pub struct Server {
    node: Node<ipc::Service>,
    ports: Ports,
    instances: Vec<Instance>,
    directory: Box<DiscoveryResponse>,
    spin: Duration,
    cleanup_interval: Duration,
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
        let mut builder =
            NodeBuilder::new().name(&"ikd-serve".try_into().expect("a valid node name"));
        if let Some(iceoryx) = &config.iceoryx {
            builder = builder.config(iceoryx);
        }
        let node = builder
            .create::<ipc::Service>()
            .map_err(|e| node_error("creating the node", e))?;
        let limits = config.limits;
        let mut directory = Box::new(DiscoveryResponse::zeroed());
        directory.version = PROTOCOL_VERSION;
        directory.server_pid = std::process::id();
        directory.n_instances = config.instances.len() as u32;
        let mut steps = Vec::with_capacity(config.instances.len());
        let mut instances = Vec::with_capacity(config.instances.len());
        for ((spec, names), info) in config
            .instances
            .iter()
            .zip(endpoints)
            .zip(&mut directory.instances)
        {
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
        let discovery = ServedEndpoint::open(
            &node,
            Endpoint::discovery(),
            Owner::Discovery,
            &limits,
            limits.max_discovery_servers,
            1,
        )?;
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
            ports: Ports { steps, discovery },
            instances,
            directory,
            spin: config.spin,
            cleanup_interval: config.cleanup_interval,
            summary_interval: config.summary_interval,
        })
    }

    /// Serves until `shutdown` is set or SIGINT/SIGTERM arrives, then returns each instance's
    /// totals. Nothing a client sends ends this loop.
    pub fn run(mut self, shutdown: &AtomicBool) -> Result<Vec<InstanceReport>, ServeError> {
        let waitset = WaitSetBuilder::new()
            .create::<ipc::Service>()
            .map_err(|e| node_error("creating the WaitSet", e))?;
        let ports = &self.ports;
        let mut guards = Vec::with_capacity(ports.steps.len() + 1);
        for endpoint in &ports.steps {
            guards.push(waitset.attach_notification(endpoint.listener()));
        }
        guards.push(waitset.attach_notification(ports.discovery.listener()));
        let guards = guards
            .into_iter()
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| node_error("attaching a listener", e))?;

        let start = Instant::now();
        let mut last_request = start;
        let mut next_tick = start + TICK;
        let mut next_cleanup = start + self.cleanup_interval;
        let mut next_summary = start + self.summary_interval;
        while !shutdown.load(Ordering::Relaxed) {
            let mut now = Instant::now();
            if ports.answer_all(&mut self.instances, &self.directory) > 0 {
                last_request = now;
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
            if now.duration_since(last_request) < self.spin {
                std::hint::spin_loop();
                continue;
            }
            // Drain, then poll once more: a request sent before the drain is seen by the
            // poll, one sent after it has left a notification that ends the wait at once.
            ports.drain_wakeups();
            if ports.answer_all(&mut self.instances, &self.directory) > 0 {
                last_request = Instant::now();
                continue;
            }
            let timeout = next_tick.saturating_duration_since(Instant::now());
            match waitset
                .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, timeout)
            {
                Ok(WaitSetRunResult::TerminationRequest) => break,
                Ok(WaitSetRunResult::Interrupt) if termination_requested() => break,
                Ok(_) => {}
                Err(e) => return Err(node_error("waiting", e)),
            }
        }
        drop(guards);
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
    fn drain_wakeups(&self) {
        for endpoint in &self.steps {
            endpoint.drain_wakeups();
        }
        self.discovery.drain_wakeups();
    }

    /// Answers every waiting request of every endpoint; returns how many.
    fn answer_all(&self, instances: &mut [Instance], directory: &DiscoveryResponse) -> usize {
        let mut answered = 0;
        for (endpoint, instance) in self.steps.iter().zip(instances) {
            answered += endpoint.answer_pending(|req, resp| {
                instance.handle(req, resp);
                tracing::debug!(
                    seq = req.seq,
                    status = status::name(resp.status),
                    solve_ns = resp.solve_ns,
                    "step"
                );
            });
        }
        answered
            + self
                .discovery
                .answer_pending(|req, resp| answer_discovery(directory, req, resp))
    }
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
