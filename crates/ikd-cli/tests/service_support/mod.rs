//! Shared harness of the `service_*` tests: real `ikd serve` processes in a private iceoryx2
//! namespace with a private robots folder, and clients in the test process. Every wait is
//! bounded; dropping a harness object kills what it started.
#![allow(dead_code)] // each test binary uses a different part of the harness

use ikd_client::{Client, ClientError, ClientOptions, Namespace, WaitStrategy};
use ikd_profile::Robot;
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How long a server may take to come up (a debug build on a loaded 2-core machine).
pub const START_TIMEOUT: Duration = Duration::from_secs(30);
/// The clients' response timeout.
pub const CLIENT_TIMEOUT: Duration = Duration::from_millis(500);

pub const TR400_Q: [f64; 5] = [0.0, -0.1, 0.1, -0.1, std::f64::consts::FRAC_PI_2 - 0.4];
pub const TR400_DX: [f64; 5] = [0.0, 0.0, 0.0, 0.0007, 0.0017];
pub const IRB_Q: [f64; 6] = [0.1, 0.3, -0.2, 0.2, 0.6, -0.1];
pub const IRB_DX: [f64; 6] = [0.001, -0.0005, 0.0008, 0.002, -0.001, 0.0015];

fn repo() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// A namespace plus a robots folder: `tr400` (the shipped profile) and `irb2000` (a profile
/// written here around the shipped URDF, so the test does not depend on a shipped profile).
pub struct Sandbox {
    pub ns: Namespace,
    pub robots: PathBuf,
}

impl Sandbox {
    pub fn new() -> Self {
        let ns = Namespace::unique("ikde2e").expect("a namespace");
        let robots = ns.dir().join("robots");
        let shipped = repo().join("robots");
        let tr400 = std::fs::read_to_string(shipped.join("tr400/profile.toml")).unwrap();
        let urdf = shipped.join("tr400/tr400.urdf");
        let tr400 = tr400.replace(
            "urdf = \"tr400.urdf\"",
            &format!("urdf = {:?}", urdf.display().to_string()),
        );
        write(&robots.join("tr400/profile.toml"), &tr400);
        let irb = format!(
            "description = \"IRB 2000 test profile\"\nurdf = {:?}\nbase = \"base_link\"\ntip = \"tool0\"\nrate_hz = 250.0\n\n[solver]\nmode = \"dls\"\nepsilon = 0.05\nlambda_max = 0.05\n",
            shipped.join("irb2000/irb2000.urdf").display().to_string()
        );
        write(&robots.join("irb2000/profile.toml"), &irb);
        Self { ns, robots }
    }

    /// `ikd` with this sandbox's robots and namespace.
    pub fn ikd(&self, args: &[&str]) -> Command {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_ikd"));
        cmd.args(args)
            .arg("--robots")
            .arg(&self.robots)
            .env(ikd_client::ICEORYX_CONFIG_ENV, self.ns.config_file())
            .env("RUST_LOG", "info");
        cmd
    }

    pub fn robot(&self, profile: &str) -> Robot {
        Robot::from_profile(&self.robots.join(profile).join("profile.toml")).unwrap()
    }

    pub fn options(&self, wait: WaitStrategy) -> ClientOptions {
        ClientOptions {
            timeout: CLIENT_TIMEOUT,
            wait,
            iceoryx: Some(self.ns.config().clone()),
        }
    }

    pub fn client(&self, instance: &str) -> Client {
        Client::connect(instance, self.options(WaitStrategy::default()))
            .unwrap_or_else(|e| panic!("connecting to '{instance}': {e}"))
    }

    /// Starts `ikd serve` with these `--instance` specs and waits until each answers.
    pub fn serve(&self, instances: &[&str]) -> Server {
        let server = self.spawn_serve(instances);
        for spec in instances {
            let name = spec.split('=').next().unwrap();
            server.wait_until_serving(self, name);
        }
        server
    }

    /// Starts `ikd serve` without waiting.
    pub fn spawn_serve(&self, instances: &[&str]) -> Server {
        self.spawn_serve_with(instances, &[])
    }

    /// Starts `ikd serve` with further `options`, without waiting.
    pub fn spawn_serve_with(&self, instances: &[&str], options: &[&str]) -> Server {
        let mut args = vec!["serve", "--summary-secs", "1"];
        args.extend(options);
        for spec in instances {
            args.extend(["--instance", spec]);
        }
        let mut child = self
            .ikd(&args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("ikd serve starts");
        let log = Arc::new(Mutex::new(Vec::new()));
        let sink = Arc::clone(&log);
        let stderr = child.stderr.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                sink.lock().unwrap().push(line);
            }
        });
        Server { child, log }
    }
}

fn write(path: &std::path::Path, text: &str) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, text).unwrap();
}

/// A running `ikd serve`; killed (SIGKILL) when dropped.
pub struct Server {
    child: Child,
    log: Arc<Mutex<Vec<String>>>,
}

impl Server {
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Its stderr so far.
    pub fn log(&self) -> String {
        self.log.lock().unwrap().join("\n")
    }

    pub fn is_running(&mut self) -> bool {
        self.child.try_wait().unwrap().is_none()
    }

    pub fn wait_until_serving(&self, sandbox: &Sandbox, instance: &str) {
        let deadline = Instant::now() + START_TIMEOUT;
        loop {
            match Client::connect(instance, sandbox.options(WaitStrategy::Event)) {
                Ok(_) => return,
                Err(e) if Instant::now() > deadline => {
                    panic!(
                        "'{instance}' not served within {START_TIMEOUT:?}: {e}\n{}",
                        self.log()
                    )
                }
                Err(_) => std::thread::sleep(Duration::from_millis(50)),
            }
        }
    }

    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// Sends SIGTERM.
    pub fn terminate(&self) {
        signal(self.pid(), "TERM");
    }

    /// The exit status, if the process ends within `timeout`.
    pub fn wait_exit(&mut self, timeout: Duration) -> Option<ExitStatus> {
        wait_exit(&mut self.child, timeout)
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.kill();
    }
}

/// Sends `SIG<name>` to `pid` with kill(1).
pub fn signal(pid: u32, name: &str) {
    let status = Command::new("kill")
        .arg(format!("-{name}"))
        .arg(pid.to_string())
        .status()
        .expect("kill(1) runs");
    assert!(status.success(), "kill -{name} {pid}");
}

pub fn wait_exit(child: &mut Child, timeout: Duration) -> Option<ExitStatus> {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        if let Some(status) = child.try_wait().unwrap() {
            return Some(status);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    None
}

/// Steps `client` until a step succeeds, at most `tries` times (each bounded by the client
/// timeout); returns the failures seen before.
pub fn step_until_ok(
    client: &mut Client,
    req: &ikd_client::wire::StepRequest,
    tries: usize,
) -> Result<Vec<ClientError>, Vec<ClientError>> {
    let mut failures = Vec::new();
    for _ in 0..tries {
        match client.step(req) {
            Ok(_) => return Ok(failures),
            Err(e) => {
                failures.push(e);
                std::thread::sleep(Duration::from_millis(20));
            }
        }
    }
    Err(failures)
}
