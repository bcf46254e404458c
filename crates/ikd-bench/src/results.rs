//! What one run of the suite measured: filled by `suite`, written out by `report` (its own
//! module so that the two depend on it rather than on each other).

use crate::cpp_client::CppResult;
use crate::ik::IkSection;
use crate::inproc::StepResult;
use crate::ipc::IpcResult;
use crate::machine::Machine;
use crate::multi::MultiResult;
use crate::python::PythonResult;
use crate::remote::RemoteSection;
use crate::targets::Target;
use serde::Serialize;
use std::path::PathBuf;

/// Everything one run measured.
#[derive(Debug, Clone, Serialize)]
pub struct Results {
    pub machine: Machine,
    /// Seconds since the Unix epoch at the start of the run.
    pub started_unix_s: u64,
    pub quick: bool,
    /// The 1-minute load average when the run ended (the start's is in `machine`).
    pub load_average_end: f64,
    /// What each timed quantity contains.
    pub methods: serde_json::Value,
    pub step: Vec<StepResult>,
    /// Why the in-process section, asked to, did not step the corpus arms.
    pub step_corpus_skipped: Option<String>,
    pub ipc: Vec<IpcResult>,
    /// The C++ client's round trips, per wait mode, beside the Rust client's on the same server.
    pub cpp: Vec<CppResult>,
    /// Why the C++ rows, with the IPC section selected, are missing (no compiler or library).
    pub cpp_skipped: Option<String>,
    /// Many robots, staggered ticks (the targets' case).
    pub multi: Vec<MultiResult>,
    /// The largest many-robot level again with aligned ticks (every request in one burst).
    pub multi_aligned: Vec<MultiResult>,
    /// The largest level, staggered, against a server that answers without solving: what
    /// the machine and the transport cost, apart from ikd.
    pub multi_echo: Vec<MultiResult>,
    /// The largest level, staggered, while one more client attaches and detaches every 100 ms
    /// (on the last instance): the data plane's exposure to the control plane.
    pub multi_churn: Vec<MultiResult>,
    /// The largest level, staggered, while one more client asks pose solves flat out (on the
    /// last instance): the data plane's exposure to the pose workers.
    pub multi_pose: Vec<MultiResult>,
    /// Why the many-robot section, selected, has no real-time (`rt-pinned`) rows.
    pub multi_realtime_skipped: Option<String>,
    /// The Python client's round trips, per wait mode.
    pub python: Vec<PythonResult>,
    /// Why the Python section, selected, did not run (no interpreter with `iceoryx2`).
    pub python_skipped: Option<String>,
    /// Pose IK against the peer, per robot.
    pub ik: IkSection,
    /// Remote steps over Zenoh beside local ones.
    pub remote: RemoteSection,
    /// The performance targets, each met or not by this run.
    pub targets: Vec<Target>,
    /// Files the run wrote (plots, JSON, markdown).
    pub files: Vec<PathBuf>,
}

impl Results {
    /// The results as one JSON object (what `--json` prints).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("results serialise")
    }
}
