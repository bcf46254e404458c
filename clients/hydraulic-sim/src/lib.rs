//! Hydraulic servo simulator for ikd: flies a robot at its control rate through a scenario
//! (the paper's TR400 experiment and others) and writes per-case CSVs, summaries, plots and a
//! report.
//!
//! The modules, one job each: `servo` (the drives), `command` (ẋ(t)), `scenario` (the TOML
//! file), `source` (where δq come from: [`InProcess`], or the ikd service through [`Ipc`]),
//! `probe` (the simulator's own kinematics), `runner` (the control loop), `summary` (figures
//! of merit), and the writers `csv`, `plots`, `report` and `output`.
//!
//! How a breakdown is judged: the solver scales δq down uniformly when a joint would exceed
//! its speed limit, which keeps the arm alive but hides what a plain resolved-rate controller
//! (the paper's case 1) would have commanded. The simulator therefore records the *demanded*
//! speed `δq / (velocity_scale · δt)`, i.e. the unscaled IK output, and declares a breakdown
//! at the first period where it exceeds a drive's flow limit (or where a step is refused or
//! not finite). The drives themselves are flown with the δq the source returned.

mod command;
mod csv;
mod error;
mod ipc;
mod output;
mod plots;
mod probe;
mod report;
mod runner;
mod scenario;
mod servo;
mod source;
mod summary;

pub use command::Command;
pub use error::SimError;
pub use ipc::Ipc;
pub use output::{read_summaries, REPORT_FILE, SUMMARY_FILE};
pub use probe::ToolPose;
pub use report::{limits_text_table, paper_text_table, text_table};
pub use runner::{fly_case, CaseLog, Sample, StepStatus};
pub use scenario::{Case, Figures, Maneuver, Published, PublishedValue, Scenario};
pub use servo::ServoParams;
pub use source::{InProcess, SourceError, StepCall, StepOutcome, StepSource};
pub use summary::{Breakdown, CaseRun, Comparison, Coupling, LimitMargin, Summary};

use std::path::{Path, PathBuf};

/// Flies every case of `scenario` with steps from `source` and writes all outputs under
/// `out`. `source_label` names the source in the report; `progress` hears (case index,
/// fraction of that case done). Returns the runs and the path of `report.md`.
pub fn run_scenario(
    scenario: &Scenario,
    source: &mut dyn StepSource,
    source_label: &str,
    out: &Path,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<(Vec<CaseRun>, PathBuf), SimError> {
    let mut runs = Vec::new();
    for (i, case) in scenario.cases.iter().enumerate() {
        let log = fly_case(scenario, case, source, &mut |f| progress(i, f))?;
        runs.push(CaseRun::new(scenario, log));
    }
    let report = output::write(scenario, &runs, source_label, out)?;
    Ok((runs, report))
}
