//! `ikd --json demo` as the scenario tests run it: the service and the simulator in their own
//! processes, the case summaries read back from the printed JSON.

use ikd_hydraulic_sim::Summary;
use std::ffi::OsStr;
use std::path::PathBuf;
use std::process::Command;

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// Flies `scenario` (a built-in name or a file) with `ikd demo` into a fresh folder `out`
/// under the test's temporary folder; returns that folder and the case summaries.
pub fn demo(scenario: impl AsRef<OsStr>, out: &str) -> (PathBuf, Vec<Summary>) {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(out);
    let _ = std::fs::remove_dir_all(&out);
    let run = Command::new(env!("CARGO_BIN_EXE_ikd"))
        .args(["--json", "demo", "--scenario"])
        .arg(scenario)
        .arg("--out")
        .arg(&out)
        .arg("--robots")
        .arg(repo().join("robots"))
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    (out, serde_json::from_value(v["cases"].clone()).unwrap())
}
