//! Round trips from the C++ client (`clients/cpp`, over the C library `libikd_client`) beside
//! the Rust client's, in the IPC section: `clients/cpp/examples/latency.cpp`, compiled here
//! with the system's C++ compiler against the `libikd_client.so` built beside the `ikd`
//! executable, replays the Rust client's path back to back. For each IPC wait mode one server
//! of that mode's kind is stepped in alternating rounds by the Rust client (`ikd bench
//! --client-role`) and the C++ one, so that both meet the same server and the same machine
//! (on two shared cores, whether a client and its server land on one CPU changes a round trip
//! several-fold from one run to the next). The rows are optional: without a compiler or the
//! library they are skipped, and the results say why.

use crate::client_role::{Wait, PATH_STEPS};
use crate::ipc::MODES;
use crate::placement::Placement;
use crate::process::Guarded;
use crate::served::{ClientPlan, Launcher, Served, Ticks};
use crate::stats::Summary;
use crate::trajectory::{self, Scenario};
use anyhow::Context;
use ikd_profile::Robot;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

pub const METHOD: &str =
    "clients/cpp/examples/latency.cpp (ikd::Client::step over libikd_client), \
    compiled with the system C++ compiler (-O2) against the libikd_client.so beside the ikd \
    executable, and the Rust client (`ikd bench --client-role`, as in the IPC section) step one \
    `ikd serve` instance of the served robot per wait mode, the server polling as for the IPC \
    section's row of that mode (shared placement), in alternating rounds (Rust, C++, Rust, ...; \
    3 each, 1 in a quick run), each round after its own warm-up; both replay the same path back to back, each \
    step timed around Client::step (std::chrono::steady_clock in C++); the rounds' samples are \
    pooled per client";

/// Upper bound of one back-to-back round trip, to bound a round (far above any measured).
const STEP_BOUND: Duration = Duration::from_millis(1);

#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Timed steps per wait mode and client, over all rounds.
    pub steps: usize,
    /// Steps before each round.
    pub warmup_steps: usize,
    /// Time for a Rust client process to start before its round.
    pub start_in: Duration,
    /// Rounds of each client per wait mode, alternating.
    pub rounds: usize,
}

/// One wait mode's figures.
#[derive(Debug, Clone, Serialize)]
pub struct CppResult {
    /// As the IPC section labels it (`busy-poll`, `event`, `hybrid (20 µs spin)`).
    pub wait: String,
    /// The C++ client's round trip.
    pub rtt: Summary,
    /// The Rust client's, against the same server in the rounds between.
    pub rust: Summary,
    /// The server's solve time of the C++ client's steps (from the responses).
    pub solve: Summary,
    /// C++ p50 / Rust p50.
    pub ratio_p50: Option<f64>,
    /// Failed steps, both clients.
    pub errors: u64,
}

/// What `latency --json` writes, and one client's pooled rounds.
#[derive(Default, Deserialize)]
struct Samples {
    errors: u64,
    rtt_ns: Vec<u64>,
    solve_ns: Vec<u64>,
}

impl Samples {
    fn append(&mut self, rtt_ns: Vec<u64>, solve_ns: Vec<u64>, errors: u64) {
        self.rtt_ns.extend(rtt_ns);
        self.solve_ns.extend(solve_ns);
        self.errors += errors;
    }
}

/// The C++ compiler: `$CXX`, else `c++`.
fn compiler() -> PathBuf {
    std::env::var_os("CXX").map_or_else(|| PathBuf::from("c++"), PathBuf::from)
}

