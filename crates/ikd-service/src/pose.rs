//! Pose solves, beside the data plane: every instance's pose service
//! (`ikd/<instance>/pose`, request-response) served by threads of their own, so that a solve
//! of milliseconds never delays a step.
//!
//! - **The intake thread** (`ikd-pose`, nice 10 like the control plane) sleeps on the one
//!   listener of `ikd/pose-request-ready` (pose clients notify it, not the serving thread's
//!   request-ready service), and when woken, or every sweep interval, takes the requests
//!   waiting at every pose service. It checks each one (microseconds) and answers a bad one
//!   at once; a good one goes into the bounded queue, or, when that is full, is answered
//!   `busy` at once. Nothing waits unbounded: the queue holds at most `queue` requests, and
//!   each pose service's server port at most one request per client port.
//! - **The workers** (`ikd-pose-<k>`, `workers` of them, nice 19) take requests off the queue,
//!   solve them within their time budget (the request's `timeout_ms`, capped at
//!   `max_timeout`), answer and wake the client. At nice 19 a worker gets about 1.5 % of a
//!   CPU against a busy thread of nice 0 and is preempted as soon as the serving thread (or a
//!   client) wakes: solves take the CPU the data plane leaves, and take longer, never the
//!   steps.
//!
//! Why a pool with one queue rather than a thread per instance: solves are rare and long, and
//! the machine has few cores; the pool bounds the CPU pose solves take (`workers` cores at
//! most, 1 by default on 2 cores, leaving the other to the data plane and the clients) however
//! many instances are served, and any worker serves any instance, so one busy instance does
//! not leave the others' pose requests waiting while workers idle.
//!
//! Each worker keeps a `PoseWorkspace` per instance, made when it starts: a solve then
//! allocates nothing (and starts its SVD from Q = I, not from the solves before, so the same
//! request gives the same answer bit for bit, an in-process solve's, whatever was solved
//! before). iceoryx2's request-response allocates
//! twice per exchange (upstream issue #101: the intake's receive, the worker's loan), on these
//! threads only; the serving thread allocates nothing for pose requests and never sees them
//! (`tests/server_hot_path_alloc.rs` counts both).

use crate::check::{check_pose, Refusal};
use crate::endpoint::{respond, Active, Control, Owner, Ports, ServedEndpoint};
use crate::fixed_text::FixedText;
use crate::realtime::Scheduling;
use crate::wakeup::{RequestReady, Woken};
use crate::{InstanceSpec, Limits, ServeError};
use iceoryx2::config::Config;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use ikd_codec::{fill_pose_response, pose_options, pose_target};
use ikd_profile::Robot;
use ikd_solver::{PoseWorkspace, SolveError, Solver};
use ikd_wire::codes::status;
use ikd_wire::{Endpoint, PoseRequest, PoseResponse, POSE_REQUEST_READY_NAME, PROTOCOL_VERSION};
use std::fmt::{Display, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Longest sleep between checks of the shutdown flag.
const TICK: Duration = Duration::from_millis(100);

/// Nice value of the intake thread: the control plane's. It only checks and queues requests,
/// and answers `busy`, which it must be able to do while the workers take a CPU.
const INTAKE_NICE: i32 = 10;

/// Nice value of the workers: the lowest priority, so that a solve never holds up a step.
const WORKER_NICE: i32 = 19;

/// How pose solves are served (`ikd serve --pose-workers`, `--pose-queue`, `--pose-max-ms`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PoseConfig {
    /// Worker threads (at least 1).
    pub workers: usize,
    /// Requests waiting for a worker at most (at least 1); beyond, requests are answered busy.
    pub queue: usize,
    /// The longest time budget of one solve; a request asking for more gets this.
    pub max_timeout: Duration,
}

