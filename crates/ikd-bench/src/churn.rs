//! Load beside the measured clients, on the last instance, while they step every instance:
//! - attach churn: a client that connects, steps once and disconnects, over and over (a second
//!   client of the instance). Connecting is the control plane's work (opening the newcomer's
//!   boards, then releasing them);
//! - pose solves: a client that asks pose solves one after the other, flat out. Solving is the
//!   pose workers' work (milliseconds each, beside the serving thread).
//!
//! The measured rows with and without the load, from the same run, show whether it reaches
//! the data plane.

use ikd_client::wire::codes::status;
use ikd_client::wire::{PoseRequest, StepRequest};
use ikd_client::{Client, ClientError, ClientOptions};
use ikd_model::ChainData;
use ikd_profile::Robot;
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How often the churning client attaches and detaches.
pub const PERIOD: Duration = Duration::from_millis(100);

/// What the churning client did.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct ChurnCount {
    /// Connect–step–disconnect cycles completed.
    pub cycles: u64,
    /// Cycles whose connect or step failed.
    pub failures: u64,
}

/// The churning client's thread.
pub struct Churn {
    stop: Arc<AtomicBool>,
    thread: JoinHandle<ChurnCount>,
}

impl Churn {
    /// Starts connecting to `instance`, stepping `request` once and disconnecting every
    /// [`PERIOD`], until [`Churn::stop`].
    pub fn start(instance: String, options: ClientOptions, request: StepRequest) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let stopping = Arc::clone(&stop);
        let thread = std::thread::spawn(move || {
            // Nice 19: the churning client's own work (creating its node, boards and ports, a
            // millisecond or more of CPU per connection) runs only when the measured clients
            // and the server leave a CPU idle, so that the rows measure what attaching costs
            // the server, not the CPU the newcomer takes on a 2-core machine. Lowering
            // one's own priority is never refused on Linux.
            let _ = ikd_service::set_thread_nice(19);
            let mut count = ChurnCount::default();
            let mut next = Instant::now();
            while !stopping.load(Ordering::Relaxed) {
                let cycle = Client::connect(&instance, options.clone())
                    .and_then(|mut client| client.step(&request).map(|_| ()));
                count.cycles += 1;
                count.failures += u64::from(cycle.is_err());
                next += PERIOD;
                std::thread::sleep(next.saturating_duration_since(Instant::now()));
            }
            count
        });
        Self { stop, thread }
    }

    /// Stops the churn and says what it did.
    pub fn stop(self) -> ChurnCount {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.join().unwrap_or_default()
    }
}

/// What the posing client did.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct PoseCount {
    /// Pose solves answered (status ok).
    pub solves: u64,
    /// Of those, the converged ones.
    pub converged: u64,
    /// Requests answered busy (the server's pose queue was full).
    pub busy: u64,
    /// Requests that failed otherwise.
    pub failures: u64,
    /// Median of the server's time per answered solve (`solve_ns`), µs.
    pub solve_p50_us: f64,
}

/// How long the posing client waits for an answer beyond its budget: a worker at nice 19 on a
/// machine the measured clients keep busy may wait that long for a CPU.
pub const POSE_PATIENCE: Duration = Duration::from_secs(10);

/// The posing client's thread.
pub struct PoseLoad {
    stop: Arc<AtomicBool>,
    thread: JoinHandle<PoseCount>,
}

/// Targets of the posing client: the tip poses at joint positions spread over the ranges
/// (fixed, so every run asks the same), each solved from the middle of the ranges with the
/// client's default tolerance and budget (1e-5, 5 ms).
fn pose_targets(robot: &Robot) -> Vec<PoseRequest> {
    let chain = robot.chain();
    let mut data = ChainData::new(chain);
    [0.2, 0.4, 0.6, 0.8]
        .iter()
        .map(|&at| {
            let q: Vec<f64> = robot
                .solver()
                .limits()
                .joints()
                .iter()
                .enumerate()
                .map(|(j, limit)| {
                    let (lower, upper) = limit.position.unwrap_or((-3.0, 3.0));
                    // Each joint at another fraction of its range.
                    let f = (at + 0.15 * j as f64).fract();
                    lower + (0.1 + 0.8 * f) * (upper - lower)
                })
                .collect();
            let pose = chain.forward_kinematics(&q, &mut data);
            let p = pose.position;
            ikd_client::pose_request([p.x, p.y, p.z], pose.rotation_rows(), None)
                .expect("a pose request without a seed fits the wire")
        })
        .collect()
}

impl PoseLoad {
    /// Starts asking pose solves of `instance` one after the other, cycling through targets
    /// of `robot`, until [`PoseLoad::stop`]. The client runs at normal priority (it mostly
    /// waits for its answers); the server solves at the lowest, so under full load a solve
    /// waits for CPU: the client waits [`POSE_PATIENCE`] for each answer.
    pub fn start(instance: String, options: ClientOptions, robot: &Robot) -> Self {
        let options = ClientOptions {
            timeout: POSE_PATIENCE,
            ..options
        };
        let stop = Arc::new(AtomicBool::new(false));
        let stopping = Arc::clone(&stop);
        let targets = pose_targets(robot);
        let thread = std::thread::spawn(move || {
            let mut count = PoseCount::default();
            let mut solve_ns = Vec::new();
            let mut client = Client::connect(&instance, options).ok();
            for req in targets.iter().cycle() {
                if stopping.load(Ordering::Relaxed) {
                    break;
                }
                let Some(c) = client.as_mut() else {
                    count.failures += 1;
                    break;
                };
                match c.ik(req) {
                    Ok(resp) => {
                        count.solves += 1;
                        count.converged += u64::from(resp.converged == 1);
                        solve_ns.push(resp.solve_ns);
                    }
                    Err(ClientError::Rejected { status: code, .. }) if code == status::BUSY => {
                        count.busy += 1;
                    }
                    Err(_) => count.failures += 1,
                }
            }
            solve_ns.sort_unstable();
            count.solve_p50_us = solve_ns
                .get(solve_ns.len() / 2)
                .map_or(0.0, |&ns| ns as f64 / 1e3);
            count
        });
        Self { stop, thread }
    }

    /// Stops asking and says what was solved.
    pub fn stop(self) -> PoseCount {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.join().unwrap_or_default()
    }
}
