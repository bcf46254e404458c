//! A server process (`ikd serve`) and client processes (`ikd bench --client-role`) in a
//! private iceoryx2 namespace, so a benchmark never sees, or disturbs, any other ikd on the
//! machine. Every process is guarded (killed when dropped) and every wait is bounded.

use crate::client_role::{Job, Outcome, Wait};
use crate::interrupt;
use crate::placement::Placement;
use crate::process::Guarded;
use anyhow::Context;
use ikd_client::{ClientOptions, Namespace};
use ikd_profile::{Robot, RobotSource};
use ikd_service::ServeConfig;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Longest wait for a server to serve all its instances.
const SERVER_READY: Duration = Duration::from_secs(30);
/// Slack on a client's run beyond its duration (start-up, warm-up, writing its outcome).
const CLIENT_SLACK: Duration = Duration::from_secs(60);

/// What starts the processes and where their files go.
#[derive(Debug, Clone)]
pub struct Launcher {
    /// The `ikd` executable.
    pub exe: PathBuf,
    pub robots_dir: PathBuf,
    /// Folder for the children's logs and outcome files.
    pub work_dir: PathBuf,
}

/// The file `ikd serve --instance NAME=FILE` and the clients load the robot from.
pub fn robot_file(robot: &Robot) -> PathBuf {
    match robot.source() {
        RobotSource::Profile(path) | RobotSource::Urdf(path) => path.clone(),
    }
}

/// How the server polls for requests: `ikd serve --spin-us` and `--anticipate-us`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Polling {
    /// Poll window after a request (µs).
    pub spin_us: u64,
    /// Anticipation lead for periodic clients (µs; 0: none).
    pub anticipate_us: u64,
}

impl Polling {
    /// `ikd serve`'s defaults.
    pub const DEFAULT: Polling = Polling {
        spin_us: ServeConfig::DEFAULT_SPIN.as_micros() as u64,
        anticipate_us: ServeConfig::DEFAULT_ANTICIPATE.as_micros() as u64,
    };

    /// Short windows for a SCHED_FIFO server: at 64 instances × 1 kHz the defaults' windows
    /// overlap and the server polls all the time (≈ 95 % of a core), which the kernel throttles
    /// in a real-time task; these keep it at ≈ 75–85 % (the best of the settings measured at 64
    /// instances, docs/bench/2026-12-15-xeon-2vcpu/results.md).
    pub const REALTIME: Polling = Polling {
        spin_us: 5,
        anticipate_us: 5,
    };
}

/// A running server and the namespace it lives in (removed after the server is killed).
pub struct Served {
    // Field order matters: the server is killed before its namespace's files are removed.
    server: Guarded,
    namespace: Namespace,
    instances: Vec<String>,
    robot: PathBuf,
    launcher: Launcher,
    label: String,
    placement: Placement,
}

fn unix_ns() -> u128 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos())
}

/// What the server does with a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Answer {
    /// Solves it: ikd.
    Solve,
    /// Answers ok without solving (`ikd serve --echo`): the baseline of the transport, the
    /// serving loop and the machine, measured with the same clients and pacing.
    Echo,
}

impl Answer {
    pub fn label(self) -> &'static str {
        match self {
            Answer::Solve => "ikd",
            Answer::Echo => "echo",
        }
    }
}

impl Served {
    /// Starts `ikd serve` with `count` instances of `robot` (named r0, r1, …) that polls as
    /// `polling` says, placed (with its future clients) as `placement` says, and waits until
    /// every instance answers.
    pub fn start(
        launcher: &Launcher,
        label: &str,
        robot: &Robot,
        count: usize,
        polling: Polling,
        placement: Placement,
    ) -> anyhow::Result<Self> {
        Self::start_answering(
            launcher,
            label,
            robot,
            count,
            (polling, placement),
            Answer::Solve,
        )
    }

    /// [`Served::start`] with the server answering as `answer` says.
    pub fn start_answering(
        launcher: &Launcher,
        label: &str,
        robot: &Robot,
        count: usize,
        setup: (Polling, Placement),
        answer: Answer,
    ) -> anyhow::Result<Self> {
        Self::start_with(launcher, label, robot, count, setup, answer, &[])
    }