impl PoseConfig {
    /// One worker: on a 2-core machine the other core is left to the data plane and clients.
    pub const DEFAULT_WORKERS: usize = 1;
    /// Eight requests waiting: at the default budget (5 ms) 40 ms of work for one worker.
    pub const DEFAULT_QUEUE: usize = 8;
    /// 100 ms, twenty times TRAC-IK's default budget of 5 ms.
    pub const DEFAULT_MAX_TIMEOUT: Duration = Duration::from_millis(100);

    /// Checks the values (a refusal names the setting).
    pub fn validate(&self) -> Result<(), ServeError> {
        let invalid = |what| Err(ServeError::InvalidConfig(what));
        if self.workers == 0 {
            return invalid("pose workers must be at least 1");
        }
        if self.queue == 0 {
            return invalid("the pose queue must hold at least 1 request");
        }
        if self.max_timeout.is_zero() {
            return invalid("the longest pose time budget must be > 0");
        }
        Ok(())
    }
}

impl Default for PoseConfig {
    fn default() -> Self {
        Self {
            workers: Self::DEFAULT_WORKERS,
            queue: Self::DEFAULT_QUEUE,
            max_timeout: Self::DEFAULT_MAX_TIMEOUT,
        }
    }
}

/// One instance's pose service.
struct PoseEndpoint {
    robot: Arc<Robot>,
    served: ServedEndpoint<PoseRequest, PoseResponse>,
}

/// A checked request waiting for a worker.
struct Job {
    /// Index into the instances.
    instance: usize,
    active: Active<PoseRequest, PoseResponse>,
}

/// Everything the pose threads own, created by [`PosePlane::open`] (so that a service that
/// cannot be created fails the server's start) and moved to the intake thread by
/// [`PosePlane::run`]. Fields are dropped in order: ports, then the node.
pub struct PosePlane {
    endpoints: Vec<PoseEndpoint>,
    /// Per worker, a notifier of every instance's pose response-ready service.
    worker_notifiers: Vec<Vec<Notifier<Control>>>,
    request_ready: RequestReady<Control>,
    config: PoseConfig,
    sweep_interval: Duration,
    /// What the pose threads' scheduling goes back to when the serving thread's is real-time.
    scheduling: Option<Scheduling>,
    _node: Node<Control>,
}

impl PosePlane {
    /// Creates the node, the pose request-ready listener and every instance's pose service.
    pub fn open(
        iceoryx: &Config,
        instances: &[InstanceSpec],
        limits: &Limits,
        config: PoseConfig,
        sweep_interval: Duration,
        scheduling: Option<Scheduling>,
    ) -> Result<Self, ServeError> {
        config.validate()?;
        let node = NodeBuilder::new()
            .name(&"ikd-serve-pose".try_into().expect("a valid node name"))
            .config(iceoryx)
            .create::<Control>()
            .map_err(|e| crate::endpoint::ipc_error("creating the pose node", "ikd-serve", e))?;
        let request_ready = RequestReady::open(&node, POSE_REQUEST_READY_NAME)?;
        // A notifier per pose thread, twice: a restarted server is not refused while a dead
        // one is still registered.
        let ports = Ports {
            clients: limits.max_pose_clients,
            notifiers: 2 * (config.workers + 1),
        };
        let mut endpoints = Vec::with_capacity(instances.len());
        for spec in instances {
            let names = Endpoint::pose(&spec.name)?;
            let served = ServedEndpoint::open(
                &node,
                &names,
                Owner::Instance(&spec.name),
                limits,
                1,
                ports,
                1,
            )?;
            endpoints.push(PoseEndpoint {
                robot: Arc::clone(&spec.robot),
                served,
            });
        }
        let worker_notifiers = (0..config.workers)
            .map(|_| {
                endpoints
                    .iter()
                    .map(|e| e.served.extra_notifier())
                    .collect()
            })
            .collect::<Result<_, _>>()?;
        Ok(Self {
            endpoints,
            worker_notifiers,
            request_ready,
            config,
            sweep_interval,
            scheduling,
            _node: node,
        })
    }

