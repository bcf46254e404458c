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
    client (an `ikd ping --zenoh` process at nice 19, standing for another machine) steps r1 \
    flat out. Zenoh's own floor: two sessions of the bench process over tcp/127.0.0.1, a \
    queryable answering step-sized payloads from a thread through Zenoh's FIFO channel, \
    queried back to back (no ikd between). Last, a second server and client with Zenoh's \
    low-latency transport (transport.unicast.lowlatency, QoS off), back to back";

#[derive(Debug, Clone, Serialize)]
pub struct RemoteRow {
    /// `zenoh (loopback)`, `zenoh echo (loopback, no ikd)`, `zenoh (loopback, lowlatency)`
    /// or `iceoryx2 (local)`.
    pub transport: String,
    /// `back-to-back`, `flat out` (throughput) or `1 kHz`.
    pub pacing: String,
    pub clients: usize,
    /// What else ran: `alone` or `a remote client flat out`.
    pub beside: String,
    /// The server's placement: `shared` (the scheduler's), or `rt-pinned` (SCHED_FIFO on a
    /// CPU of its own) for the second pair of exposure rows, where the machine allows it.
    pub placement: String,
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
    use crate::placement::{Placement, CLIENT_PRIORITY};
    use crate::process::Guarded;
    use crate::served::{Answer, Polling, Served};
    use anyhow::Context;
    use ikd_client::{step_request, Client, ClientOptions, RemoteOptions};
    use ikd_wire::StepRequest;
    use std::time::Instant;

    /// The cell name of the bench's server.
    const CELL: &str = "bench";

    pub fn run(
        launcher: &Launcher,
        robot: &Robot,
        options: &Options,
    ) -> anyhow::Result<Vec<RemoteRow>> {
        let instances = options.clients.iter().copied().max().unwrap_or(1).max(2);
        progress(format!("remote: zenoh loopback, {instances} instances"));
        let (served, remote) = serve(launcher, robot, instances, "remote", Placement::Shared, "")?;
        let (remote, remote_config) = (&remote.options, &remote.config_file);
        let request = rest_request(robot)?;
        let local = served.client_options();
        let mut rows = vec![
            back_to_back(
                "zenoh (loopback)",
                Client::connect_remote(&format!("{CELL}/r0"), remote)?,
                &request,
                options.steps,
            )?,
            zenoh_echo(options.steps)?,
            back_to_back(
                "iceoryx2 (local)",
                Client::connect("r0", local.clone())?,
                &request,
                options.steps,
            )?,
        ];
        for &clients in &options.clients {
            progress(format!("remote: {clients} remote clients flat out"));
            rows.push(throughput(remote, clients, &request, options.duration)?);
        }
        progress("remote: a local 1 kHz client, alone and beside a remote client");
        for beside in [false, true] {
            let load = (launcher, remote_config.as_path());
            let local = (local.clone(), None);
            rows.push(exposure(&local, beside.then_some(load), &request, options)?);
        }
        drop(served);
        // The same under real-time scheduling, where a deployment that must not feel remote
        // clients puts its serving thread; skipped (with the reason) where it is not allowed.
        match Placement::realtime() {
            Ok(realtime) => {
                progress("remote: the same, the server under SCHED_FIFO on a CPU of its own");
                let (served, remote) = serve(launcher, robot, 2, "remote-rt", realtime, "")?;
                // The local client as the many-robot section's real-time clients run.
                let Placement::Realtime { client_cpu, .. } = realtime else {
                    anyhow::bail!("Placement::realtime gave {}", realtime.label());
                };
                let client = ikd_service::Realtime {
                    priority: Some(CLIENT_PRIORITY),
                    cpu: Some(client_cpu),
                    lock_memory: false,
                };
                for beside in [false, true] {
                    let load = (launcher, remote.config_file.as_path());
                    let local = (served.client_options(), Some(client));
                    let mut row = exposure(&local, beside.then_some(load), &request, options)?;
                    row.placement = realtime.label().into();
                    rows.push(row);
                }
            }
            Err(why) => progress(format!("remote: real-time rows skipped: {why}")),
        }
        // Zenoh's low-latency transport (no batching, no QoS), which both ends must enable.
        let (_served, low_latency) = serve(
            launcher,
            robot,
            1,
            "remote-lowlatency",
            Placement::Shared,
            LOW_LATENCY,
        )?;
        rows.push(back_to_back(
            "zenoh (loopback, lowlatency)",
            Client::connect_remote(&format!("{CELL}/r0"), &low_latency.options)?,
            &request,
            options.steps,
        )?);
        Ok(rows)
    }