/// Compiles latency.cpp into the work folder; `Err` says why it cannot (which skips the
/// section).
fn build(launcher: &Launcher) -> Result<PathBuf, String> {
    let source_tree = launcher.robots_dir.join("..");
    let source = source_tree.join("clients/cpp/examples/latency.cpp");
    if !source.is_file() {
        return Err(format!("no {}", source.display()));
    }
    let lib_dir = launcher
        .exe
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    if !lib_dir.join("libikd_client.so").is_file() {
        return Err(format!(
            "no libikd_client.so beside {} (cargo build -p ikd-client-c, with --release for a release ikd)",
            launcher.exe.display()
        ));
    }
    let exe = launcher.work_dir.join("cpp-latency");
    let mut cxx = Command::new(compiler());
    cxx.args(["-std=c++17", "-O2", "-o"])
        .arg(&exe)
        .arg(&source)
        .arg("-I")
        .arg(source_tree.join("clients/c/include"))
        .arg("-I")
        .arg(source_tree.join("clients/cpp/include"))
        .arg("-L")
        .arg(&lib_dir)
        .arg(format!("-Wl,-rpath,{}", lib_dir.display()))
        .arg("-likd_client");
    let output = cxx
        .output()
        .map_err(|e| format!("cannot run {}: {e}", compiler().display()))?;
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        return Err(format!(
            "{} failed on latency.cpp: {}",
            compiler().display(),
            stderr.lines().next().unwrap_or("no message")
        ));
    }
    Ok(exe)
}

/// The Rust client's path (q then δx per line), as latency.cpp's `--path` reads it.
fn write_path(robot: &Robot, file: &Path) -> anyhow::Result<()> {
    let path = trajectory::build(robot, Scenario::Path, PATH_STEPS)?.steps;
    let mut text = String::new();
    for step in &path {
        for v in step.q.iter().chain(&step.dx) {
            let _ = write!(text, "{v:e} ");
        }
        text.push('\n');
    }
    std::fs::write(file, text).with_context(|| format!("writing {}", file.display()))
}

/// latency.cpp's `--wait` and `--spin-us` for a wait mode.
fn wait_args(wait: Wait) -> (&'static str, u64) {
    match wait {
        Wait::Spin => ("spin", 0),
        Wait::Event => ("event", 0),
        Wait::Hybrid { spin_us } => ("hybrid", spin_us),
    }
}

/// Runs both clients for every IPC wait mode; `Err` with the reason when the C++ client
/// cannot run (no compiler, no library), which the results show as "skipped". A failure while
/// measuring is an error of the run, not a skip.
pub fn run(
    launcher: &Launcher,
    robot: &Robot,
    options: Options,
) -> anyhow::Result<Result<Vec<CppResult>, String>> {
    let exe = match build(launcher) {
        Ok(exe) => exe,
        Err(why) => return Ok(Err(why)),
    };
    let path_file = launcher.work_dir.join("cpp-path.txt");
    write_path(robot, &path_file)?;
    let per_round = options.steps.div_ceil(options.rounds.max(1));
    let mut results = Vec::new();
    for (index, mode) in MODES.iter().enumerate() {
        let label = mode.wait.label();
        crate::progress(format!("cpp: {label}, Rust and C++ clients in turn"));
        let served = Served::start(
            launcher,
            &format!("cpp-{index}"),
            robot,
            1,
            mode.server,
            Placement::Shared,
        )?;
        let groups = vec![served.instances().to_vec()];
        let plan = ClientPlan {
            wait: mode.wait,
            rate_hz: None,
            ticks: Ticks::Aligned,
            warmup_steps: options.warmup_steps,
            duration: STEP_BOUND * per_round as u32,
            max_steps: Some(per_round),
            start_in: options.start_in,
        };
        let (mut cpp, mut rust) = (Samples::default(), Samples::default());
        for round in 0..options.rounds.max(1) {
            for outcome in served.run_clients(&groups, &plan, || Ok(()))? {
                rust.append(outcome.rtt_ns, outcome.solve_ns, outcome.errors);
            }
            let round = CppRound {
                exe: &exe,
                served: &served,
                wait: mode.wait,
                steps: per_round,
                warmup_steps: options.warmup_steps,
                path_file: &path_file,
                label: format!("cpp-{index}-{round}"),
            };
            let samples = round.run(launcher)?;
            cpp.append(samples.rtt_ns, samples.solve_ns, samples.errors);
        }
        results.push(row(label, cpp, rust));
    }
    Ok(Ok(results))
}

