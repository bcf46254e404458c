//! `ikd serve`: serves robot instances over iceoryx2 until SIGINT/SIGTERM.
use crate::Global;
use anyhow::{bail, Context};
use ikd_model::ChainSpec;
use ikd_profile::Robot;
use ikd_service::{InstanceSpec, Limits, PoseConfig, Realtime, ServeConfig};
use std::collections::HashMap;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

#[derive(clap::Args)]
pub struct Args {
    /// An instance to serve, `NAME=PROFILE` (repeatable; several names may share a profile).
    /// Default: one instance per profile under --robots, named as the profile.
    #[arg(long = "instance", value_name = "NAME=PROFILE")]
    instances: Vec<String>,
    /// Keep polling an instance this long (µs) after its last request before sleeping; 0
    /// sleeps at once. Instances anticipated as periodic (--anticipate-us) are not polled after
    /// their requests, but before the next one.
    #[arg(long, default_value_t = ServeConfig::DEFAULT_SPIN.as_micros() as u64)]
    spin_us: u64,
    /// Anticipate periodic clients: once an instance's requests keep coming a steady period
    /// apart (at least 4× this), sleep until this long (µs) before the next is due and poll
    /// for it until this long after, instead of waking when it arrives; 0 turns it off.
    #[arg(long, default_value_t = ServeConfig::DEFAULT_ANTICIPATE.as_micros() as u64)]
    anticipate_us: u64,
    /// Period (s) of the per-instance latency summary log line.
    #[arg(long, default_value_t = ServeConfig::DEFAULT_SUMMARY_INTERVAL.as_secs_f64())]
    summary_secs: f64,
    /// Period (ms) of the cleanup of dead clients' resources.
    #[arg(long, default_value_t = ServeConfig::DEFAULT_CLEANUP_INTERVAL.as_millis() as u64)]
    cleanup_ms: u64,
    /// Period (ms) of the sweep that polls every instance whatever the notifications said (it
    /// answers a request whose wake-up was lost, or a client that never notifies).
    #[arg(long, default_value_t = ServeConfig::DEFAULT_SWEEP_INTERVAL.as_millis() as u64)]
    sweep_ms: u64,
    /// Clients each instance serves at once (its attach service allows a quarter more client
    /// ports, at least 4, so that one more client is told too_many_clients).
    #[arg(long, default_value_t = Limits::default().max_clients)]
    max_clients: usize,
    /// Threads that solve pose requests (`ikd/<instance>/pose`), at the lowest priority
    /// (nice 19), beside the serving thread: at most this many cores go to pose solves.
    #[arg(long, value_name = "N", default_value_t = PoseConfig::DEFAULT_WORKERS as u16,
          value_parser = clap::value_parser!(u16).range(1..=256))]
    pose_workers: u16,
    /// Pose requests that may wait for a worker; a request beyond is answered busy.
    #[arg(long, value_name = "N", default_value_t = PoseConfig::DEFAULT_QUEUE as u16,
          value_parser = clap::value_parser!(u16).range(1..))]
    pose_queue: u16,
    /// The longest time budget (ms) of one pose solve; a request asking for more gets this.
    #[arg(long, value_name = "MS",
          default_value_t = PoseConfig::DEFAULT_MAX_TIMEOUT.as_millis() as u64,
          value_parser = clap::value_parser!(u64).range(1..=60_000))]
    pose_max_ms: u64,
    /// iceoryx2 config file (its root path and prefix select the namespace clients must use;
    /// default: $IKD_ICEORYX_CONFIG, else iceoryx2's own lookup).
    #[arg(long, value_name = "FILE")]
    iceoryx_config: Option<PathBuf>,
    #[command(flatten)]
    realtime: RealtimeArgs,
    #[command(flatten)]
    remote: RemoteArgs,
    /// Answer every step with status ok and zero results, without solving: the benchmark's
    /// baseline of what the transport and the machine cost (`ikd bench`).
    #[arg(long, hide = true)]
    echo: bool,
}