    /// Zenoh's own query round trip in the same run, the floor of the remote step: two
    /// sessions of the bench process over tcp/127.0.0.1 (as the server's and a client's are),
    /// a queryable answered from a thread of its own through Zenoh's FIFO channel (as the
    /// bridge answers), request and answer payloads of the wire's step sizes, queried back to
    /// back as `Client::step` queries. No ikd between query and answer.
    fn zenoh_echo(steps: usize) -> anyhow::Result<RemoteRow> {
        use zenoh::query::{ConsolidationMode, QueryTarget};
        use zenoh::Wait;
        const TRANSPORT: &str = "zenoh echo (loopback, no ikd)";
        progress(format!(
            "remote: {TRANSPORT}, {steps} round trips back to back"
        ));
        let port = std::net::TcpListener::bind("127.0.0.1:0")?
            .local_addr()?
            .port();
        let config = |side: &str| {
            zenoh::Config::from_json5(&peer_config(side, port, ""))
                .map_err(|e| anyhow::anyhow!("the echo's Zenoh configuration: {e}"))
        };
        let zenoh_error = |what: &str| {
            let what = what.to_string();
            move |e: zenoh::Error| anyhow::anyhow!("{what}: {e}")
        };
        let server = zenoh::open(config("listen")?)
            .wait()
            .map_err(zenoh_error("opening the echo's session"))?;
        let queryable = server
            .declare_queryable("ikd-bench/echo")
            .wait()
            .map_err(zenoh_error("declaring the echo"))?;
        let answer = vec![0u8; std::mem::size_of::<ikd_wire::StepResponse>()];
        let echo = std::thread::spawn(move || {
            while let Ok(query) = queryable.recv() {
                let _ = query.reply(query.key_expr().clone(), answer.clone()).wait();
            }
        });
        let client = zenoh::open(config("connect")?)
            .wait()
            .map_err(zenoh_error("opening the echo client's session"))?;
        let querier = client
            .declare_querier("ikd-bench/echo")
            .target(QueryTarget::BestMatching)
            .consolidation(ConsolidationMode::None)
            .timeout(Duration::from_secs(5))
            .wait()
            .map_err(zenoh_error("declaring the echo's querier"))?;
        let request = vec![0u8; std::mem::size_of::<ikd_wire::StepRequest>()];
        let query = || -> bool {
            let Ok(replies) = querier.get().payload(request.clone()).wait() else {
                return false;
            };
            matches!(
                replies.recv_timeout(Duration::from_secs(5)),
                Ok(Some(reply)) if reply.result().is_ok()
            )
        };
        // Until the two sessions have met, then the warm-up.
        let met = Instant::now() + Duration::from_secs(5);
        while !query() && Instant::now() < met {}
        for _ in 0..steps.min(50) {
            query();
        }
        let (mut rtt, mut errors) = (Vec::with_capacity(steps), 0u64);
        let start = Instant::now();
        while rtt.len() + (errors as usize) < steps {
            let sent = Instant::now();
            match query() {
                true => rtt.push(sent.elapsed().as_nanos() as u64),
                false => errors += 1,
            }
        }
        let elapsed = start.elapsed();
        drop((querier, client, server));
        let _ = echo.join();
        Ok(row(
            TRANSPORT,
            "back-to-back",
            (1, "alone"),
            (rtt, Vec::new(), errors),
            elapsed,
        ))
    }

    /// The `transport` section of Zenoh's low-latency mode.
    const LOW_LATENCY: &str =
        "transport: { unicast: { lowlatency: true, qos: { enabled: false } } },";

