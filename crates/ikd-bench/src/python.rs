//! Round trips from the Python client (`clients/python`), so its figures are measured by the
//! suite like every other instead of by hand: `examples/latency.py --json` runs in a Python
//! that has the `iceoryx2` package, once per wait mode, against one instance of the served
//! robot in a namespace of its own. The section is optional: without such a Python it is
//! skipped, and the results say why.

use crate::placement::Placement;
use crate::process::Guarded;
use crate::served::{Launcher, Polling, Served};
use crate::stats::Summary;
use anyhow::Context;
use ikd_profile::Robot;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

pub const METHOD: &str = "clients/python/examples/latency.py against one `ikd serve` instance \
    of the served robot (default polling, shared placement), one Python process per wait mode: \
    `step` is the whole `Client.step()` (encode, round trip, decode into numpy), `call` the raw \
    `Client.call()` round trip with a prebuilt wire request; each timed with \
    time.perf_counter_ns, after a warm-up";

/// The Python client's wait modes, in the order of the table.
const WAITS: [&str; 3] = ["hybrid", "spin", "event"];
/// The Python packages the client needs.
const IMPORTS: &str = "import iceoryx2, numpy, ikd";
/// Longest wait for the interpreter to import them.
const IMPORT_TIMEOUT: Duration = Duration::from_secs(60);

#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Timed steps per wait mode, of each of `step` and `call`.
    pub steps: usize,
    pub warmup_steps: usize,
}

/// One wait mode's figures.
#[derive(Debug, Clone, Serialize)]
pub struct PythonResult {
    /// `hybrid (… µs spin)`, `spin` or `event`.
    pub wait: String,
    /// The whole `Client.step()`.
    pub step: Summary,
    /// The raw `Client.call()`.
    pub call: Summary,
    /// The server's solve time (from the responses).
    pub solve: Summary,
}

/// What `latency.py --json` writes.
#[derive(Deserialize)]
struct Samples {
    wait: String,
    spin_us: f64,
    step_ns: Vec<u64>,
    call_ns: Vec<u64>,
    solve_ns: Vec<u64>,
}

/// The interpreter of the venv `clients/python/setup-venv.sh` creates: `python-venv` in the
/// cargo target folder (`$CARGO_TARGET_DIR`, else `target/` of the source tree `robots_dir`
/// lies in).
fn venv_python(robots_dir: &Path) -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| robots_dir.join("../target"));
    target.join("python-venv/bin/python")
}

/// The interpreter `--python` names, else the venv's, if there is one.
pub fn interpreter(flag: Option<&Path>, robots_dir: &Path) -> Option<PathBuf> {
    let venv = venv_python(robots_dir);
    flag.map(Path::to_path_buf)
        .or_else(|| venv.exists().then_some(venv))
}

/// Runs latency.py with `python` for every wait mode; `Err` with the reason when the section
/// cannot run (no interpreter, no `iceoryx2` in it, no latency.py), which the results show as
/// "skipped". A failure while measuring is an error of the run, not a skip.
pub fn run(
    launcher: &Launcher,
    robot: &Robot,
    python: Option<&Path>,
    options: Options,
) -> anyhow::Result<Result<Vec<PythonResult>, String>> {
    let client_dir = launcher.robots_dir.join("../clients/python");
    let script = client_dir.join("examples/latency.py");
    let Some(python) = python else {
        return Ok(Err(format!(
            "no Python given (--python) and no {} (clients/python/setup-venv.sh creates it)",
            venv_python(&launcher.robots_dir).display()
        )));
    };
    if !script.is_file() {
        return Ok(Err(format!("no {}", script.display())));
    }
    // The client's source comes first, so the run measures this tree's client.
    let python_path = client_dir.join("src");
    let command = || {
        let mut command = Command::new(python);
        command.env("PYTHONPATH", &python_path);
        command
    };
    let mut probe = command();
    probe.arg("-c").arg(IMPORTS);
    let log = launcher.work_dir.join("python-imports.log");
    let mut child = match Guarded::spawn("python import check", probe, &log) {
        Ok(child) => child,
        Err(e) => {
            return Ok(Err(format!(
                "cannot run {}: {}",
                python.display(),
                e.root_cause()
            )))
        }
    };
    if !child.wait_timeout(IMPORT_TIMEOUT)?.success() {
        // Python's last line names what is missing (`ModuleNotFoundError: ...`).
        let text = std::fs::read_to_string(&log).unwrap_or_default();
        let why = text
            .lines()
            .rfind(|l| !l.trim().is_empty())
            .unwrap_or("failed");
        return Ok(Err(format!(
            "{} cannot `{IMPORTS}`: {why}",
            python.display()
        )));
    }

    let served = Served::start(
        launcher,
        "python",
        robot,
        1,
        Polling::DEFAULT,
        Placement::Shared,
    )?;
    let mut results = Vec::new();
    for wait in WAITS {
        crate::progress(format!("python: {wait}"));
        let output = launcher.work_dir.join(format!("python-{wait}.json"));
        let mut job = command();
        job.arg(&script)
            .arg("--instance")
            .arg(&served.instances()[0])
            .arg("--config")
            .arg(served.config_file())
            .arg("--steps")
            .arg(options.steps.to_string())
            .arg("--warmup")
            .arg(options.warmup_steps.to_string())
            .arg("--wait")
            .arg(wait)
            .arg("--json")
            .arg(&output);
        let log = launcher.work_dir.join(format!("python-{wait}.log"));
        // 1 ms a round trip is far above any measured; two runs of steps each.
        let bound = Duration::from_secs(60)
            + 2 * (options.steps + options.warmup_steps) as u32 * Duration::from_millis(1);
        Guarded::spawn(format!("python client ({wait})"), job, &log)?.finish(bound)?;
        let text = std::fs::read_to_string(&output)
            .with_context(|| format!("reading {}", output.display()))?;
        let _ = std::fs::remove_file(&output);
        results.push(parse(&text).with_context(|| format!("parsing {}", output.display()))?);
    }
    Ok(Ok(results))
}

