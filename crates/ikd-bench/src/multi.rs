//! Many robots: N instances in one server, stepped by M client processes, every instance at a
//! fixed control rate for a fixed time; then the same server flat out. Reports what a
//! deployment needs to know: the rate actually achieved, deadline misses, latency tails, and
//! what the server costs in CPU and memory.
//!
//! The instances' ticks are staggered evenly over the period, as those of independent
//! controllers are (their clocks are not phase-locked). The largest level also runs with
//! aligned ticks, every request of a period in one burst: one server thread answers a burst of
//! N requests one after the other, so the last waits about N solves by construction (64 × ~2 µs
//! > 100 µs on a 2-vCPU AMD EPYC VM); that case is reported beside the staggered one, not judged by the targets.
//!
//! Every level runs in each placement, the real-time one (`rt-pinned`, SCHED_FIFO server and
//! clients) included when the OS allows it, with that placement's server polling.

use crate::churn::{Churn, ChurnCount, PoseCount, PoseLoad};
use crate::client_role::{Outcome, Wait};
use crate::placement::Placement;
use crate::procfs::{rss_bytes, CpuWindow};
use crate::progress;
use crate::served::{split, Answer, ClientPlan, Launcher, Polling, Served, Ticks};
use crate::stats::Summary;
use ikd_profile::Robot;
use serde::Serialize;
use std::cell::Cell;
use std::time::Duration;

#[derive(Debug, Clone)]
pub struct Options {
    /// `(instances, client processes)` levels.
    pub levels: Vec<(usize, usize)>,
    pub rate_hz: f64,
    pub duration: Duration,
    pub flat_out: Duration,
    pub warmup_steps: usize,
    pub start_in: Duration,
    /// Whether the extra rows (aligned ticks, echo server, attach churn, pose solves) run in
    /// every placement, or only in the first (a quick run).
    pub extras_in_every_placement: bool,
}

/// The client's waiting in these runs: the client library's default.
const WAIT: Wait = Wait::Hybrid { spin_us: 20 };

/// What a many-robot run contains, recorded with the results.
pub const METHOD: &str = "one `ikd serve` (default polling: 50 us poll window, 50 us anticipation; \
    under SCHED_FIFO, placement rt-pinned: 5 us and 5 us, see each row's polling) with N \
    instances of the served robot, M `ikd bench --client-role` processes (instances split round robin), \
    each stepping every one of its instances once per 1 kHz period from a common start, at the \
    instance's own tick: staggered (the N instances at 0, 1/N, 2/N, ... of the period, each client's \
    instances in consecutive slots; the main case) or aligned (every instance at the start of the \
    period; an extra row for the largest level). A client sleeps until each tick (absolute monotonic \
    deadline, 1 us timer slack; waits under 40 us are spun, except under SCHED_FIFO) and waits hybrid. A step \
    misses its deadline when its response arrives after the end of its tick (one period after the \
    tick), and a step the client only reaches after that end is skipped and also counts as missed; \
    server CPU from /proc/<pid>/stat over the paced run, RSS from /proc/<pid>/status after it; flat \
    out: the same clients back to back";

#[derive(Debug, Clone, Serialize)]
pub struct MultiResult {
    /// `ikd`, or `echo`: a server answering without solving, the baseline (see `Answer`).
    pub server: String,
    /// With attach churn: a further client attached, stepped once and detached every 100 ms
    /// on the last instance (a second client of it) during the run (`None`: no churn).
    pub attach_churn: Option<ChurnCount>,
    /// With pose solves: a further client asked pose solves one after the other on the last
    /// instance during the run (`None`: none).
    pub pose_load: Option<PoseCount>,
    /// Where the server and the clients ran (see `placement`).
    pub placement: String,
    /// How the server polled (`ikd serve --spin-us`, `--anticipate-us`).
    pub polling: Polling,
    pub instances: usize,
    pub clients: usize,
    pub rate_hz: f64,
    /// `staggered` or `aligned` (see [`Ticks`]).
    pub ticks: String,
    pub duration_s: f64,
    /// Completed steps per instance per second, averaged over the instances.
    pub achieved_hz: f64,
    pub deadline_misses: u64,
    /// Of the misses, the ticks a client reached only after their deadline had passed (never
    /// sent): the client was not running, so these tell client scheduling from a late server.
    pub skipped: u64,
    /// Ticks of the paced run, every instance's together: completed steps, failed ones and the
    /// skipped ones (the denominator of the misses).
    pub scheduled: u64,
    /// Completed steps of the paced run.
    pub steps: u64,
    pub errors: u64,
    /// Instances a client could not connect to (after its attempts): not measured, and left
    /// out of `scheduled`, the misses and the quantiles.
    pub unreachable: Vec<String>,
    /// Round trip percentiles over every step of every instance.
    pub p50_ns: u64,
    pub p99_ns: u64,
    pub p999_ns: u64,
    pub max_ns: u64,
    pub solve: Summary,
    /// Server CPU during the paced run, in cores (1.0 = one core busy).
    pub server_cpu: f64,
    /// Server resident memory after the paced run, and its peak.
    pub server_rss_bytes: u64,
    pub server_rss_peak_bytes: u64,
    /// All instances together, stepped back to back by the same clients.
    pub flat_out_steps_per_s: f64,
    pub flat_out_p99_ns: u64,
}