    /// [`Served::start_answering`] with further `ikd serve` options.
    pub fn start_with(
        launcher: &Launcher,
        label: &str,
        robot: &Robot,
        count: usize,
        (polling, placement): (Polling, Placement),
        answer: Answer,
        options: &[std::ffi::OsString],
    ) -> anyhow::Result<Self> {
        let namespace = Namespace::unique_without_scans("ikdbench")
            .context("creating an iceoryx2 namespace")?;
        let instances: Vec<String> = (0..count).map(|i| format!("r{i}")).collect();
        let file = robot_file(robot);
        let mut command = placement.server(&launcher.exe);
        command
            .arg("serve")
            .args(placement.server_options())
            .arg("--spin-us")
            .arg(polling.spin_us.to_string())
            .arg("--anticipate-us")
            .arg(polling.anticipate_us.to_string());
        command.arg("--iceoryx-config").arg(namespace.config_file());
        if answer == Answer::Echo {
            command.arg("--echo");
        }
        command.args(options);
        command.arg("--robots").arg(&launcher.robots_dir);
        for name in &instances {
            command
                .arg("--instance")
                .arg(format!("{name}={}", file.display()));
        }
        let log = launcher.work_dir.join(format!("server-{label}.log"));
        let server = Guarded::spawn(format!("server '{label}'"), command, &log)?;
        let mut served = Self {
            server,
            namespace,
            instances,
            robot: file,
            launcher: launcher.clone(),
            label: label.to_string(),
            placement,
        };
        served.wait_ready()?;
        Ok(served)
    }

    /// Waits until discovery lists every instance: the server opens the discovery service
    /// after every instance's endpoints, so one answer naming them all means all are served
    /// (one round trip, instead of attaching to each of up to 64 instances in turn).
    fn wait_ready(&mut self) -> anyhow::Result<()> {
        let options = self.client_options();
        let deadline = Instant::now() + SERVER_READY;
        loop {
            self.server.check_running()?;
            let listed = ikd_client::list_instances(&options);
            let missing = match &listed {
                Ok(found) => self
                    .instances
                    .iter()
                    .find(|name| !found.iter().any(|d| &d.name == *name))
                    .map(|name| format!("'{name}' is not listed")),
                Err(e) => Some(e.to_string()),
            };
            let Some(why) = missing else {
                return Ok(());
            };
            if Instant::now() >= deadline {
                anyhow::bail!(
                    "{} never served all its instances: {why}; {}",
                    self.server.name(),
                    self.server.log_tail()
                );
            }
            interrupt::sleep(Duration::from_millis(20))?;
        }
    }

    pub fn pid(&self) -> u32 {
        self.server.pid()
    }

    pub fn instances(&self) -> &[String] {
        &self.instances
    }

    /// Options for a client of this server (its namespace).
    pub fn client_options(&self) -> ClientOptions {
        ClientOptions {
            iceoryx: Some(self.namespace.config().clone()),
            ..ClientOptions::default()
        }
    }

    /// The iceoryx2 config file of the server's namespace, which clients must use.
    pub fn config_file(&self) -> &Path {
        self.namespace.config_file()
    }