/// Serving the instances to remote clients over Zenoh as well (docs/remote.md).
#[derive(clap::Args)]
struct RemoteArgs {
    /// Serve every instance over Zenoh too, as `ikd/<cell>/<instance>/{step,ik,describe}`,
    /// through a bridge on threads of its own (a local client of this server: the serving
    /// thread never sees Zenoh).
    #[arg(long)]
    zenoh: bool,
    /// Zenoh configuration file: listen and connect endpoints, mode, scouting, TLS, access
    /// control (default: $ZENOH_CONFIG, else Zenoh's default: peer mode, multicast scouting).
    #[arg(long, value_name = "FILE", requires = "zenoh")]
    zenoh_config: Option<PathBuf>,
    /// The cell remote clients address these instances by (default: the host name).
    #[arg(long, value_name = "NAME", requires = "zenoh")]
    zenoh_cell: Option<String>,
}

/// Real-time scheduling of the serving thread, applied before anything is served.
#[derive(clap::Args)]
struct RealtimeArgs {
    /// Serve under SCHED_FIFO at this priority (1..=99; needs root, CAP_SYS_NICE or an rtprio
    /// limit). Keep --spin-us and --anticipate-us short then: the kernel throttles a real-time
    /// thread that runs more than 95 % of each second (sched_rt_runtime_us).
    #[arg(long, value_name = "N", allow_negative_numbers = true,
          value_parser = clap::value_parser!(u8).range(1..=99))]
    rt_priority: Option<u8>,
    /// Pin the serving thread to this CPU (one the process may run on).
    #[arg(long, value_name = "CPU", allow_negative_numbers = true,
          value_parser = clap::value_parser!(u16).range(0..))]
    cpu: Option<u16>,
    /// Lock the server's memory in RAM (mlockall of current and future pages).
    #[arg(long)]
    lock_memory: bool,
}

impl RealtimeArgs {
    fn settings(&self) -> Realtime {
        Realtime {
            priority: self.rt_priority,
            cpu: self.cpu.map(usize::from),
            lock_memory: self.lock_memory,
        }
    }
}

/// `NAME=PROFILE` pairs, or every profile under its own name.
fn instance_pairs(args: &Args, global: &Global) -> anyhow::Result<Vec<(String, String)>> {
    if args.instances.is_empty() {
        let dir = global.robots_dir();
        let names = ikd_profile::discover(&dir)?;
        if names.is_empty() {
            bail!(
                "no robot profiles under {}; name instances with --instance NAME=PROFILE",
                dir.display()
            );
        }
        return Ok(names.into_iter().map(|n| (n.clone(), n)).collect());
    }
    args.instances
        .iter()
        .map(|text| match text.split_once('=') {
            Some((name, profile)) if !name.is_empty() && !profile.is_empty() => {
                Ok((name.to_string(), profile.to_string()))
            }
            _ => bail!("--instance '{text}' is not NAME=PROFILE"),
        })
        .collect()
}

/// The instances, each profile loaded once however many instances share it.
fn instance_specs(
    pairs: Vec<(String, String)>,
    global: &Global,
) -> anyhow::Result<Vec<InstanceSpec>> {
    let mut robots: HashMap<String, Arc<Robot>> = HashMap::new();
    pairs
        .into_iter()
        .map(|(name, profile)| {
            let robot = match robots.get(&profile) {
                Some(robot) => Arc::clone(robot),
                None => {
                    let robot =
                        Robot::resolve(&profile, &global.robots_dir(), &ChainSpec::default())
                            .with_context(|| format!("instance '{name}'"))?;
                    for warning in robot.chain().warnings() {
                        tracing::warn!(urdf = %robot.urdf_path().display(), "{warning}");
                    }
                    Arc::clone(robots.entry(profile).or_insert(Arc::new(robot)))
                }
            };
            Ok(InstanceSpec { name, robot })
        })
        .collect()
}

