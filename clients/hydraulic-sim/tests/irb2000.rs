//! The IRB 2000 scenario flown in-process: the profile's DLS takes the arm into its wrist,
//! elbow and shoulder singularities with joint speeds inside the drives' limits, where the
//! pseudo-inverse on the same maneuvers demands more than the drives can give.

mod common;

use ikd_hydraulic_sim::{CaseRun, Scenario, Summary};
use std::sync::OnceLock;

fn flown() -> &'static (Scenario, Vec<CaseRun>) {
    static RUNS: OnceLock<(Scenario, Vec<CaseRun>)> = OnceLock::new();
    RUNS.get_or_init(|| common::fly("irb2000-singularities"))
}

fn run(case: &str) -> &'static CaseRun {
    common::find(&flown().1, case)
}

fn summary(case: &str) -> &'static Summary {
    &run(case).summary
}

/// ε of the profile's singular region.
fn epsilon() -> f64 {
    flown().0.robot.defaults().epsilon
}

fn within_the_drives(s: &Summary) {
    assert!(!s.broke_down, "{}: {:?}", s.case, s.breakdown);
    assert!(
        s.max_demand_ratio < 1.0,
        "{}: demand/limit {}",
        s.case,
        s.max_demand_ratio
    );
    assert_eq!(s.scaled_steps, 0, "{}: the solver had to scale δq", s.case);
    assert_eq!(s.limit_hits, 0, "{}", s.case);
}

#[test]
fn dls_cases_reach_their_singularity_within_the_drives_limits() {
    for case in ["wrist", "elbow", "shoulder"] {
        let s = summary(case);
        within_the_drives(s);
        let sigma = s.min_sigma_hat.unwrap();
        assert!(sigma < 0.01 * epsilon(), "{case}: min σ̂ {sigma}");
        assert!(
            s.time_in_region > 0.5,
            "{case}: {} s in the region",
            s.time_in_region
        );
    }
}

#[test]
fn wrist_case_crosses_q5_zero() {
    let s = summary("wrist");
    let [lo, hi] = s.joint_range[4];
    assert!(lo < -0.2 && hi > 0.2, "q5 range {lo}..{hi}");
    assert_eq!(s.singularity_crossings, Some(1));
}

#[test]
fn shoulder_case_carries_the_wrist_centre_across_axis_1() {
    // det J changes sign once: the wrist centre went over to the other side of axis 1
    // instead of axis 1 spinning half a turn around it.
    let s = summary("shoulder");
    assert_eq!(s.singularity_crossings, Some(1));
    let [lo, hi] = s.joint_range[0];
    assert!(hi - lo < 0.5, "q1 swung through {}", hi - lo);
}

#[test]
fn elbow_case_touches_the_stretched_arm_and_leaves_it() {
    let log = &run("elbow").log;
    // Stretched: q3 = -atan(0.85 / 0.125) on this model.
    let stretched = -(0.85f64 / 0.125).atan();
    let closest = log
        .samples
        .iter()
        .map(|s| (s.q[2] - stretched).abs())
        .fold(f64::INFINITY, f64::min);
    assert!(
        closest < 0.01,
        "q3 came within {closest} rad of the stretched arm"
    );
    let last = log.samples.last().unwrap();
    assert!(last.sigma_hat > epsilon(), "ends at σ̂ = {}", last.sigma_hat);
}

#[test]
fn the_pseudo_inverse_cannot_fly_the_same_maneuvers() {
    for case in ["wrist-pinv", "shoulder-pinv"] {
        let s = summary(case);
        assert!(s.broke_down, "{case}");
        assert!(
            s.max_demand_ratio > 1.5,
            "{case}: demand/limit {}",
            s.max_demand_ratio
        );
    }
}

#[test]
fn every_maneuver_keeps_abb_axis_3_within_60_degrees() {
    // The profile widens the serial q3 to a box; ABB's own constraint is on q2 + q3.
    let limit = 60f64.to_radians();
    for run in &flown().1 {
        for s in &run.log.samples {
            let abb3 = s.q[1] + s.q[2];
            assert!(
                abb3.abs() <= limit,
                "{} at t = {}: ABB axis 3 = {abb3}",
                run.summary.case,
                s.t
            );
        }
    }
}
