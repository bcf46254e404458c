//! What a run writes, and how the runner treats a source that refuses, returns nonsense or
//! fails: the first two are breakdowns of the arm (results), the last an error of the run.

mod common;

use ikd_hydraulic_sim::read_summaries;
use ikd_hydraulic_sim::{
    fly_case, run_scenario, CaseRun, InProcess, SimError, SourceError, StepCall, StepOutcome,
    StepSource,
};
use std::path::PathBuf;

fn out_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn a_run_writes_csv_summaries_plots_and_a_report() {
    let scenario = common::load("tr400-paper");
    let out = out_dir("outputs-tr400");
    let mut source = InProcess::new(&scenario.robot);
    let mut reported = Vec::new();
    let (runs, report) = run_scenario(&scenario, &mut source, "in-process", &out, &mut |i, f| {
        reported.push((i, f))
    })
    .unwrap();
    assert_eq!(report, out.join("report.md"));
    assert!(
        reported.contains(&(3, 1.0)),
        "the last case reports completion"
    );

    for file in ["fig2_position.svg", "fig3_joint.svg"] {
        let text = std::fs::read_to_string(out.join(file)).unwrap();
        assert!(text.starts_with("<svg"), "{file}");
    }
    for run in &runs {
        let dir = out.join(&run.summary.case);
        let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        for column in [
            "t",
            "q_joint_5",
            "q_ref_joint_5",
            "q_dot_joint_5",
            "y",
            "err_ang_y_tool",
            "sigma_hat",
            "lambda",
            "w_lin_y_base",
            "in_region",
        ] {
            assert!(header.contains(&column), "missing column {column}");
        }
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), run.log.samples.len());
        assert!(rows.iter().all(|r| r.split(',').count() == header.len()));
        for svg in ["joint_speeds.svg", "region.svg"] {
            assert!(dir.join(svg).is_file(), "{svg}");
        }
    }
    let summaries = read_summaries(&scenario, &out).unwrap();
    assert_eq!(summaries.len(), runs.len());
    for (read, run) in summaries.iter().zip(&runs) {
        let flown = &run.summary;
        assert_eq!(
            (&read.case, read.broke_down, &read.breakdown),
            (&flown.case, flown.broke_down, &flown.breakdown)
        );
        assert!(
            (read.max_y0_error - flown.max_y0_error).abs() < 1e-12,
            "summary.json round-trips"
        );
        assert_eq!(read.paper, flown.paper, "the paper comparison round-trips");
        assert_eq!(read.coupling, flown.coupling);
    }

    let md = std::fs::read_to_string(&report).unwrap();
    for needle in [
        "fig2_position.svg",
        "wdls-w2/region.svg",
        "| wdls-w1 |",
        "pinv` broke down at t =",
        "## Paper vs ikd",
        "| quantity | case | paper | ikd | difference |",
        "| α | dls | 0.064 | ",
        "| max y₀ error (m) | wdls-w1 | 0.54 | ",
        "| breakdown | pinv | yes, near the singularity (no time given) | t = ",
        "α is |ũₘ| on `lin y base`",
    ] {
        assert!(md.contains(needle), "report.md lacks {needle}");
    }
}

/// A source that answers every step the same way.
struct Constant(Result<StepOutcome, SourceError>);

impl StepSource for Constant {
    fn step(&mut self, _: &StepCall<'_>) -> Result<StepOutcome, SourceError> {
        self.0.clone()
    }
}

fn fly_with(answer: Result<StepOutcome, SourceError>) -> Result<CaseRun, SimError> {
    let scenario = common::load("tr400-paper");
    let log = fly_case(
        &scenario,
        &scenario.cases[1],
        &mut Constant(answer),
        &mut |_| {},
    )?;
    Ok(CaseRun::new(&scenario, log))
}

#[test]
fn a_refused_step_is_a_breakdown_and_the_references_are_held() {
    let run = fly_with(Ok(StepOutcome::Refused("out_of_range: joint 5".into()))).unwrap();
    let s = &run.summary;
    assert!(s.broke_down);
    let b = s.breakdown.as_ref().unwrap();
    assert_eq!(b.time, 0.0);
    assert!(b.reason.contains("out_of_range"), "{}", b.reason);
    assert_eq!(s.max_joint_speed, 0.0, "the arm held still");
}

#[test]
fn a_non_finite_step_is_a_breakdown() {
    let scenario = common::load("tr400-paper");
    let mut solver = InProcess::new(&scenario.robot);
    let q = &scenario.cases[0].maneuver.start_q;
    let call = StepCall {
        q,
        dx: &[0.0; 5],
        dt: 0.01,
        overrides: &Default::default(),
    };
    let Ok(StepOutcome::Solved(mut report)) = solver.step(&call) else {
        panic!("the solver refused")
    };
    report.dq[2] = f64::NAN;
    let s = fly_with(Ok(StepOutcome::Solved(report))).unwrap().summary;
    assert!(s.broke_down);
    assert!(s.breakdown.unwrap().reason.contains("non-finite"));
}

#[test]
fn a_failing_source_stops_the_run_with_an_error() {
    let e = fly_with(Err(SourceError("no response within 1s".into()))).unwrap_err();
    assert!(
        matches!(e, SimError::Source { ref case, time, .. } if case == "dls" && time == 0.0),
        "{e}"
    );
}
