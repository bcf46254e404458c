//! What one client process does (`ikd bench --client-role JOB`): connect to its instances,
//! step them along a smooth path either back to back or at a fixed rate,
//! and write every round trip (and the server's own solve time from each response) to a file. The bench
//! starts these as separate processes because that is how a controller talks to ikd: the
//! measured round trip then includes a real cross-process wake-up.

use crate::trajectory::{self, Scenario};
use crate::{progress, robots};
use anyhow::{bail, Context};
use ikd_client::wire::StepRequest;
use ikd_client::{step_request, Client, ClientError, ClientOptions, WaitStrategy};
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
pub(crate) const PATH_STEPS: usize = 2_000;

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
    /// Offset of each instance's ticks from the start of each period (ns), in the order of
    /// `instances`, ascending: all zero when the ticks are aligned.
    pub phases_ns: Vec<u64>,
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
    /// Steps that completed after the end of their tick (rate runs only), plus the steps
    /// skipped because the loop reached them a whole period after their tick began.
    pub deadline_misses: u64,
    /// Of those, the skipped steps (never sent).
    pub skipped: u64,
    /// Wall time of the timed run (s).
    pub elapsed_s: f64,
    /// Instances this client could not connect to (after [`ATTACH_ATTEMPTS`] attempts each):
    /// not stepped, and reported rather than ending the run.
    #[serde(default)]
    pub unreachable: Vec<String>,
}

fn unix_ns() -> u128 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos())
}

/// Attempts at attaching before a client gives up on an instance.
const ATTACH_ATTEMPTS: usize = 5;

/// Connects to `name`, trying again when the attach is not answered in time: the server opens
/// the clients' boards one after another on its control thread, and with 64 instances on a
/// loaded 2-core machine one attach can wait longer than a client's patience. Other errors end
/// at once.
fn connect_patiently(name: &str, options: &ClientOptions) -> anyhow::Result<Client> {
    let mut attempt = 1;
    loop {
        match Client::connect(name, options.clone()) {
            Ok(client) => return Ok(client),
            Err(ClientError::Timeout { .. }) if attempt < ATTACH_ATTEMPTS => attempt += 1,
            Err(e) => {
                return Err(e)
                    .with_context(|| format!("connecting to '{name}' (attempt {attempt})"))
            }
        }
    }
}

/// One instance: its connection, its tick's offset in the period and its path, each step a
/// prepared request.
struct Stepped {
    client: Client,
    phase_ns: u64,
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
    if job.phases_ns.len() != job.instances.len() {
        bail!(
            "the job gives {} phases for {} instances",
            job.phases_ns.len(),
            job.instances.len()
        );
    }
    let robot = robots::load(&job.robot, &job.robots_dir, &Default::default())?;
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
    let mut stepped = Vec::with_capacity(job.instances.len());
    let mut unreachable = Vec::new();
    for (i, (name, &phase_ns)) in job.instances.iter().zip(&job.phases_ns).enumerate() {
        match connect_patiently(name, &options) {
            Ok(client) => stepped.push(Stepped {
                client,
                phase_ns,
                requests: requests.clone(),
                // Instances start at different points of the path, as independent robots would.
                next: i * PATH_STEPS / job.instances.len().max(1),
            }),
            Err(e) => {
                progress(format!("client: {name} not measured: {e:#}"));
                unreachable.push(name.clone());
            }
        }
    }
    for s in &mut stepped {
        for _ in 0..job.warmup_steps {
            s.step().context("warm-up step")?;
        }
    }
    let wait = job.start_unix_ns.saturating_sub(unix_ns());
    if wait > 10_000_000_000 {
        bail!("the start is {wait} ns away: clocks or job are wrong");
    }
    precise_timers();
    std::thread::sleep(Duration::from_nanos(wait as u64));
    // The shared start on this process's clock, whatever this wake-up's delay: the clients'
    // ticks then keep their phases to each other.
    let late = Duration::from_nanos(unix_ns().saturating_sub(job.start_unix_ns) as u64);
    let start = Instant::now()
        .checked_sub(late)
        .unwrap_or_else(Instant::now);
    let mut outcome = match job.rate_hz {
        Some(hz) => paced(job, &mut stepped, start, Duration::from_secs_f64(1.0 / hz)),
        None => back_to_back(job, &mut stepped),
    };
    outcome.unreachable = unreachable;
    Ok(outcome)
}

/// Ends timed sleeps on time: Linux lets a sleep end up to the thread's timer slack late
/// (50 µs by default), which would bunch the staggered ticks of the many-robot runs.
fn precise_timers() {
    // SAFETY: PR_SET_TIMERSLACK takes one integer and changes only this thread's slack.
    unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1_000 as libc::c_ulong, 0, 0, 0) };
}

/// Waits shorter than this are spun (yielding) rather than slept: a timed sleep and its
/// wake-up cost tens of µs on a VM, more than the wait.
const SPIN_BELOW: Duration = Duration::from_micros(40);

/// The waits a client spins rather than sleeps: [`SPIN_BELOW`], or none under a real-time
/// policy. A real-time task's timers fire without slack and its wake-up preempts any normal
/// task, so its sleeps end on time; and a real-time task that spins takes its CPU from every
/// normal task (the kernel throttles it at 95 % of each second), while the send time of a
/// request only has to be on time to well within its 1 ms deadline.
fn spin_below() -> Duration {
    // SAFETY: pid 0 is the calling thread; the call only reads its policy.
    match unsafe { libc::sched_getscheduler(0) } {
        libc::SCHED_FIFO | libc::SCHED_RR => Duration::ZERO,
        _ => SPIN_BELOW,
    }
}

