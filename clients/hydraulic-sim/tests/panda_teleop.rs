//! The Panda teleoperation scenario flown in-process: plain DLS runs panda_joint2 into its
//! bound, the null-space objectives keep every joint off its bounds; and the scenario's
//! redundancy keys are checked when it loads.

mod common;

use ikd_hydraulic_sim::{CaseRun, Scenario, Summary};
use std::sync::OnceLock;

fn flown() -> &'static (Scenario, Vec<CaseRun>) {
    static RUNS: OnceLock<(Scenario, Vec<CaseRun>)> = OnceLock::new();
    RUNS.get_or_init(|| common::fly("panda-teleop"))
}

fn summary(case: &str) -> &'static Summary {
    &common::find(&flown().1, case).summary
}

#[test]
fn plain_dls_runs_joint_2_into_its_bound_and_loses_the_task() {
    let s = summary("plain");
    assert!(s.clipped_steps > 1000, "{} clipped steps", s.clipped_steps);
    assert!(s.min_limit_margin.as_ref().unwrap().margin < 1e-12);
    // At the first clipped step panda_joint2 is on its lower bound.
    let (lower, _) = flown().0.robot.solver().limits().joints()[1]
        .position
        .unwrap();
    let log = &common::find(&flown().1, "plain").log;
    let first = log.samples.iter().find(|x| x.clipped).unwrap();
    assert!(
        (first.q[1] - lower).abs() < 1e-3,
        "at t = {}: {:?}",
        first.t,
        first.q
    );
    // Clipping stops the joint without the others taking over: the error grows to decimetres.
    assert!(
        s.max_task_error > 0.5,
        "max task error {}",
        s.max_task_error
    );
}

#[test]
fn null_space_objectives_keep_every_joint_off_its_bounds() {
    let plain = summary("plain");
    for case in ["limit-avoidance", "posture"] {
        let s = summary(case);
        assert_eq!(s.clipped_steps, 0, "{case}");
        let m = s.min_limit_margin.as_ref().unwrap();
        assert!(m.margin > 0.005, "{case}: {m:?}");
        // What is left is the servos' lag: a centimetre at most, against plain DLS's loss.
        assert!(s.max_task_error < 0.03, "{case}: {}", s.max_task_error);
        assert!(s.rms_task_error < 0.05 * plain.rms_task_error, "{case}");
    }
}

#[test]
fn redundancy_keys_are_checked_when_the_scenario_loads() {
    let text = common::text("panda-teleop");
    let posture = "posture = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785]";
    for (name, edited, needle) in [
        (
            "short-posture",
            text.replace(posture, "posture = [0.0, -0.3]"),
            "`case[2].solution.posture`: has 2 entries, panda has 7 joints",
        ),
        (
            "unknown-joint",
            text.replace(posture, "posture = { panda_joint9 = 0.1 }"),
            "`case[2].solution.posture`: no joint 'panda_joint9' on the chain",
        ),
        (
            "gain-alone",
            text.replace(&format!("{posture}, "), ""),
            "`case[2].solution.posture_gain`: needs a posture",
        ),
        (
            "negative-gain",
            text.replace("limit_avoidance = 1.0", "limit_avoidance = -1.0"),
            "`case[1].solution.limit_avoidance`",
        ),
        (
            "zero-weight",
            text.replace(
                "limit_avoidance = 1.0",
                "joint_weights = { panda_joint2 = 0.0 }",
            ),
            "`case[1].solution.joint_weights`",
        ),
        (
            "words",
            text.replace("limit_avoidance = 1.0", "joint_weights = \"heavy\""),
            "one number per joint, or a table of numbers keyed by joint name",
        ),
        (
            "baseline",
            text.replace("baseline = \"plain\"", "baseline = \"dls\""),
            "`baseline`: no case 'dls'",
        ),
    ] {
        assert_ne!(edited, text, "{name}: the edit applies");
        let e = common::load_text(&format!("panda-teleop-{name}"), &edited).unwrap_err();
        assert!(e.to_string().contains(needle), "{name}: {e}");
    }
}

#[test]
fn a_table_names_joints_and_leaves_the_others_at_their_defaults() {
    let text = common::text("panda-teleop");
    let edited = text.replace(
        "posture = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785]",
        "posture = { panda_joint4 = -2.2 }, joint_weights = { panda_joint1 = 0.5 }",
    );
    assert_ne!(edited, text);
    let loaded = common::load_text("panda-table", &edited).unwrap();
    let o = &loaded.cases[2].overrides;
    let rest = o.posture.unwrap().q_rest;
    // Unnamed joints rest mid-range: panda_joint6's range is [-0.0175, 3.7525].
    assert_eq!(rest[3], -2.2);
    assert!(
        (rest[5] - 1.8675).abs() < 1e-12 && rest[0] == 0.0,
        "{rest:?}"
    );
    assert_eq!(
        o.joint_weights.unwrap()[..7],
        [0.5, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    );
}