/// One round of the C++ client against `served`.
struct CppRound<'a> {
    exe: &'a Path,
    served: &'a Served,
    wait: Wait,
    /// Timed steps, after `warmup_steps`.
    steps: usize,
    warmup_steps: usize,
    path_file: &'a Path,
    /// Names its log and output files.
    label: String,
}

impl CppRound<'_> {
    fn run(&self, launcher: &Launcher) -> anyhow::Result<Samples> {
        let output = launcher.work_dir.join(format!("{}.json", self.label));
        let (wait, spin_us) = wait_args(self.wait);
        let mut job = Command::new(self.exe);
        job.arg("--instance")
            .arg(&self.served.instances()[0])
            .arg("--config")
            .arg(self.served.config_file())
            .args(["--rate", "0", "--wait", wait])
            .arg("--spin-us")
            .arg(spin_us.to_string())
            .arg("--steps")
            .arg(self.steps.to_string())
            .arg("--warmup")
            .arg(self.warmup_steps.to_string())
            .arg("--path")
            .arg(self.path_file)
            .arg("--json")
            .arg(&output);
        let log = launcher.work_dir.join(format!("{}.log", self.label));
        let bound = Duration::from_secs(30) + (self.steps + self.warmup_steps) as u32 * STEP_BOUND;
        Guarded::spawn(format!("C++ client ({})", self.label), job, &log)?.finish(bound)?;
        let text = std::fs::read_to_string(&output)
            .with_context(|| format!("reading {}", output.display()))?;
        let _ = std::fs::remove_file(&output);
        serde_json::from_str(&text).with_context(|| format!("parsing {}", output.display()))
    }
}

/// One wait mode's row: both clients' pooled rounds.
fn row(wait: String, mut cpp: Samples, mut rust: Samples) -> CppResult {
    let rtt = Summary::of(&mut cpp.rtt_ns);
    let rust_rtt = Summary::of(&mut rust.rtt_ns);
    CppResult {
        wait,
        ratio_p50: (rust_rtt.p50_ns > 0).then(|| rtt.p50_ns as f64 / rust_rtt.p50_ns as f64),
        rtt,
        rust: rust_rtt,
        solve: Summary::of(&mut cpp.solve_ns),
        errors: cpp.errors + rust.errors,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_library_skips_the_section() {
        let robots_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
        let launcher = Launcher {
            exe: PathBuf::from("/nonexistent/ikd"),
            robots_dir: robots_dir.clone(),
            work_dir: std::env::temp_dir(),
        };
        let robot = crate::robots::load("tr400", &robots_dir, &Default::default()).unwrap();
        let options = Options {
            steps: 10,
            warmup_steps: 1,
            start_in: Duration::ZERO,
            rounds: 1,
        };
        let why = run(&launcher, &robot, options).unwrap().unwrap_err();
        assert!(why.contains("no libikd_client.so beside"), "{why}");
    }

    #[test]
    fn latency_json_becomes_a_row_beside_the_rust_one() {
        let samples: Samples = serde_json::from_str(
            r#"{"wait": "spin", "spin_us": 0, "errors": 0,
                "rtt_ns": [30, 10, 20], "solve_ns": [1, 1, 2]}"#,
        )
        .unwrap();
        let rust = Samples {
            errors: 1,
            rtt_ns: vec![10, 10, 40],
            solve_ns: vec![1, 1, 1],
        };
        let row = row("busy-poll".into(), samples, rust);
        assert_eq!(
            (row.rtt.count, row.rtt.p50_ns, row.solve.p50_ns),
            (3, 20, 1)
        );
        assert_eq!(
            (row.rust.p50_ns, row.ratio_p50, row.errors),
            (10, Some(2.0), 1)
        );
    }
}
