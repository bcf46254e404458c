//! `ikd demo`: the whole pipeline in three processes. It starts `ikd serve` for the scenario's
//! robot in a private iceoryx2 namespace (so it neither sees nor disturbs another ikd server),
//! runs `ikd sim` against it as a separate client process, stops the service and prints the
//! case table, the published figures beside the run's (when the scenario has them) and where
//! the plots are.
use super::sim::{load_scenario, print_results, DEFAULT_SCENARIO};
use crate::Global;
use anyhow::{bail, Context};
use ikd_client::{Client, ClientOptions, Namespace, WaitStrategy, ICEORYX_CONFIG_ENV};
use ikd_hydraulic_sim::{read_summaries, REPORT_FILE};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

#[derive(clap::Args)]
pub struct Args {
    /// A built-in scenario (tr400-paper, irb2000-singularities, panda-teleop) or a scenario TOML
    /// file.
    #[arg(long, default_value = DEFAULT_SCENARIO)]
    scenario: String,
    /// Folder for the outputs (one sub-folder per case, the figures and report.md).
    #[arg(long, value_name = "DIR", default_value = "out/demo")]
    out: PathBuf,
}

/// How long the service may take to come up (a debug build on a loaded machine).
const START_TIMEOUT: Duration = Duration::from_secs(30);
/// How long it may take to shut down after SIGTERM before it is killed.
const STOP_TIMEOUT: Duration = Duration::from_secs(5);

/// `ikd` itself, with the robots folder and namespace every child must share.
fn ikd(global: &Global, ns: &Namespace) -> anyhow::Result<Command> {
    let exe = std::env::current_exe().context("locating the ikd executable")?;
    let mut cmd = Command::new(exe);
    cmd.arg("--robots")
        .arg(global.robots_dir())
        .env(ICEORYX_CONFIG_ENV, ns.config_file());
    Ok(cmd)
}

/// The `ikd serve` child. Dropping it kills the process, so that no error path leaves a
/// server running.
struct Service {
    child: Child,
    /// Its stderr, kept to explain a failure.
    log: Arc<Mutex<Vec<String>>>,
}

impl Service {
    fn start(
        global: &Global,
        ns: &Namespace,
        instance: &str,
        profile: &str,
    ) -> anyhow::Result<Self> {
        let mut child = ikd(global, ns)?
            .args(["serve", "--instance", &format!("{instance}={profile}")])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .context("starting `ikd serve`")?;
        let log = Arc::new(Mutex::new(Vec::new()));
        let sink = Arc::clone(&log);
        let stderr = child.stderr.take().expect("stderr is piped");
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                sink.lock().expect("log lock").push(line);
            }
        });
        Ok(Self { child, log })
    }

    fn log(&self) -> String {
        self.log.lock().expect("log lock").join("\n")
    }

    /// Waits until `instance` answers a connection, or the service dies, or time runs out.
    fn wait_until_serving(&mut self, ns: &Namespace, instance: &str) -> anyhow::Result<()> {
        let options = ClientOptions {
            timeout: Duration::from_millis(500),
            wait: WaitStrategy::Event,
            iceoryx: Some(ns.config().clone()),
        };
        let deadline = Instant::now() + START_TIMEOUT;
        loop {
            if let Some(status) = self.child.try_wait()? {
                bail!(
                    "`ikd serve` exited ({status}) before serving:\n{}",
                    self.log()
                );
            }
            match Client::connect(instance, options.clone()) {
                Ok(_) => return Ok(()),
                Err(e) if Instant::now() > deadline => {
                    bail!(
                        "instance '{instance}' not served within {START_TIMEOUT:?}: {e}\n{}",
                        self.log()
                    )
                }
                Err(_) => std::thread::sleep(Duration::from_millis(50)),
            }
        }
    }

    /// SIGTERM (the service's orderly stop, through kill(1)); SIGKILL if it lingers.
    fn stop(mut self) -> anyhow::Result<()> {
        let pid = self.child.id().to_string();
        let sent = Command::new("kill").args(["-TERM", &pid]).status();
        let deadline = Instant::now() + STOP_TIMEOUT;
        while sent.as_ref().is_ok_and(|s| s.success()) && Instant::now() < deadline {
            if self.child.try_wait()?.is_some() {
                return Ok(());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        self.child.kill()?;
        self.child.wait()?;
        eprintln!("ikd demo: the service did not stop on SIGTERM and was killed");
        Ok(())
    }
}

impl Drop for Service {
    fn drop(&mut self) {
        if matches!(self.child.try_wait(), Ok(None)) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Runs `ikd sim` against the instance; its progress goes straight to our stderr.
fn fly(
    global: &Global,
    ns: &Namespace,
    scenario: &Path,
    out: &Path,
    instance: &str,
) -> anyhow::Result<()> {
    let status = ikd(global, ns)?
        .arg("sim")
        .arg("--scenario")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .args(["--instance", instance])
        .stdout(Stdio::null())
        .status()
        .context("starting `ikd sim`")?;
    if !status.success() {
        bail!("`ikd sim` failed ({status})");
    }
    Ok(())
}

pub fn run(args: Args, global: &Global) -> anyhow::Result<()> {
    let scenario = load_scenario(&args.scenario, global)?;
    let ns = Namespace::unique("ikddemo").context("creating a private iceoryx2 namespace")?;
    let instance = format!("demo-{}", scenario.robot.name());
    eprintln!(
        "ikd demo: serving {} as instance '{instance}' (private namespace {})",
        scenario.robot_name,
        ns.prefix()
    );
    let mut service = Service::start(global, &ns, &instance, &scenario.robot_name)?;
    service.wait_until_serving(&ns, &instance)?;
    eprintln!(
        "ikd demo: flying {} case(s) of {} through the service",
        scenario.cases.len(),
        scenario.name
    );
    let flown = fly(global, &ns, &scenario.path, &args.out, &instance);
    if flown.is_err() {
        eprintln!("{}", service.log());
    }
    service.stop()?;
    flown?;
    let summaries = read_summaries(&scenario, &args.out)?;
    print_results(
        &scenario,
        &summaries,
        &args.out,
        &args.out.join(REPORT_FILE),
        global,
    )?;
    Ok(())
}