    /// Serves pose requests until `done` is set: the intake on the calling thread, the
    /// workers on threads of their own, which finish their solve in hand and leave the
    /// requests still queued unanswered (their clients are told no response will come).
    pub fn run(self, done: &AtomicBool) {
        if let Some(scheduling) = &self.scheduling {
            scheduling.restore();
        }
        set_nice(INTAKE_NICE, "the pose intake thread");
        let Self {
            endpoints,
            worker_notifiers,
            mut request_ready,
            config,
            sweep_interval,
            ..
        } = self;
        let (jobs, queue) = sync_channel(config.queue);
        let queue = Mutex::new(queue);
        let (endpoints, queue) = (&endpoints, &queue);
        std::thread::scope(|scope| {
            for (k, notifiers) in worker_notifiers.into_iter().enumerate() {
                let spawned = std::thread::Builder::new()
                    .name(format!("ikd-pose-{k}"))
                    // Small: with --lock-memory (mlockall) a thread's whole stack is resident.
                    .stack_size(1024 * 1024)
                    .spawn_scoped(scope, move || {
                        work(endpoints, queue, &notifiers, config.max_timeout, done)
                    });
                if let Err(e) = spawned {
                    tracing::warn!(error = %e, worker = k, "a pose worker did not start");
                }
            }
            let intake = Intake {
                endpoints,
                jobs,
                config,
            };
            while !done.load(Ordering::Relaxed) {
                match request_ready.wait(sweep_interval.min(TICK)) {
                    Ok(Woken::Events | Woken::TimedOut | Woken::Interrupted) => {}
                    Err(e) => {
                        tracing::warn!(error = %e, "waiting for pose requests failed");
                        std::thread::sleep(sweep_interval.min(TICK));
                    }
                }
                // A request costs milliseconds to solve; polling every pose service on each
                // wake-up (one shared-memory check each) costs microseconds, so the ids that
                // name them are not needed here.
                request_ready.ready().take(|_| {});
                intake.admit_all();
            }
        });
    }
}

/// The intake's view: the services, the sending end of the queue.
struct Intake<'a> {
    endpoints: &'a [PoseEndpoint],
    jobs: SyncSender<Job>,
    config: PoseConfig,
}

impl Intake<'_> {
    /// Takes every waiting request: refuses the bad ones, queues the others or, when the
    /// queue is full, answers them busy.
    fn admit_all(&self) {
        for (instance, endpoint) in self.endpoints.iter().enumerate() {
            let notifier = endpoint.served.notifier();
            endpoint.served.take_pending(|active| {
                let started = Instant::now();
                let robot = &endpoint.robot;
                let checked = with_request(robot, active.payload(), self.config.max_timeout, |s, r| {
                    s.check_pose(r, robot.defaults())
                });
                if let Err(refusal) = checked {
                    respond(notifier, active, |req, resp| {
                        refuse(req, resp, refusal.status(), &refusal, started);
                    });
                    return;
                }
                let (active, code) = match self.jobs.try_send(Job { instance, active }) {
                    Ok(()) => return,
                    Err(TrySendError::Full(job)) => (job.active, status::BUSY),
                    Err(TrySendError::Disconnected(job)) => (job.active, status::INTERNAL),
                };
                let PoseConfig { queue, workers, .. } = self.config;
                respond(notifier, active, |req, resp| match code {
                    status::BUSY => refuse(
                        req,
                        resp,
                        code,
                        format_args!(
                            "{queue} pose requests are waiting for {workers} worker(s); ask again later"
                        ),
                        started,
                    ),
                    _ => refuse(req, resp, code, "the server is shutting down", started),
                });
            });
        }
    }
}

