//! `ikd demo` with the Panda teleoperation scenario over the real service: plain DLS runs a
//! joint into its limit, joint-limit avoidance (a request override carried over the wire)
//! flies the same command with no limit hit and a task error no worse than plain DLS's. The
//! scenario is cut to 32 s, where plain DLS has been on joint 2's bound since 26.6 s: the
//! demo's minute writes a 33 MB time series per case at 1 kHz.

use std::path::PathBuf;

mod demo_support;

#[test]
fn limit_avoidance_flies_the_teleoperation_without_the_limit_hits_of_plain_dls() {
    let text = std::fs::read_to_string(
        demo_support::repo().join("clients/hydraulic-sim/scenarios/panda-teleop.toml"),
    )
    .unwrap();
    let cut = text.replace("duration = 60.0", "duration = 32.0");
    assert_ne!(cut, text, "the cut applies");
    let scenario = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("panda-teleop-32s.toml");
    std::fs::write(&scenario, cut).unwrap();
    let (out, cases) = demo_support::demo(&scenario, "demo-panda");
    let find = |name: &str| cases.iter().find(|s| s.case == name).unwrap();
    let plain = find("plain");
    assert!(plain.clipped_steps > 0, "plain DLS never reached a limit");
    for case in ["limit-avoidance", "posture"] {
        let s = find(case);
        assert_eq!(s.clipped_steps, 0, "{case}: {:?}", s.min_limit_margin);
        assert!(
            s.rms_task_error <= 1.05 * plain.rms_task_error
                && s.max_task_error <= 1.05 * plain.max_task_error,
            "{case}: task error rms {} max {}, plain DLS {} {}",
            s.rms_task_error,
            s.max_task_error,
            plain.rms_task_error,
            plain.max_task_error
        );
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("## Joint limits"),
        "the comparison is reported"
    );
    for s in &cases {
        assert!(
            out.join(&s.case).join("joint_ranges.svg").is_file(),
            "{}",
            s.case
        );
    }
}