fn pooled_rtt(outcomes: &[Outcome]) -> Summary {
    let mut rtt: Vec<u64> = outcomes
        .iter()
        .flat_map(|o| o.rtt_ns.iter().copied())
        .collect();
    Summary::of(&mut rtt)
}

/// Of `instances`, those the clients reached (at least one, for a rate per instance).
fn measured(instances: usize, outcomes: &[Outcome]) -> usize {
    let unreachable: usize = outcomes.iter().map(|o| o.unreachable.len()).sum();
    instances.saturating_sub(unreachable).max(1)
}

/// Steps per second of all clients together (each over its own timed run).
fn steps_per_s(outcomes: &[Outcome]) -> f64 {
    outcomes
        .iter()
        .map(|o| o.rtt_ns.len() as f64 / o.elapsed_s.max(1e-9))
        .sum()
}

/// The server's polling in each placement: its defaults, except under SCHED_FIFO. There a
/// server that polls all the time (which the defaults do from 16 instances at 1 kHz up, their
/// windows overlapping) would be throttled by the kernel after 95 % of each second and stall
/// for the rest; short windows let it sleep between requests.
fn polling(placement: Placement) -> Polling {
    match placement {
        Placement::Shared | Placement::Pinned { .. } => Polling::DEFAULT,
        Placement::Realtime { .. } => Polling::REALTIME,
    }
}

/// What runs beside the measured clients, on the last instance (see `crate::churn`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Beside {
    Nothing,
    /// A client attaching, stepping once and detaching every 100 ms.
    AttachChurn,
    /// A client asking pose solves flat out.
    PoseSolves,
}

/// A variant of a level: who answers, and what runs beside the measured clients.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Variant {
    answer: Answer,
    beside: Beside,
}

impl Variant {
    const IKD: Self = Self {
        answer: Answer::Solve,
        beside: Beside::Nothing,
    };

    fn label(self) -> &'static str {
        match (self.answer, self.beside) {
            (Answer::Echo, _) => "echo",
            (Answer::Solve, Beside::AttachChurn) => "churn",
            (Answer::Solve, Beside::PoseSolves) => "pose",
            (Answer::Solve, Beside::Nothing) => "ikd",
        }
    }

    /// How the progress line names the variant (nothing for the plain run).
    fn describe(self) -> &'static str {
        match (self.answer, self.beside) {
            (Answer::Echo, _) => ", echo server",
            (Answer::Solve, Beside::AttachChurn) => ", with attach churn",
            (Answer::Solve, Beside::PoseSolves) => ", with pose solves flat out",
            (Answer::Solve, Beside::Nothing) => "",
        }
    }
}