    /// `ikd serve --zenoh` with `count` instances, its Zenoh peer listening on a free loopback
    /// port with the configuration `extra` adds; and the options of a client connecting to it.
    fn serve(
        launcher: &Launcher,
        robot: &Robot,
        count: usize,
        label: &str,
        placement: Placement,
        extra: &str,
    ) -> anyhow::Result<(Served, Remote)> {
        let port = std::net::TcpListener::bind("127.0.0.1:0")?
            .local_addr()?
            .port();
        let peer = |side: &str| peer_config(side, port, extra);
        let server_config = launcher.work_dir.join(format!("{label}.json5"));
        std::fs::write(&server_config, peer("listen"))?;
        let served = Served::start_with(
            launcher,
            label,
            robot,
            count,
            (Polling::DEFAULT, placement),
            Answer::Solve,
            &[
                "--zenoh".into(),
                "--zenoh-config".into(),
                server_config.into(),
                "--zenoh-cell".into(),
                CELL.into(),
            ],
        )?;
        let client_config = launcher.work_dir.join(format!("{label}-client.json5"));
        std::fs::write(&client_config, peer("connect"))?;
        let options = RemoteOptions::new(Duration::from_secs(5), Some(&client_config))?;
        Ok((
            served,
            Remote {
                options,
                config_file: client_config,
            },
        ))
    }

    /// The configuration of a Zenoh peer on loopback that `side`s ("listen" or "connect")
    /// `port`, multicast scouting off, with the settings `extra` adds.
    fn peer_config(side: &str, port: u16, extra: &str) -> String {
        format!(
            "{{ mode: \"peer\", {side}: {{ endpoints: [\"tcp/127.0.0.1:{port}\"] }}, {extra} \
             scouting: {{ multicast: {{ enabled: false }} }} }}"
        )
    }

    /// How the bench's remote clients reach a server: in process, or as an `ikd` process.
    struct Remote {
        options: RemoteOptions,
        config_file: std::path::PathBuf,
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
            placement: Placement::Shared.label().into(),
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
    /// The remote client is an `ikd ping --zenoh` process at nice 19: it stands for another
    /// machine, so its own CPU (on this one, the same two cores) is taken only where the
    /// server leaves it; what the rows compare is what the bridge costs the server.
    fn exposure(
        (local, realtime): &(ClientOptions, Option<ikd_service::Realtime>),
        load: Option<(&Launcher, &std::path::Path)>,
        request: &StepRequest,
        options: &Options,
    ) -> anyhow::Result<RemoteRow> {
        let period = Duration::from_secs_f64(1.0 / options.rate_hz);
        let steps = (options.duration.as_secs_f64() * options.rate_hz) as usize;
        let _load = load
            .map(|(launcher, config)| {
                let mut command = std::process::Command::new("nice");
                command
                    .args(["-n", "19"])
                    .arg(&launcher.exe)
                    .args(["ping", &format!("{CELL}/r1"), "--zenoh", "--zenoh-config"])
                    .arg(config)
                    .args(["--count", "1000000000", "--warmup", "0"]);
                let log = launcher.work_dir.join("remote-load.log");
                let process = Guarded::spawn("the remote load client", command, &log)?;
                // Connected and stepping before the timed run.
                std::thread::sleep(Duration::from_millis(500));
                Ok::<_, anyhow::Error>(process)
            })
            .transpose()?;
        // A thread of its own, which the real-time rows schedule as their clients.
        let (samples, elapsed) = std::thread::scope(|scope| {
            scope
                .spawn(|| -> anyhow::Result<_> {
                    if let Some(realtime) = realtime {
                        realtime.apply()?;
                    }
                    let mut client =
                        Client::connect("r0", local.clone()).context("the local client")?;
                    let start = Instant::now();
                    let samples = step_loop(&mut client, request, steps, None, Some(period));
                    Ok((samples, start.elapsed()))
                })
                .join()
                .expect("the local client thread")
        })?;
        let beside = match load {
            Some(_) => "a remote client flat out",
            None => "alone",
        };
        let pacing = format!("{} Hz", options.rate_hz);
        Ok(row(
            "iceoryx2 (local)",
            &pacing,
            (1, beside),
            samples,
            elapsed,
        ))
    }
}
