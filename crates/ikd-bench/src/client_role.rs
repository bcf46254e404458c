//! What one client process does (`ikd bench --client-role JOB`): connect to its instances,
//! step them along a smooth path either back to back or at a fixed rate,
//! and write every round trip (and the server's own solve time from each response) to a file. The bench
//! starts these as separate processes because that is how a controller talks to ikd: the
//! measured round trip then includes a real cross-process wake-up.

use crate::trajectory::{self, Scenario};
use crate::{progress, robots};
use anyhow::{bail, Context};
use ikd_client::wire::StepRequest;
use ikd_client::{step_request, Client, ClientOptions, WaitStrategy};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// How a client waits for its response (the client library's strategies).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Wait {
    /// Poll the pending response (no wake-up asked of the server).
    Spin,
    /// Sleep on the response-ready event at once.
    Event,
    /// Poll for `spin_us`, then sleep on the event.
    Hybrid { spin_us: u64 },
}

impl Wait {
    pub fn label(self) -> String {
        match self {
            Wait::Spin => "busy-poll".into(),
            Wait::Event => "event".into(),
            Wait::Hybrid { spin_us } => format!("hybrid ({spin_us} µs spin)"),
        }
    }

    fn strategy(self) -> WaitStrategy {
        match self {
            Wait::Spin => WaitStrategy::Spin,
            Wait::Event => WaitStrategy::Event,
            Wait::Hybrid { spin_us } => WaitStrategy::Hybrid {
                spin: Duration::from_micros(spin_us),
            },
        }
    }
}

/// Configurations per instance: the path repeats after this many control steps.
const PATH_STEPS: usize = 2_000;

/// Everything a client process is told (as JSON on its command line).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Job {
    /// The iceoryx2 config file of the server's namespace.
    pub iceoryx_config: PathBuf,
    pub robots_dir: PathBuf,
    /// The robot the instances run (profile or URDF path), to build the path to step along.
    pub robot: String,
    /// Instances this client steps, all of them once per tick.
    pub instances: Vec<String>,
    pub wait: Wait,
    /// Ticks per second; `None` sends each request as soon as the last response is in.
    pub rate_hz: Option<f64>,
    /// Untimed steps per instance before the start.
    pub warmup_steps: usize,
    /// When the timed run starts (ns since the Unix epoch), shared by all clients of a run.
    pub start_unix_ns: u128,
    pub duration_ms: u64,
    /// Stop after this many timed steps (all instances together) even before the duration.
    pub max_steps: Option<usize>,
    /// Response timeout of each step.
    pub timeout_ms: u64,
    /// Where to write the [`Outcome`] as JSON.
    pub output: PathBuf,
}

/// What a client measured.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Outcome {
    /// Round trip of each successful step: request sent → response read.
    pub rtt_ns: Vec<u64>,
    /// The server's solve time of the same steps, as reported in the responses.
    pub solve_ns: Vec<u64>,
    /// Steps that failed (timeout, refusal, lost connection).
    pub errors: u64,
    pub first_error: Option<String>,
    /// Steps that completed after the end of their tick (rate runs only), plus the steps of
    /// ticks skipped because the previous tick ran a whole period past them.
    pub deadline_misses: u64,
    /// Wall time of the timed run (s).
    pub elapsed_s: f64,
}

fn unix_ns() -> u128 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos())
}

/// One instance: its connection and its path, each step a prepared request.
struct Stepped {
    client: Client,
    requests: Vec<StepRequest>,
    next: usize,
}

impl Stepped {
    fn step(&mut self) -> Result<ikd_client::wire::StepResponse, ikd_client::ClientError> {
        let req = &self.requests[self.next];
        self.next = (self.next + 1) % self.requests.len();
        self.client.step(req)
    }
}