/// A worker: solves queued requests until `done` is set or the queue is gone.
fn work(
    endpoints: &[PoseEndpoint],
    queue: &Mutex<Receiver<Job>>,
    notifiers: &[Notifier<Control>],
    max_timeout: Duration,
    done: &AtomicBool,
) {
    set_nice(WORKER_NICE, "a pose worker");
    let mut workspaces: Vec<PoseWorkspace> = endpoints
        .iter()
        .map(|e| e.robot.solver().pose_workspace())
        .collect();
    while !done.load(Ordering::Relaxed) {
        // One worker waits on the queue, the others on the lock; a poisoned lock (a worker
        // panicked while waiting) still guards a sound receiver.
        let job = queue
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .recv_timeout(TICK);
        let job = match job {
            Ok(job) => job,
            Err(RecvTimeoutError::Timeout) => continue,
            Err(RecvTimeoutError::Disconnected) => return,
        };
        if done.load(Ordering::Relaxed) {
            return;
        }
        let robot = &endpoints[job.instance].robot;
        let workspace = &mut workspaces[job.instance];
        respond(&notifiers[job.instance], job.active, |req, resp| {
            answer_pose(robot, workspace, req, resp, max_timeout);
            tracing::debug!(
                seq = req.seq,
                status = status::name(resp.status),
                stop = ikd_wire::codes::stop::name(resp.stop),
                solve_ns = resp.solve_ns,
                "pose"
            );
        });
    }
}

/// Computes the response to a pose request in `workspace` (the robot's): no IPC, no
/// allocation, no panic on any request content. An OK response is exactly
/// [`Solver::solve_pose`] with the profile's settings and the request's options (its budget
/// capped at `max_timeout`), so it equals an in-process solve bit for bit (unless the budget
/// cut either short).
pub fn answer_pose(
    robot: &Robot,
    workspace: &mut PoseWorkspace,
    req: &PoseRequest,
    resp: &mut PoseResponse,
    max_timeout: Duration,
) {
    let started = Instant::now();
    let solved = with_request(robot, req, max_timeout, |solver, request| {
        solver
            .solve_pose(workspace, request, robot.defaults())
            .copied()
    });
    match solved {
        Ok(report) => {
            *resp = PoseResponse::zeroed();
            resp.version = PROTOCOL_VERSION;
            resp.seq = req.seq;
            fill_pose_response(&report, resp);
            resp.solve_ns = elapsed_ns(started);
        }
        Err(refusal) => refuse(req, resp, refusal.status(), &refusal, started),
    }
}

