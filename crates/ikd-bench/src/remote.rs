//! Remote steps over Zenoh on loopback (`ikd serve --zenoh`), beside the local iceoryx2 round
//! trip to the same server: the round trip of one client back to back, the throughput of
//! several remote clients stepping flat out, and a local client's 1 kHz round trip alone and
//! while a remote client steps flat out on another instance (the data plane's exposure to
//! the bridge).

use crate::progress;
use crate::served::Launcher;
use crate::stats::Summary;
use ikd_profile::Robot;
use serde::Serialize;
use std::time::Duration;

/// How much to measure.
#[derive(Debug, Clone)]
pub struct Options {
    /// Back-to-back round trips per transport.
    pub steps: usize,
    /// The remote client counts of the throughput rows.
    pub clients: Vec<usize>,
    /// Length of each throughput run and of each paced local run.
    pub duration: Duration,
    pub rate_hz: f64,
}

/// What the rows contain, recorded with the results.
pub const METHOD: &str = "one `ikd serve --zenoh` (hybrid polling, its Zenoh peer listening on \
    tcp/127.0.0.1) with one instance per remote client; the clients are threads of the bench \
    process: remote ones through Client::connect_remote (a Zenoh peer connected to the \
    server's endpoint, no multicast scouting), the local one through Client::connect \
    (iceoryx2, hybrid wait). Round trip = Client::step, timed around the call; solve = the \
    server's solve_ns. Throughput: every remote client steps its own instance flat out for the \
    run's length. Exposure: a local client steps r0 at 1 kHz alone, then while one remote \
    client steps r1 flat out";

#[derive(Debug, Clone, Serialize)]
pub struct RemoteRow {
    /// `zenoh (loopback)` or `iceoryx2 (local)`.
    pub transport: String,
    /// `back-to-back`, `flat out` (throughput) or `1 kHz`.
    pub pacing: String,
    pub clients: usize,
    /// What else ran: `alone` or `a remote client flat out`.
    pub beside: String,
    pub rtt: Summary,
    pub solve: Summary,
    /// Steps per second over all clients.
    pub steps_per_s: f64,
    pub errors: u64,
}

/// The section's rows, or why it did not run.
#[derive(Debug, Clone, Default, Serialize)]
pub struct RemoteSection {
    pub rows: Vec<RemoteRow>,
    pub skipped: Option<String>,
}

#[cfg(not(feature = "zenoh"))]
pub fn run(_: &Launcher, _: &Robot, _: &Options) -> anyhow::Result<RemoteSection> {
    let why = "this ikd was built without Zenoh (build it with `--features zenoh`)";
    progress(format!("remote: skipped: {why}"));
    Ok(RemoteSection {
        rows: Vec::new(),
        skipped: Some(why.into()),
    })
}

#[cfg(feature = "zenoh")]
pub fn run(launcher: &Launcher, robot: &Robot, options: &Options) -> anyhow::Result<RemoteSection> {
    zenoh_rows::run(launcher, robot, options).map(|rows| RemoteSection {
        rows,
        skipped: None,
    })
}

#[cfg(feature = "zenoh")]
mod zenoh_rows {
    use super::*;
    use crate::placement::Placement;
    use crate::served::{Answer, Polling, Served};
    use anyhow::Context;
    use ikd_client::{step_request, Client, ClientOptions, RemoteOptions};
    use ikd_wire::StepRequest;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::time::Instant;

    /// The cell name of the bench's server.
    const CELL: &str = "bench";

    pub fn run(
        launcher: &Launcher,
        robot: &Robot,
        options: &Options,
    ) -> anyhow::Result<Vec<RemoteRow>> {
        let port = std::net::TcpListener::bind("127.0.0.1:0")?
            .local_addr()?
            .port();
        let peer = |side: &str, endpoint: &str| {
            format!(
                "{{ mode: \"peer\", {side}: {{ endpoints: [\"tcp/127.0.0.1:{port}\"] }}, \
                 scouting: {{ multicast: {{ enabled: false }} }} }}{endpoint}"
            )
        };
        let server_config = launcher.work_dir.join("remote-server.json5");
        std::fs::write(&server_config, peer("listen", ""))?;
        let instances = options.clients.iter().copied().max().unwrap_or(1).max(2);
        progress(format!("remote: zenoh loopback, {instances} instances"));
        let served = Served::start_with(
            launcher,
            "remote",
            robot,
            instances,
            (Polling::DEFAULT, Placement::Shared),
            Answer::Solve,
            &[
                "--zenoh".into(),
                "--zenoh-config".into(),
                server_config.into(),
                "--zenoh-cell".into(),
                CELL.into(),
            ],
        )?;
        let remote = RemoteOptions {
            timeout: Duration::from_secs(5),
            zenoh: ikd_client::zenoh::Config::from_json5(&peer("connect", ""))
                .map_err(|e| anyhow::anyhow!("the bench's Zenoh configuration: {e}"))?,
        };
        let request = rest_request(robot)?;
        let local = served.client_options();
        let mut rows = vec![
            back_to_back(
                "zenoh (loopback)",
                Client::connect_remote(&format!("{CELL}/r0"), &remote)?,
                &request,
                options.steps,
            )?,
            back_to_back(
                "iceoryx2 (local)",
                Client::connect("r0", local.clone())?,
                &request,
                options.steps,
            )?,
        ];
        for &clients in &options.clients {
            progress(format!("remote: {clients} remote clients flat out"));
            rows.push(throughput(&remote, clients, &request, options.duration)?);
        }
        progress("remote: a local 1 kHz client, alone and beside a remote client");
        for beside in [false, true] {
            rows.push(exposure(&local, &remote, &request, options, beside)?);
        }
        Ok(rows)
    }

