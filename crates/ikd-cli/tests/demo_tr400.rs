//! `ikd demo` as a user runs it: the service, the simulator client and the report in separate
//! processes over real iceoryx2 shared memory. The paper's TR400 results must come out of the
//! served steps, and exactly as out of the in-process solver (`ikd sim --in-process`).

use ikd_hydraulic_sim::Summary;
use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output};

fn repo() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn out_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn ikd(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ikd"))
        .args(args)
        .arg("--robots")
        .arg(repo().join("robots"))
        .output()
        .expect("ikd runs")
}

/// The case summaries a `--json` run printed.
fn cases(args: &[&str]) -> (Value, Vec<Summary>) {
    let out = ikd(&[args, &["--json"]].concat());
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let summaries = serde_json::from_value(v["cases"].clone()).expect("case summaries");
    (v, summaries)
}

fn find<'a>(cases: &'a [Summary], name: &str) -> &'a Summary {
    cases
        .iter()
        .find(|s| s.case == name)
        .unwrap_or_else(|| panic!("no case {name}"))
}

#[test]
fn demo_flies_the_paper_through_the_service_as_the_solver_does_in_process() {
    let out = out_dir("demo-tr400");
    let (v, served) = cases(&["demo", "--out", out.to_str().unwrap()]);
    assert_eq!(v["scenario"], "tr400-paper");
    for file in ["report.md", "fig2_position.svg", "fig3_joint.svg"] {
        assert!(out.join(file).is_file(), "{file}");
    }
    for s in &served {
        for file in [
            "timeseries.csv",
            "summary.json",
            "joint_speeds.svg",
            "region.svg",
        ] {
            assert!(out.join(&s.case).join(file).is_file(), "{}/{file}", s.case);
        }
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("the ikd service (instance `demo-tr400`)"),
        "the steps were served"
    );

    // The paper's results, from the served steps (the simulator's own tests hold the details).
    assert!(find(&served, "pinv").broke_down);
    for case in ["dls", "wdls-w1", "wdls-w2"] {
        let s = find(&served, case);
        assert!(
            !s.broke_down && s.max_demand_ratio < 1.0,
            "{case}: {:?}",
            s.breakdown
        );
    }
    let (w1, w2) = (find(&served, "wdls-w1"), find(&served, "wdls-w2"));
    assert!(w1.max_y0_error > 10.0 * w2.max_y0_error);
    // The paper's figures beside the served run's, in each summary.json.
    let alpha = |s: &Summary| s.coupling.as_ref().expect("α is measured").alpha;
    let dls = find(&served, "dls");
    assert!(alpha(w1) > 5.0 * alpha(dls) && alpha(w2) < alpha(dls) / 10.0);
    assert!(
        served.iter().all(|s| !s.paper.is_empty()),
        "every case has paper rows"
    );
    assert!(w2.max_abs_task_error["ang y tool"] > w1.max_abs_task_error["ang y tool"]);

    // The same numbers as the solver in-process: the service adds transport, nothing else.
    let local_out = out_dir("demo-tr400-in-process");
    let (_, local) = cases(&[
        "sim",
        "--in-process",
        "--quiet",
        "--out",
        local_out.to_str().unwrap(),
    ]);
    assert_eq!(served.len(), local.len());
    for (a, b) in served.iter().zip(&local) {
        assert_eq!(
            (&a.case, a.broke_down, a.steps),
            (&b.case, b.broke_down, b.steps)
        );
        assert_eq!(
            a.breakdown.as_ref().map(|x| x.time),
            b.breakdown.as_ref().map(|x| x.time)
        );
        for (x, y) in [
            (a.max_y0_error, b.max_y0_error),
            (a.max_joint_speed, b.max_joint_speed),
            (a.max_demanded_speed, b.max_demanded_speed),
            (a.max_step_rate_jump, b.max_step_rate_jump),
            (alpha(a), alpha(b)),
        ] {
            assert!(
                (x - y).abs() <= 1e-9 * x.abs().max(1.0),
                "{}: {x} vs {y}",
                a.case
            );
        }
    }
}

#[test]
fn demo_shows_progress_on_stderr() {
    let out = out_dir("demo-tr400-progress");
    let run = ikd(&["demo", "--out", out.to_str().unwrap()]);
    assert!(run.status.success());
    let stderr = String::from_utf8_lossy(&run.stderr);
    for needle in [
        "ikd demo: serving tr400",
        "case 1/4 pinv done",
        "case 4/4 wdls-w2 done",
    ] {
        assert!(
            stderr.contains(needle),
            "stderr lacks {needle:?}:\n{stderr}"
        );
    }
    let stdout = String::from_utf8_lossy(&run.stdout);
    for needle in ["wdls-w1", "report.md", "paper vs ikd", "α "] {
        assert!(
            stdout.contains(needle),
            "stdout lacks {needle:?}:\n{stdout}"
        );
    }
}

#[test]
fn an_unknown_scenario_fails_before_anything_starts() {
    let run = ikd(&["demo", "--scenario", "no-such-scenario", "--out", "unused"]);
    assert!(!run.status.success());
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("no scenario 'no-such-scenario'") && stderr.contains("tr400-paper"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("serving"),
        "a service was started: {stderr}"
    );
}

#[test]
fn sim_without_a_served_instance_fails_with_a_clear_error() {
    // A private namespace in which nothing is served.
    let ns = ikd_client::Namespace::unique("ikdsimnone").unwrap();
    let out = out_dir("sim-no-server");
    let run = Command::new(env!("CARGO_BIN_EXE_ikd"))
        .args([
            "sim",
            "--instance",
            "nobody",
            "--out",
            out.to_str().unwrap(),
        ])
        .env(ikd_client::ICEORYX_CONFIG_ENV, ns.config_file())
        .output()
        .unwrap();
    assert!(!run.status.success());
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("instance 'nobody'"), "{stderr}");
}