/// Sleeps until `t` on the monotonic clock (the one `Instant` reads), with an absolute
/// deadline, so a preemption between reading the clock and sleeping costs no extra time;
/// waits shorter than `spin_below` are spun.
fn sleep_until(t: Instant, spin_below: Duration) {
    let now = Instant::now();
    if t <= now {
        return;
    }
    if t - now < spin_below {
        while Instant::now() < t {
            std::thread::yield_now();
        }
        return;
    }
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid timespec to fill; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    let ns = ts.tv_nsec as u128 + (t - now).as_nanos();
    ts.tv_sec += (ns / 1_000_000_000) as libc::time_t;
    ts.tv_nsec = (ns % 1_000_000_000) as libc::c_long;
    // SAFETY: as above. Only a signal ends it early, and a signal ends the run (the next step
    // fails with `Interrupted`).
    unsafe {
        libc::clock_nanosleep(
            libc::CLOCK_MONOTONIC,
            libc::TIMER_ABSTIME,
            &ts,
            std::ptr::null_mut(),
        )
    };
}

/// Sample buffers for `steps` round trips.
fn outcome_for(steps: usize) -> Outcome {
    Outcome {
        rtt_ns: Vec::with_capacity(steps),
        solve_ns: Vec::with_capacity(steps),
        ..Outcome::default()
    }
}

impl Outcome {
    /// Records one step sent at `sent`; returns when its response came (None: it failed).
    fn record(
        &mut self,
        sent: Instant,
        result: Result<ikd_client::wire::StepResponse, ikd_client::ClientError>,
    ) -> Option<Instant> {
        match result {
            Ok(resp) => {
                let done = Instant::now();
                self.rtt_ns
                    .push(u64::try_from((done - sent).as_nanos()).unwrap_or(u64::MAX));
                self.solve_ns.push(resp.solve_ns);
                Some(done)
            }
            Err(e) => {
                self.errors += 1;
                self.first_error.get_or_insert_with(|| e.to_string());
                None
            }
        }
    }
}

/// Every instance stepped in turn, each request sent as soon as the last response is in.
fn back_to_back(job: &Job, stepped: &mut [Stepped]) -> Outcome {
    let start = Instant::now();
    let duration = Duration::from_millis(job.duration_ms);
    let max_steps = job.max_steps.unwrap_or(usize::MAX);
    let mut out = outcome_for(max_steps.min(2_000_000));
    while start.elapsed() < duration && out.rtt_ns.len() < max_steps {
        for s in stepped.iter_mut() {
            let sent = Instant::now();
            let result = s.step();
            out.record(sent, result);
        }
    }
    out.elapsed_s = start.elapsed().as_secs_f64();
    out
}

/// Every instance stepped once per period, at its own phase: the loop sleeps until each
/// instance's tick and sends its request then. A step misses its deadline when its response
/// comes after the end of its tick (one period after the tick began); a step the loop only
/// reaches after that end is skipped and counted as missed.
///
/// The periods are counted from the shared `start`, so every client's ticks keep their phases;
/// a client that was not ready at the start (slow to connect) begins with the first whole
/// period after it is, rather than counting its own start-up as missed ticks.
fn paced(job: &Job, stepped: &mut [Stepped], start: Instant, period: Duration) -> Outcome {
    let duration = Duration::from_millis(job.duration_ms);
    let periods = (duration.as_secs_f64() / period.as_secs_f64()).ceil() as u32;
    let late = start.elapsed().as_nanos();
    let first = u32::try_from(late.div_ceil(period.as_nanos().max(1))).unwrap_or(u32::MAX);
    let start = start + period * first;
    let max_steps = job.max_steps.unwrap_or(usize::MAX);
    let spin_below = spin_below();
    let mut out = outcome_for(periods as usize * stepped.len());
    'run: for k in 0..periods {
        for s in stepped.iter_mut() {
            if out.rtt_ns.len() >= max_steps {
                break 'run;
            }
            let tick = start + period * k + Duration::from_nanos(s.phase_ns);
            let end = tick + period;
            if Instant::now() >= end {
                out.deadline_misses += 1;
                out.skipped += 1;
                continue;
            }
            sleep_until(tick, spin_below);
            let sent = Instant::now();
            let result = s.step();
            if out.record(sent, result).is_some_and(|done| done > end) {
                out.deadline_misses += 1;
            }
        }
    }
    // The schedule's length, or longer if the loop ended behind it.
    out.elapsed_s = start.elapsed().max(period * periods).as_secs_f64();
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

#[cfg(test)]
mod tests {
    use super::*;

    /// An instance no server serves is reported as not measured, and the client still
    /// steps the others (here: none) instead of ending the run with an error.
    #[test]
    fn an_unreachable_instance_is_reported_not_fatal() {
        let namespace = ikd_client::Namespace::unique_without_scans("ikdrole").unwrap();
        let repo = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
        let job = Job {
            iceoryx_config: namespace.config_file().to_path_buf(),
            robots_dir: repo.join("robots"),
            robot: "tr400".into(),
            instances: vec!["nobody".into()],
            phases_ns: vec![0],
            wait: Wait::Spin,
            rate_hz: Some(1_000.0),
            warmup_steps: 1,
            start_unix_ns: unix_ns(),
            duration_ms: 5,
            max_steps: None,
            timeout_ms: 100,
            output: namespace.dir().join("outcome.json"),
        };
        let outcome = run(&job).unwrap();
        assert_eq!(outcome.unreachable, ["nobody"]);
        assert!(outcome.rtt_ns.is_empty() && outcome.errors == 0);
    }
}