    /// A valid request: every joint in the middle of its range, no motion asked.
    fn rest_request(robot: &Robot) -> anyhow::Result<StepRequest> {
        let solver = robot.solver();
        let middle = solver.limits().middle();
        Ok(step_request(
            &middle[..solver.joints()],
            &vec![0.0; solver.rows()],
        )?)
    }

    /// Steps `count` times, or for `duration`, after a warm-up, one step per `period` if
    /// given; the round trips and solves in ns, and the errors.
    fn step_loop(
        client: &mut Client,
        request: &StepRequest,
        count: usize,
        duration: Option<Duration>,
        period: Option<Duration>,
    ) -> (Vec<u64>, Vec<u64>, u64) {
        let (mut rtt, mut solve, mut errors) = (Vec::new(), Vec::new(), 0);
        for _ in 0..count.min(50) {
            let _ = client.step(request);
        }
        let start = Instant::now();
        let until = duration.map(|d| start + d);
        let mut tick = start;
        while rtt.len() + (errors as usize) < count && until.is_none_or(|u| Instant::now() < u) {
            if let Some(period) = period {
                tick += period;
                if let Some(wait) = tick.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait);
                }
            }
            let sent = Instant::now();
            match client.step(request) {
                Ok(response) => {
                    rtt.push(sent.elapsed().as_nanos() as u64);
                    solve.push(response.solve_ns);
                }
                Err(_) => errors += 1,
            }
        }
        (rtt, solve, errors)
    }

    fn row(
        transport: &str,
        pacing: &str,
        (clients, beside): (usize, &str),
        samples: (Vec<u64>, Vec<u64>, u64),
        elapsed: Duration,
    ) -> RemoteRow {
        let (mut rtt, mut solve, errors) = samples;
        RemoteRow {
            transport: transport.into(),
            pacing: pacing.into(),
            clients,
            beside: beside.into(),
            steps_per_s: rtt.len() as f64 / elapsed.as_secs_f64().max(1e-9),
            rtt: Summary::of(&mut rtt),
            solve: Summary::of(&mut solve),
            errors,
        }
    }

    fn back_to_back(
        transport: &str,
        mut client: Client,
        request: &StepRequest,
        steps: usize,
    ) -> anyhow::Result<RemoteRow> {
        progress(format!(
            "remote: {transport}, {steps} round trips back to back"
        ));
        let start = Instant::now();
        let samples = step_loop(&mut client, request, steps, None, None);
        Ok(row(
            transport,
            "back-to-back",
            (1, "alone"),
            samples,
            start.elapsed(),
        ))
    }

    /// `clients` remote clients, each on its own instance, flat out for `duration`.
    fn throughput(
        remote: &RemoteOptions,
        clients: usize,
        request: &StepRequest,
        duration: Duration,
    ) -> anyhow::Result<RemoteRow> {
        // Every client connected before any steps: the run starts at the barrier.
        let ready = std::sync::Barrier::new(clients);
        let outcomes = std::thread::scope(|scope| {
            let threads: Vec<_> = (0..clients)
                .map(|i| {
                    let ready = &ready;
                    scope.spawn(move || {
                        let connected = Client::connect_remote(&format!("{CELL}/r{i}"), remote);
                        ready.wait();
                        Ok::<_, anyhow::Error>(step_loop(
                            &mut connected?,
                            request,
                            usize::MAX,
                            Some(duration),
                            None,
                        ))
                    })
                })
                .collect();
            threads
                .into_iter()
                .map(|t| t.join().expect("a remote client thread"))
                .collect::<anyhow::Result<Vec<_>>>()
        })?;
        let mut pooled = (Vec::new(), Vec::new(), 0);
        for (rtt, solve, errors) in outcomes {
            pooled.0.extend(rtt);
            pooled.1.extend(solve);
            pooled.2 += errors;
        }
        Ok(row(
            "zenoh (loopback)",
            "flat out",
            (clients, "alone"),
            pooled,
            duration,
        ))
    }

    /// The local client at the rate, alone or beside a remote client stepping r1 flat out.
    fn exposure(
        local: &ClientOptions,
        remote: &RemoteOptions,
        request: &StepRequest,
        options: &Options,
        beside: bool,
    ) -> anyhow::Result<RemoteRow> {
        let period = Duration::from_secs_f64(1.0 / options.rate_hz);
        let steps = (options.duration.as_secs_f64() * options.rate_hz) as usize;
        let stop = AtomicBool::new(false);
        let mut client = Client::connect("r0", local.clone()).context("the local client")?;
        let samples = std::thread::scope(|scope| {
            let load = beside.then(|| {
                let stop = &stop;
                scope.spawn(move || -> anyhow::Result<()> {
                    let mut client = Client::connect_remote(&format!("{CELL}/r1"), remote)?;
                    while !stop.load(Ordering::Relaxed) {
                        let _ = client.step(request);
                    }
                    Ok(())
                })
            });
            if beside {
                // The remote client connected and stepping before the timed run.
                std::thread::sleep(Duration::from_millis(300));
            }
            let start = Instant::now();
            let samples = step_loop(&mut client, request, steps, None, Some(period));
            let elapsed = start.elapsed();
            stop.store(true, Ordering::Relaxed);
            if let Some(load) = load {
                load.join().expect("the remote load thread")?;
            }
            Ok::<_, anyhow::Error>((samples, elapsed))
        })?;
        let beside = if beside {
            "a remote client flat out"
        } else {
            "alone"
        };
        let pacing = format!("{} Hz", options.rate_hz);
        Ok(row(
            "iceoryx2 (local)",
            &pacing,
            (1, beside),
            samples.0,
            samples.1,
        ))
    }
}
