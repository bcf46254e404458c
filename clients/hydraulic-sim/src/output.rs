//! Writes a flown scenario to disk: per case `<out>/<case>/timeseries.csv`, `summary.json`
//! and its plots; for the scenario the figures 2 and 3 and `report.md`.

use crate::scenario::Scenario;
use crate::summary::CaseRun;
use crate::{csv, plots, report, SimError, Summary};
use std::path::{Path, PathBuf};

/// The summary file of a case folder.
pub const SUMMARY_FILE: &str = "summary.json";
pub const REPORT_FILE: &str = "report.md";

fn write_file(path: &Path, contents: &str) -> Result<(), SimError> {
    std::fs::write(path, contents).map_err(|source| SimError::Write {
        path: path.to_path_buf(),
        source,
    })
}

fn create_dir(path: &Path) -> Result<(), SimError> {
    std::fs::create_dir_all(path).map_err(|source| SimError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes every output of `runs` under `out`; returns the path of `report.md`.
pub fn write(
    scenario: &Scenario,
    runs: &[CaseRun],
    source: &str,
    out: &Path,
) -> Result<PathBuf, SimError> {
    create_dir(out)?;
    let mut case_figures = Vec::new();
    for run in runs {
        let dir = out.join(&run.log.case.name);
        create_dir(&dir)?;
        write_file(
            &dir.join("timeseries.csv"),
            &csv::render(scenario, &run.log),
        )?;
        let json = serde_json::to_string_pretty(&run.summary).expect("a summary serialises");
        write_file(&dir.join(SUMMARY_FILE), &json)?;
        case_figures.push(plots::write_case(scenario, run, &dir)?);
    }
    let scenario_figures = plots::write_scenario(scenario, runs, out)?;
    let summaries: Vec<Summary> = runs.iter().map(|r| r.summary.clone()).collect();
    let figures = report::FigureFiles {
        scenario: &scenario_figures,
        cases: &case_figures,
    };
    let path = out.join(REPORT_FILE);
    write_file(
        &path,
        &report::markdown(scenario, &summaries, &figures, source),
    )?;
    Ok(path)
}

/// Reads back the summaries a run wrote under `out`, in the scenario's case order.
pub fn read_summaries(scenario: &Scenario, out: &Path) -> Result<Vec<Summary>, SimError> {
    scenario
        .cases
        .iter()
        .map(|case| {
            let path = out.join(&case.name).join(SUMMARY_FILE);
            let text = std::fs::read_to_string(&path).map_err(|source| SimError::Read {
                path: path.clone(),
                source,
            })?;
            serde_json::from_str(&text).map_err(|e| SimError::Parse {
                path,
                message: e.to_string(),
            })
        })
        .collect()
}
