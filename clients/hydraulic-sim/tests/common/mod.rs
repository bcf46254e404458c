//! Flies a built-in scenario in-process. Each test binary uses a part of it.
#![allow(dead_code)]

use ikd_hydraulic_sim::{fly_case, CaseRun, InProcess, Scenario, SimError};
use std::path::Path;

pub const ROBOTS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots");

/// The simulator's scenarios in the source tree.
pub fn scenarios_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
}

/// The text of the scenario `name`.
pub fn text(name: &str) -> String {
    std::fs::read_to_string(Scenario::locate(name, &scenarios_dir()).unwrap()).unwrap()
}

/// Loads a scenario from `text`, written as `<file>.toml` under the test's temporary folder
/// (an edited copy of a built-in one).
pub fn load_text(file: &str, text: &str) -> Result<Scenario, SimError> {
    let path = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{file}.toml"));
    std::fs::write(&path, text).unwrap();
    Scenario::load(&path, Path::new(ROBOTS))
}

pub fn load(name: &str) -> Scenario {
    Scenario::load(
        &Scenario::locate(name, &scenarios_dir()).unwrap(),
        Path::new(ROBOTS),
    )
    .unwrap()
}

/// Every case of the scenario, flown with the solver in this process.
pub fn fly(name: &str) -> (Scenario, Vec<CaseRun>) {
    fly_loaded(load(name))
}

/// Every case of a loaded scenario, flown with the solver in this process.
pub fn fly_loaded(scenario: Scenario) -> (Scenario, Vec<CaseRun>) {
    let mut source = InProcess::new(&scenario.robot);
    let runs = scenario
        .cases
        .iter()
        .map(|case| {
            let log = fly_case(&scenario, case, &mut source, &mut |_| {}).unwrap();
            CaseRun::new(&scenario, log)
        })
        .collect();
    (scenario, runs)
}

pub fn find<'a>(runs: &'a [CaseRun], case: &str) -> &'a CaseRun {
    runs.iter()
        .find(|r| r.summary.case == case)
        .unwrap_or_else(|| panic!("no case {case}"))
}