pub fn run(args: Args, global: &Global) -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(
            // Zenoh's own start-up chatter (its id, its endpoints) only at warnings.
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info,zenoh=warn")),
        )
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .init();
    if !(args.summary_secs.is_finite() && args.summary_secs > 0.0) {
        bail!("--summary-secs must be > 0");
    }
    let instances = instance_specs(instance_pairs(&args, global)?, global)?;
    let mut config = ServeConfig::new(instances);
    config.iceoryx = ikd_client::iceoryx_config(args.iceoryx_config.as_deref())?;
    config.spin = Duration::from_micros(args.spin_us);
    config.anticipate = Duration::from_micros(args.anticipate_us);
    config.summary_interval = Duration::from_secs_f64(args.summary_secs);
    config.cleanup_interval = Duration::from_millis(args.cleanup_ms.max(1));
    config.sweep_interval = Duration::from_millis(args.sweep_ms.max(1));
    config.limits.max_clients = args.max_clients;
    config.realtime = args.realtime.settings();
    config.echo = args.echo;
    config.pose = PoseConfig {
        workers: usize::from(args.pose_workers),
        queue: usize::from(args.pose_queue),
        max_timeout: Duration::from_millis(args.pose_max_ms),
    };
    let names: Vec<String> = config.instances.iter().map(|i| i.name.clone()).collect();
    let local = ikd_client::ClientOptions {
        iceoryx: config.iceoryx.clone(),
        ..Default::default()
    };
    let server = ikd_service::Server::start(config)?;
    // Stopped when this returns, after the server's loop.
    let _bridge = remote::start(&args.remote, names, local)?;
    // SIGINT/SIGTERM end the loop through iceoryx2's signal handling; no other stop here.
    let never = AtomicBool::new(false);
    server.run(&never)?;
    Ok(())
}

#[cfg(feature = "zenoh")]
mod remote {
    use super::RemoteArgs;
    use ikd_bridge::{Bridge, BridgeConfig};
    use std::time::Duration;

    /// The bridge `--zenoh` asks for, started before the server's loop (it waits for it).
    pub fn start(
        args: &RemoteArgs,
        instances: Vec<String>,
        local: ikd_client::ClientOptions,
    ) -> anyhow::Result<Option<Bridge>> {
        if !args.zenoh {
            return Ok(None);
        }
        let cell = match &args.zenoh_cell {
            Some(cell) => cell.clone(),
            None => ikd_bridge::default_cell()?,
        };
        let zenoh =
            ikd_client::RemoteOptions::new(Duration::ZERO, args.zenoh_config.as_deref())?.zenoh;
        let config = BridgeConfig {
            cell,
            instances,
            zenoh,
            local,
            startup: Duration::from_secs(10),
        };
        // Started from a thread at a lower priority, whose nice value the bridge's threads and
        // the Zenoh runtime's (spawned when its session opens) inherit: on a busy machine the
        // serving thread gets the CPU first, as it does over the control and pose threads.
        let starter = std::thread::Builder::new()
            .name("ikd-bridge-start".into())
            .spawn(move || {
                if let Err(e) = ikd_service::set_thread_nice(BRIDGE_NICE) {
                    tracing::warn!("the remote bridge runs at the server's priority: {e}");
                }
                Bridge::start(config)
            })?;
        let bridge = starter
            .join()
            .map_err(|_| anyhow::anyhow!("the remote bridge's start panicked"))??;
        Ok(Some(bridge))
    }

    /// The nice value of the bridge's threads: the control thread's.
    const BRIDGE_NICE: i32 = 10;
}

#[cfg(not(feature = "zenoh"))]
mod remote {
    use super::RemoteArgs;

    /// Without Zenoh in the build, `--zenoh` is refused with how to get it.
    pub fn start(
        args: &RemoteArgs,
        _instances: Vec<String>,
        _local: ikd_client::ClientOptions,
    ) -> anyhow::Result<Option<()>> {
        if args.zenoh {
            anyhow::bail!(crate::cmd::call::WITHOUT_ZENOH);
        }
        Ok(None)
    }
}