    /// Runs one client process per entry of `groups` (the instances each steps), all starting
    /// their timed run together `start_in` from now; `on_start` runs at that moment (to open
    /// a CPU window). With staggered ticks, the n instances of the groups, taken group after
    /// group, tick at 0, 1/n, 2/n, … of each period. Returns each client's outcome.
    pub fn run_clients(
        &self,
        groups: &[Vec<String>],
        plan: &ClientPlan,
        on_start: impl FnOnce() -> anyhow::Result<()>,
    ) -> anyhow::Result<Vec<Outcome>> {
        let start_unix_ns = unix_ns() + plan.start_in.as_nanos();
        // Staggered slots are dealt out client by client: each process's instances tick in
        // consecutive slots, so a process wakes once per period for its run of steps instead
        // of once per step (64 000 process wake-ups a second on one vCPU saturate it, and the
        // clients' own scheduling delays would then be measured as round trips). The server
        // sees the same evenly spread arrivals either way.
        let slots: Vec<&String> = groups.iter().flatten().collect();
        let phase_ns = |name: &String| match (plan.ticks, plan.rate_hz) {
            (Ticks::Staggered, Some(hz)) => {
                let slot = slots.iter().position(|n| *n == name).unwrap_or(0);
                (1e9 / hz * slot as f64 / slots.len() as f64) as u64
            }
            _ => 0,
        };
        let mut children = Vec::with_capacity(groups.len());
        let mut outputs = Vec::with_capacity(groups.len());
        for (i, instances) in groups.iter().enumerate() {
            let output = self
                .launcher
                .work_dir
                .join(format!("client-{}-{i}.json", self.label));
            let job = Job {
                iceoryx_config: self.namespace.config_file().to_path_buf(),
                robots_dir: self.launcher.robots_dir.clone(),
                robot: self.robot.display().to_string(),
                instances: instances.clone(),
                phases_ns: instances.iter().map(phase_ns).collect(),
                wait: plan.wait,
                rate_hz: plan.rate_hz,
                warmup_steps: plan.warmup_steps,
                start_unix_ns,
                duration_ms: u64::try_from(plan.duration.as_millis()).unwrap_or(u64::MAX),
                max_steps: plan.max_steps,
                timeout_ms: 1_000,
                output: output.clone(),
            };
            let mut command = self.placement.client(&self.launcher.exe);
            command
                .arg("bench")
                .arg("--client-role")
                .arg(serde_json::to_string(&job)?);
            let log = self
                .launcher
                .work_dir
                .join(format!("client-{}-{i}.log", self.label));
            children.push(Guarded::spawn(
                format!("client {i} of '{}'", self.label),
                command,
                &log,
            )?);
            outputs.push(output);
        }
        interrupt::sleep(plan.start_in)?;
        on_start()?;
        let limit = plan.duration + plan.start_in + CLIENT_SLACK;
        for child in children {
            child.finish(limit)?;
        }
        outputs
            .iter()
            .map(|path| {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("reading {}", path.display()))?;
                // Raw samples, already in the results once parsed: only the logs stay.
                let _ = std::fs::remove_file(path);
                serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
            })
            .collect()
    }
}

/// When the instances of a paced run tick within each period.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Ticks {
    /// Evenly spread over the period, as independent controllers are: the n instances at
    /// 0, 1/n, 2/n, … of the period, each client process's instances in consecutive slots.
    Staggered,
    /// Every instance at the start of each period: all requests arrive in one burst.
    Aligned,
}

impl Ticks {
    pub fn label(self) -> &'static str {
        match self {
            Ticks::Staggered => "staggered",
            Ticks::Aligned => "aligned",
        }
    }
}

/// How the clients of one run behave.
#[derive(Debug, Clone)]
pub struct ClientPlan {
    pub wait: Wait,
    pub rate_hz: Option<f64>,
    /// Phases of the instances' ticks (paced runs only).
    pub ticks: Ticks,
    pub warmup_steps: usize,
    pub duration: Duration,
    pub max_steps: Option<usize>,
    /// Time for the clients to start, connect and warm up before the timed run.
    pub start_in: Duration,
}

/// `instances` split into `clients` groups of (nearly) equal size, round robin.
pub fn split(instances: &[String], clients: usize) -> Vec<Vec<String>> {
    let mut groups = vec![Vec::new(); clients.clamp(1, instances.len().max(1))];
    let n = groups.len();
    for (i, name) in instances.iter().enumerate() {
        groups[i % n].push(name.clone());
    }
    groups
}

/// Where the launcher's files go, created if needed.
pub fn work_dir(out_dir: &Path) -> anyhow::Result<PathBuf> {
    let dir = out_dir.join("processes");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    Ok(dir)
}

#[cfg(test)]
mod tests {
    use super::{split, Polling};

    /// The recorded method texts restate `ikd serve`'s default polling in words: they must
    /// still say what the server does.
    #[test]
    fn the_method_texts_state_the_default_polling() {
        let Polling {
            spin_us,
            anticipate_us,
        } = Polling::DEFAULT;
        let multi =
            format!("default polling: {spin_us} us poll window, {anticipate_us} us anticipation");
        assert!(crate::multi::METHOD.contains(&multi), "{multi}");
        for ipc in [
            format!("server polls {spin_us} us after a request"),
            format!("sleeps until {anticipate_us} us before the next is due"),
            format!("polls for it until {anticipate_us} us after"),
        ] {
            assert!(crate::ipc::METHOD.contains(&ipc), "{ipc}");
        }
    }

    #[test]
    fn split_shares_instances_round_robin() {
        let names: Vec<String> = (0..5).map(|i| format!("r{i}")).collect();
        let groups = split(&names, 2);
        assert_eq!(groups, [vec!["r0", "r2", "r4"], vec!["r1", "r3"]]);
        assert_eq!(split(&names[..1], 8).len(), 1);
    }
}