/// Runs `f` on the solver's form of `req`, after the wire checks.
fn with_request<T>(
    robot: &Robot,
    req: &PoseRequest,
    max_timeout: Duration,
    f: impl FnOnce(&Solver, &ikd_solver::PoseRequest<'_>) -> Result<T, SolveError>,
) -> Result<T, Refusal> {
    let solver = robot.solver();
    check_pose(req, solver)?;
    let target = pose_target(req);
    let n = req.n_joints as usize;
    let request = ikd_solver::PoseRequest {
        target: &target,
        seed: (n > 0).then(|| &req.seed[..n]),
        options: pose_options(req, max_timeout),
    };
    Ok(f(solver, &request)?)
}

/// Writes a refusal (or busy) with its one-line detail.
fn refuse(
    req: &PoseRequest,
    resp: &mut PoseResponse,
    code: u32,
    detail: impl Display,
    started: Instant,
) {
    *resp = PoseResponse::zeroed();
    resp.version = PROTOCOL_VERSION;
    resp.seq = req.seq;
    resp.status = code;
    // Writing into a fixed buffer cannot fail; overlong text is cut.
    let _ = write!(FixedText::new(&mut resp.detail), "{detail}");
    resp.solve_ns = elapsed_ns(started);
}

fn elapsed_ns(since: Instant) -> u64 {
    u64::try_from(since.elapsed().as_nanos()).unwrap_or(u64::MAX)
}

/// Lowers the calling thread to `nice` (a refusal is logged).
fn set_nice(nice: i32, who: &str) {
    if let Err(error) = crate::realtime::set_thread_nice(nice) {
        tracing::warn!(%error, "{who} keeps the serving thread's nice value");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ikd_codec::encode_pose_request;
    use ikd_solver::PoseOptions;

    fn request(robot: &Robot) -> PoseRequest {
        let q = [0.0, -0.1, 0.1, -0.1, 1.1708];
        let chain = robot.chain();
        let target = chain.forward_kinematics(&q, &mut ikd_model::ChainData::new(chain));
        let mut req = PoseRequest::zeroed();
        encode_pose_request(&target, None, &PoseOptions::DEFAULT, &mut req);
        req.version = PROTOCOL_VERSION;
        req.seq = 7;
        req
    }

    fn answered(robot: &Robot, req: &PoseRequest) -> PoseResponse {
        let mut resp = PoseResponse::zeroed();
        let mut ws = robot.solver().pose_workspace();
        answer_pose(
            robot,
            &mut ws,
            req,
            &mut resp,
            PoseConfig::DEFAULT_MAX_TIMEOUT,
        );
        assert_eq!((resp.version, resp.seq), (PROTOCOL_VERSION, 7));
        resp
    }

    #[test]
    fn protocol_faults_are_refused_first() {
        let robot = crate::tr400();
        let good = request(&robot);
        let resp = answered(&robot, &good);
        assert_eq!((resp.status, resp.converged), (status::OK, 1));
        let old = PoseRequest {
            version: 2,
            position: [f64::NAN; 3],
            ..good
        };
        let resp = answered(&robot, &old);
        assert_eq!(resp.status, status::BAD_VERSION);
        let detail = format!("request version 2, this server speaks version {PROTOCOL_VERSION}");
        assert_eq!(resp.detail_str(), detail);
        let resp = answered(&robot, &PoseRequest { wake: 3, ..good });
        assert_eq!(resp.status, status::INVALID_SETTING);
        assert!(resp.detail_str().starts_with("wake 3 is not"));
        assert_eq!((resp.q, resp.stop), ([0.0; ikd_wire::MAX_JOINTS], 0));
    }

    #[test]
    fn a_budget_beyond_the_servers_is_capped() {
        let robot = crate::tr400();
        let mut req = request(&robot);
        // Unreachable: the solve runs its whole budget.
        req.position = [10.0, 0.0, 0.0];
        req.timeout_ms = 60_000.0;
        let mut resp = PoseResponse::zeroed();
        let mut ws = robot.solver().pose_workspace();
        answer_pose(&robot, &mut ws, &req, &mut resp, Duration::from_millis(20));
        assert_eq!(resp.stop, ikd_wire::codes::stop::TIMED_OUT);
        assert!(resp.solve_ns < 2_000_000_000, "{} ns", resp.solve_ns);
    }

    #[test]
    fn the_rust_clients_defaults_are_the_solvers() {
        let d = PoseOptions::DEFAULT;
        assert_eq!(ikd_client::DEFAULT_POSE_TOLERANCE, d.tolerance);
        assert_eq!(ikd_client::DEFAULT_POSE_TIMEOUT, d.timeout);
        assert_eq!(ikd_client::DEFAULT_POSE_RESTARTS, d.max_restarts);
        assert_eq!(ikd_client::DEFAULT_POSE_ITERATIONS, d.max_iterations);
    }

    #[test]
    fn a_config_without_workers_or_queue_is_refused() {
        for config in [
            PoseConfig {
                workers: 0,
                ..PoseConfig::default()
            },
            PoseConfig {
                queue: 0,
                ..PoseConfig::default()
            },
            PoseConfig {
                max_timeout: Duration::ZERO,
                ..PoseConfig::default()
            },
        ] {
            assert!(config.validate().is_err(), "{config:?}");
        }
        assert!(PoseConfig::default().validate().is_ok());
    }
}
