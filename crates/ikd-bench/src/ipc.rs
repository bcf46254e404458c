//! Round trips over IPC: one server instance, one client process, for each way of waiting
//! (busy-poll, event, hybrid), both back to back and paced at a control rate. The server's
//! own solve time comes back in every response, so each round trip splits into the solve and
//! the transport (round trip − solve): the transport is what IPC costs.

use crate::client_role::{Outcome, Wait};
use crate::placement::Placement;
use crate::procfs::CpuWindow;
use crate::progress;
use crate::served::{ClientPlan, Launcher, Polling, Served, Ticks};
use crate::stats::{curve, Summary};
use ikd_profile::Robot;
use serde::Serialize;
use std::cell::Cell;
use std::time::Duration;

/// How much to measure per wait mode.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Back-to-back round trips.
    pub steps: usize,
    /// Length of the paced run.
    pub paced: Duration,
    pub rate_hz: f64,
    pub warmup_steps: usize,
    pub start_in: Duration,
}

/// A waiting mode: the client's strategy and the server's polling.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Mode {
    pub(crate) wait: Wait,
    /// Busy-poll pairs with a server that never sleeps during the run, event with one that
    /// sleeps at once (neither anticipates), hybrid with the server's defaults.
    pub(crate) server: Polling,
}

pub(crate) const MODES: [Mode; 3] = [
    Mode {
        wait: Wait::Spin,
        server: Polling {
            spin_us: 60_000_000,
            anticipate_us: 0,
        },
    },
    Mode {
        wait: Wait::Event,
        server: Polling {
            spin_us: 0,
            anticipate_us: 0,
        },
    },
    Mode {
        wait: Wait::Hybrid { spin_us: 20 },
        server: Polling::DEFAULT,
    },
];

/// What an IPC round trip contains, recorded with the results.
pub const METHOD: &str = "one `ikd serve` instance of the served robot and one `ikd bench --client-role` \
    process (ikd-client); each step is a prepared request along a smooth path, timed from before \
    Client::step to after it returns the response; solve = the server's solve_ns from the response; \
    transport = round trip - solve. A fresh server per wait mode: busy-poll (client spins, server never \
    sleeps), event (client sleeps on its listener at once, server sleeps at once), hybrid (client spins \
    20 us then sleeps; server polls 50 us after a request then sleeps, and anticipates periodic \
    requests: once they come a steady period apart it sleeps until 50 us before the next is due and \
    polls for it until 50 us after)";

/// Upper bound of one back-to-back round trip, to bound the run.
const STEP_BOUND: Duration = Duration::from_millis(1);

#[derive(Debug, Clone, Serialize)]
pub struct IpcResult {
    /// `busy-poll`, `event` or `hybrid (… µs spin)`.
    pub wait: String,
    /// `back-to-back` or `<rate> Hz`.
    pub pacing: String,
    /// Where the server and the client ran (see `placement`).
    pub placement: String,
    pub server_spin_us: u64,
    /// The server's anticipation lead for periodic requests (0: none).
    pub server_anticipate_us: u64,
    /// Server CPU during the paced run, in cores (1.0 = one core busy); not measured back
    /// to back.
    pub server_cpu: Option<f64>,
    /// Round trip, client side.
    pub p50_ns: u64,
    pub p99_ns: u64,
    pub p999_ns: u64,
    pub max_ns: u64,
    pub rtt: Summary,
    /// The server's solve time (from the responses).
    pub solve: Summary,
    /// Round trip − solve, per step.
    pub transport: Summary,
    /// `[percentile, ns]` of the round trip, for the distribution plot.
    pub curve: Vec<[f64; 2]>,
    pub errors: u64,
}

impl IpcResult {
    /// Summarises the outcomes of one run (several clients' samples pooled).
    fn from_outcomes(
        mode: &Mode,
        placement: Placement,
        pacing: String,
        outcomes: &[Outcome],
        server_cpu: Option<f64>,
    ) -> Self {
        let mut rtt: Vec<u64> = outcomes
            .iter()
            .flat_map(|o| o.rtt_ns.iter().copied())
            .collect();
        let mut solve: Vec<u64> = outcomes
            .iter()
            .flat_map(|o| o.solve_ns.iter().copied())
            .collect();
        let mut transport: Vec<u64> = rtt
            .iter()
            .zip(&solve)
            .map(|(r, s)| r.saturating_sub(*s))
            .collect();
        let summary = Summary::of(&mut rtt);
        Self {
            wait: mode.wait.label(),
            pacing,
            placement: placement.label().into(),
            server_spin_us: mode.server.spin_us,
            server_anticipate_us: mode.server.anticipate_us,
            server_cpu,
            p50_ns: summary.p50_ns,
            p99_ns: summary.p99_ns,
            p999_ns: summary.p999_ns,
            max_ns: summary.max_ns,
            // `rtt` is sorted by `Summary::of`, as `curve` needs.
            curve: curve(&rtt),
            rtt: summary,
            solve: Summary::of(&mut solve),
            transport: Summary::of(&mut transport),
            errors: outcomes.iter().map(|o| o.errors).sum(),
        }
    }
}

/// Every wait mode, back to back and paced, against one instance of `robot`, in each
/// placement.
pub fn run(
    launcher: &Launcher,
    robot: &Robot,
    options: Options,
    placements: &[Placement],
) -> anyhow::Result<Vec<IpcResult>> {
    let mut results = Vec::new();
    for (p, &placement) in placements.iter().enumerate() {
        for (index, mode) in MODES.iter().enumerate() {
            progress(format!(
                "ipc: {}, server spin {} µs, anticipation {} µs, {}",
                mode.wait.label(),
                mode.server.spin_us,
                mode.server.anticipate_us,
                placement.label()
            ));
            let label = format!("ipc-{p}-{index}");
            let served = Served::start(launcher, &label, robot, 1, mode.server, placement)?;
            let groups = vec![served.instances().to_vec()];
            let plans = [
                // Bounded by 1 ms a step, far above any round trip measured here.
                (
                    "back-to-back".to_string(),
                    None,
                    STEP_BOUND * options.steps as u32,
                    Some(options.steps),
                ),
                (
                    format!("{} Hz", options.rate_hz),
                    Some(options.rate_hz),
                    options.paced,
                    None,
                ),
            ];
            for (pacing, rate_hz, duration, max_steps) in plans {
                let plan = ClientPlan {
                    wait: mode.wait,
                    rate_hz,
                    ticks: Ticks::Aligned,
                    warmup_steps: options.warmup_steps,
                    duration,
                    max_steps,
                    start_in: options.start_in,
                };
                let window = Cell::new(None);
                let outcomes = served.run_clients(&groups, &plan, || {
                    if rate_hz.is_some() {
                        window.set(Some(CpuWindow::start(served.pid())?));
                    }
                    Ok(())
                })?;
                let cpu = window.take().map(|w| w.share()).transpose()?;
                results.push(IpcResult::from_outcomes(
                    mode, placement, pacing, &outcomes, cpu,
                ));
            }
        }
    }
    Ok(results)
}