/// One wait mode's figures from the JSON `latency.py --json` wrote.
fn parse(json: &str) -> anyhow::Result<PythonResult> {
    let mut s: Samples = serde_json::from_str(json)?;
    Ok(PythonResult {
        wait: match s.wait.as_str() {
            "hybrid" => format!("hybrid ({} µs spin)", s.spin_us),
            other => other.to_string(),
        },
        step: Summary::of(&mut s.step_ns),
        call: Summary::of(&mut s.call_ns),
        solve: Summary::of(&mut s.solve_ns),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What latency.py writes (clients/python/tests/test_examples.py checks that side).
    #[test]
    fn latency_json_becomes_a_row() {
        let json = r#"{"instance": "py", "wait": "hybrid", "spin_us": 50.0,
            "step_ns": [30, 10, 20], "call_ns": [5, 7, 6], "solve_ns": [1, 1, 2]}"#;
        let row = parse(json).unwrap();
        assert_eq!(row.wait, "hybrid (50 µs spin)");
        assert_eq!(
            (row.step.count, row.step.p50_ns, row.step.max_ns),
            (3, 20, 30)
        );
        assert_eq!((row.call.p50_ns, row.solve.p50_ns), (6, 1));
        assert!(
            parse(r#"{"wait": "spin"}"#).is_err(),
            "samples are required"
        );
    }

    #[test]
    fn the_venv_is_the_default_interpreter_only_when_it_exists() {
        let robots = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
        let flag = Path::new("/opt/python");
        assert_eq!(interpreter(Some(flag), &robots).as_deref(), Some(flag));
        let nowhere = std::env::temp_dir().join("ikd-bench-no-such-tree/robots");
        assert_eq!(interpreter(None, &nowhere), None);
    }

    #[test]
    fn an_interpreter_that_cannot_run_skips_the_section() {
        let work_dir =
            std::env::temp_dir().join(format!("ikd-bench-python-{}", std::process::id()));
        std::fs::create_dir_all(&work_dir).unwrap();
        let robots_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
        let launcher = Launcher {
            exe: PathBuf::from("/nonexistent/ikd"),
            robots_dir: robots_dir.clone(),
            work_dir: work_dir.clone(),
        };
        let robot = crate::robots::load("tr400", &robots_dir, &Default::default()).unwrap();
        let options = Options {
            steps: 10,
            warmup_steps: 1,
        };
        let missing = Path::new("/nonexistent/python");
        let why = run(&launcher, &robot, Some(missing), options)
            .unwrap()
            .expect_err("skipped");
        assert!(why.contains("cannot run /nonexistent/python"), "{why}");
        let none = run(&launcher, &robot, None, options)
            .unwrap()
            .err()
            .unwrap();
        assert!(none.contains("no Python given"), "{none}");
        let _ = std::fs::remove_dir_all(&work_dir);
    }
}