/// Connects to every instance, warms up, waits for the shared start, and runs the timed
/// loop. One thread steps all of this client's instances in turn, as a cell controller steps
/// its robots each cycle: a lean load generator (one wake-up per tick, not one per robot),
/// so the many-robot runs measure the server rather than the scheduling of client threads.
pub fn run(job: &Job) -> anyhow::Result<Outcome> {
    let robot = robots::load(&job.robot, &job.robots_dir)?;
    let path = trajectory::build(&robot, Scenario::Path, PATH_STEPS)?.steps;
    let requests = path
        .iter()
        .map(|s| step_request(&s.q, &s.dx))
        .collect::<Result<Vec<_>, _>>()?;
    let options = ClientOptions {
        timeout: Duration::from_millis(job.timeout_ms),
        wait: job.wait.strategy(),
        iceoryx: ikd_client::iceoryx_config(Some(&job.iceoryx_config))?,
    };
    let mut stepped = job
        .instances
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let client = Client::connect(name, options.clone())
                .with_context(|| format!("connecting to '{name}'"))?;
            // Instances start at different points of the path, as independent robots would.
            let next = i * PATH_STEPS / job.instances.len().max(1);
            Ok(Stepped {
                client,
                requests: requests.clone(),
                next,
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    for s in &mut stepped {
        for _ in 0..job.warmup_steps {
            s.step().context("warm-up step")?;
        }
    }
    let wait = job.start_unix_ns.saturating_sub(unix_ns());
    if wait > 10_000_000_000 {
        bail!("the start is {wait} ns away: clocks or job are wrong");
    }
    std::thread::sleep(Duration::from_nanos(wait as u64));
    Ok(timed(job, &mut stepped))
}

/// The timed loop: every instance stepped once per tick on the rate's schedule (a tick the
/// loop is already a whole period late for is skipped, its steps counted as missed), or
/// back to back.
fn timed(job: &Job, stepped: &mut [Stepped]) -> Outcome {
    let duration = Duration::from_millis(job.duration_ms);
    let max_steps = job.max_steps.unwrap_or(usize::MAX);
    let period = job.rate_hz.map(|hz| Duration::from_secs_f64(1.0 / hz));
    let capacity = match job.rate_hz {
        Some(hz) => (hz * duration.as_secs_f64()) as usize * stepped.len() + stepped.len(),
        None => max_steps.min(2_000_000),
    };
    let mut out = Outcome {
        rtt_ns: Vec::with_capacity(capacity),
        solve_ns: Vec::with_capacity(capacity),
        ..Outcome::default()
    };
    let start = Instant::now();
    let mut tick = 0u32;
    while start.elapsed() < duration && out.rtt_ns.len() < max_steps {
        let deadline = period.map(|p| start + p * (tick + 1));
        if let (Some(p), Some(end)) = (period, deadline) {
            let scheduled = start + p * tick;
            let now = Instant::now();
            if now >= end {
                out.deadline_misses += stepped.len() as u64;
                tick += 1;
                continue;
            }
            if now < scheduled {
                std::thread::sleep(scheduled - now);
            }
        }
        tick += 1;
        for s in stepped.iter_mut() {
            let sent = Instant::now();
            match s.step() {
                Ok(resp) => {
                    let done = Instant::now();
                    out.rtt_ns
                        .push(u64::try_from((done - sent).as_nanos()).unwrap_or(u64::MAX));
                    out.solve_ns.push(resp.solve_ns);
                    if deadline.is_some_and(|end| done > end) {
                        out.deadline_misses += 1;
                    }
                }
                Err(e) => {
                    out.errors += 1;
                    out.first_error.get_or_insert_with(|| e.to_string());
                }
            }
        }
    }
    out.elapsed_s = start.elapsed().as_secs_f64();
    out
}

/// The client-role entry point: runs the job given as JSON and writes its outcome.
pub fn main(job_json: &str) -> anyhow::Result<()> {
    let job: Job = serde_json::from_str(job_json).context("parsing the client job")?;
    let outcome = run(&job)?;
    if let Some(e) = &outcome.first_error {
        progress(format!(
            "client: {} failed steps, first: {e}",
            outcome.errors
        ));
    }
    let text = serde_json::to_string(&outcome)?;
    std::fs::write(&job.output, text).with_context(|| format!("writing {}", job.output.display()))
}