/// One level: `instances` served (answering as `variant` says; a churning or posing client,
/// if any, is a further client of the last instance), stepped by `clients` processes ticking as
/// `ticks` says, placed as `placement` says.
fn level(
    launcher: &Launcher,
    robot: &Robot,
    options: &Options,
    (placement, ticks, variant): (Placement, Ticks, Variant),
    (instances, clients): (usize, usize),
) -> anyhow::Result<MultiResult> {
    progress(format!(
        "multi: {instances} instances, {clients} clients, {} Hz ({} ticks) for {:?}, then flat out for {:?}, {}{}",
        options.rate_hz,
        ticks.label(),
        options.duration,
        options.flat_out,
        placement.label(),
        variant.describe(),
    ));
    let label = format!(
        "multi-{instances}-{}-{}-{}",
        placement.label(),
        ticks.label(),
        variant.label()
    );
    let polling = polling(placement);
    let served = Served::start_answering(
        launcher,
        &label,
        robot,
        instances,
        (polling, placement),
        variant.answer,
    )?;
    let groups = split(served.instances(), clients);
    let last = || served.instances()[instances - 1].clone();
    let churn = (variant.beside == Beside::AttachChurn)
        .then(|| Churn::start(last(), served.client_options(), mid_range_request(robot)));
    let posing = (variant.beside == Beside::PoseSolves)
        .then(|| PoseLoad::start(last(), served.client_options(), robot));
    let plan = ClientPlan {
        wait: WAIT,
        rate_hz: Some(options.rate_hz),
        ticks,
        warmup_steps: options.warmup_steps,
        duration: options.duration,
        max_steps: None,
        start_in: options.start_in,
    };
    let window = Cell::new(None);
    let paced = served.run_clients(&groups, &plan, || {
        window.set(Some(CpuWindow::start(served.pid())?));
        Ok(())
    })?;
    let server_cpu = window.take().map_or(Ok(0.0), |w| w.share())?;
    let (server_rss_bytes, server_rss_peak_bytes) = rss_bytes(served.pid())?;
    let flat_plan = ClientPlan {
        rate_hz: None,
        duration: options.flat_out,
        warmup_steps: 0,
        ..plan
    };
    let flat = served.run_clients(&groups, &flat_plan, || Ok(()))?;
    let attach_churn = churn.map(Churn::stop);
    let pose_load = posing.map(PoseLoad::stop);
    let rtt = pooled_rtt(&paced);
    let mut solve: Vec<u64> = paced
        .iter()
        .flat_map(|o| o.solve_ns.iter().copied())
        .collect();
    let steps: u64 = paced.iter().map(|o| o.rtt_ns.len() as u64).sum();
    let elapsed = paced.iter().map(|o| o.elapsed_s).fold(0.0, f64::max);
    Ok(MultiResult {
        server: variant.answer.label().into(),
        attach_churn,
        pose_load,
        placement: placement.label().into(),
        polling,
        instances,
        clients: groups.len(),
        rate_hz: options.rate_hz,
        ticks: ticks.label().into(),
        duration_s: elapsed,
        achieved_hz: steps_per_s(&paced) / measured(instances, &paced) as f64,
        deadline_misses: paced.iter().map(|o| o.deadline_misses).sum(),
        skipped: paced.iter().map(|o| o.skipped).sum(),
        scheduled: steps + paced.iter().map(|o| o.errors + o.skipped).sum::<u64>(),
        steps,
        errors: paced.iter().chain(&flat).map(|o| o.errors).sum(),
        unreachable: paced
            .iter()
            .flat_map(|o| o.unreachable.iter().cloned())
            .collect(),
        p50_ns: rtt.p50_ns,
        p99_ns: rtt.p99_ns,
        p999_ns: rtt.p999_ns,
        max_ns: rtt.max_ns,
        solve: Summary::of(&mut solve),
        server_cpu,
        server_rss_bytes,
        server_rss_peak_bytes,
        flat_out_steps_per_s: steps_per_s(&flat),
        flat_out_p99_ns: pooled_rtt(&flat).p99_ns,
    })
}

/// A valid step for the churning client: the middle of every joint's range, no motion.
fn mid_range_request(robot: &Robot) -> ikd_client::wire::StepRequest {
    let solver = robot.solver();
    let q: Vec<f64> = solver
        .limits()
        .joints()
        .iter()
        .map(|j| {
            j.position
                .map_or(0.0, |(lower, upper)| 0.5 * (lower + upper))
        })
        .collect();
    ikd_client::step_request(&q, &vec![0.0; solver.rows()])
        .expect("a robot's own joint and task counts fit a request")
}

/// The rows of a many-robot run.
pub struct MultiRows {
    /// Every level, staggered ticks, in each placement.
    pub staggered: Vec<MultiResult>,
    /// The largest level with aligned ticks, in each placement.
    pub aligned: Vec<MultiResult>,
    /// The largest level, staggered, against the echo server, in each placement.
    pub echo: Vec<MultiResult>,
    /// The largest level, staggered, with attach churn beside it, in each placement.
    pub churn: Vec<MultiResult>,
    /// The largest level, staggered, with pose solves flat out beside it, in each placement.
    pub pose: Vec<MultiResult>,
}

/// Every level with staggered ticks, smallest first, in each placement; then the largest
/// level with aligned ticks, against the echo server, with attach churn and with pose solves,
/// in each placement
/// (or only the first, see [`Options::extras_in_every_placement`]).
pub fn run(
    launcher: &Launcher,
    robot: &Robot,
    options: &Options,
    placements: &[Placement],
) -> anyhow::Result<MultiRows> {
    let staggered = placements
        .iter()
        .flat_map(|&p| options.levels.iter().map(move |&l| (p, l)))
        .map(|(p, l)| {
            level(
                launcher,
                robot,
                options,
                (p, Ticks::Staggered, Variant::IKD),
                l,
            )
        })
        .collect::<anyhow::Result<_>>()?;
    let largest = options.levels.iter().max().copied();
    let extra_placements = if options.extras_in_every_placement {
        placements
    } else {
        &placements[..placements.len().min(1)]
    };
    let at_largest = |ticks: Ticks, variant: Variant| {
        extra_placements
            .iter()
            .flat_map(|&p| largest.map(|l| (p, l)))
            .map(|(p, l)| level(launcher, robot, options, (p, ticks, variant), l))
            .collect::<anyhow::Result<Vec<_>>>()
    };
    let echo = Variant {
        answer: Answer::Echo,
        beside: Beside::Nothing,
    };
    let beside = |beside| Variant {
        answer: Answer::Solve,
        beside,
    };
    Ok(MultiRows {
        staggered,
        aligned: at_largest(Ticks::Aligned, Variant::IKD)?,
        echo: at_largest(Ticks::Staggered, echo)?,
        churn: at_largest(Ticks::Staggered, beside(Beside::AttachChurn))?,
        pose: at_largest(Ticks::Staggered, beside(Beside::PoseSolves))?,
    })
}
