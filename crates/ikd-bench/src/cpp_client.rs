//! Round trips from the C++ client (`clients/cpp`, over the C library `libikd_client`) beside
//! the Rust client's of the IPC section, in the same run: `clients/cpp/examples/latency.cpp`,
//! compiled here with the system's C++ compiler against the `libikd_client.so` built beside
//! the `ikd` executable, replays the Rust client's path back to back against a fresh server
//! of each IPC wait mode's kind. The section is optional: without a compiler or the library
//! it is skipped, and the results say why.

use crate::client_role::{Wait, PATH_STEPS};
use crate::ipc::{IpcResult, MODES};
use crate::placement::Placement;
use crate::process::Guarded;
use crate::served::{Launcher, Served};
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
    executable, against one `ikd serve` instance of the served robot per wait mode, with the \
    server polling as for the IPC section's row of that mode (shared placement); the Rust \
    client's path replayed back to back, each step timed with std::chrono::steady_clock around \
    Client::step after a warm-up; `rust p50` is the IPC section's back-to-back shared row of the \
    same wait mode, from the same run";

#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Timed steps per wait mode.
    pub steps: usize,
    pub warmup_steps: usize,
}

/// One wait mode's figures.
#[derive(Debug, Clone, Serialize)]
pub struct CppResult {
    /// As the IPC section labels it (`busy-poll`, `event`, `hybrid (20 µs spin)`).
    pub wait: String,
    pub rtt: Summary,
    /// The server's solve time (from the responses).
    pub solve: Summary,
    /// The Rust client's round-trip p50 in the IPC section, same wait, back to back, shared.
    pub rust_p50_ns: Option<u64>,
    /// C++ p50 / Rust p50.
    pub ratio_p50: Option<f64>,
    pub errors: u64,
}

/// What `latency --json` writes.
#[derive(Deserialize)]
struct Samples {
    errors: u64,
    rtt_ns: Vec<u64>,
    solve_ns: Vec<u64>,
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

/// Runs the C++ client for every IPC wait mode; `Err` with the reason when the section cannot
/// run (no compiler, no library), which the results show as "skipped". A failure while
/// measuring is an error of the run, not a skip.
pub fn run(
    launcher: &Launcher,
    robot: &Robot,
    options: Options,
    rust: &[IpcResult],
) -> anyhow::Result<Result<Vec<CppResult>, String>> {
    let exe = match build(launcher) {
        Ok(exe) => exe,
        Err(why) => return Ok(Err(why)),
    };
    let path_file = launcher.work_dir.join("cpp-path.txt");
    write_path(robot, &path_file)?;
    let mut results = Vec::new();
    for (index, mode) in MODES.iter().enumerate() {
        let label = mode.wait.label();
        crate::progress(format!("cpp: {label}"));
        let served = Served::start(
            launcher,
            &format!("cpp-{index}"),
            robot,
            1,
            mode.server,
            Placement::Shared,
        )?;
        let output = launcher.work_dir.join(format!("cpp-{index}.json"));
        let (wait, spin_us) = wait_args(mode.wait);
        let mut job = Command::new(&exe);
        job.arg("--instance")
            .arg(&served.instances()[0])
            .arg("--config")
            .arg(served.config_file())
            .args(["--rate", "0", "--wait", wait])
            .arg("--spin-us")
            .arg(spin_us.to_string())
            .arg("--steps")
            .arg(options.steps.to_string())
            .arg("--warmup")
            .arg(options.warmup_steps.to_string())
            .arg("--path")
            .arg(&path_file)
            .arg("--json")
            .arg(&output);
        let log = launcher.work_dir.join(format!("cpp-{index}.log"));
        // 1 ms a round trip is far above any measured.
        let bound = Duration::from_secs(30)
            + (options.steps + options.warmup_steps) as u32 * Duration::from_millis(1);
        Guarded::spawn(format!("C++ client ({label})"), job, &log)?.finish(bound)?;
        let text = std::fs::read_to_string(&output)
            .with_context(|| format!("reading {}", output.display()))?;
        let _ = std::fs::remove_file(&output);
        let samples: Samples =
            serde_json::from_str(&text).with_context(|| format!("parsing {}", output.display()))?;
        results.push(row(label, samples, rust));
    }
    Ok(Ok(results))
}

/// One wait mode's row, beside the Rust client's back-to-back shared row of the same mode.
fn row(wait: String, mut samples: Samples, rust: &[IpcResult]) -> CppResult {
    let rtt = Summary::of(&mut samples.rtt_ns);
    let rust_p50_ns = rust
        .iter()
        .find(|r| {
            r.wait == wait && r.pacing == "back-to-back" && r.placement == Placement::Shared.label()
        })
        .map(|r| r.p50_ns);
    CppResult {
        wait,
        ratio_p50: rust_p50_ns
            .filter(|&p| p > 0)
            .map(|p| rtt.p50_ns as f64 / p as f64),
        rust_p50_ns,
        solve: Summary::of(&mut samples.solve_ns),
        rtt,
        errors: samples.errors,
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
        let robot = crate::robots::load("tr400", &robots_dir).unwrap();
        let options = Options {
            steps: 10,
            warmup_steps: 1,
        };
        let why = run(&launcher, &robot, options, &[]).unwrap().unwrap_err();
        assert!(why.contains("no libikd_client.so beside"), "{why}");
    }

    #[test]
    fn latency_json_becomes_a_row_beside_the_rust_one() {
        let samples: Samples = serde_json::from_str(
            r#"{"wait": "spin", "spin_us": 0, "errors": 0,
                "rtt_ns": [30, 10, 20], "solve_ns": [1, 1, 2]}"#,
        )
        .unwrap();
        let row = row("busy-poll".into(), samples, &[]);
        assert_eq!(
            (row.rtt.count, row.rtt.p50_ns, row.solve.p50_ns),
            (3, 20, 1)
        );
        assert_eq!((row.rust_p50_ns, row.ratio_p50), (None, None));
    }
}
