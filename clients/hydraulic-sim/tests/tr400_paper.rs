//! The paper's TR400 experiment flown in-process: the qualitative results of its four
//! solutions (docs/method.md, "The TR400 experiment"), asserted from the case summaries.

mod common;

use ikd_hydraulic_sim::{CaseRun, Scenario, Summary};
use std::f64::consts::FRAC_PI_2;
use std::sync::OnceLock;

/// The scenario and its four runs, flown once for all tests.
fn flown() -> &'static (Scenario, Vec<CaseRun>) {
    static RUNS: OnceLock<(Scenario, Vec<CaseRun>)> = OnceLock::new();
    RUNS.get_or_init(|| common::fly("tr400-paper"))
}

fn summary(case: &str) -> &'static Summary {
    &common::find(&flown().1, case).summary
}

/// Largest |accumulated error| of one task component.
fn error(s: &Summary, component: &str) -> f64 {
    s.max_abs_task_error[component]
}

/// q5 starts below π/2 and ends above it.
fn crosses_the_wrist_singularity(s: &Summary) -> bool {
    let [lo, hi] = s.joint_range[4];
    lo < FRAC_PI_2 && hi > FRAC_PI_2
}

#[test]
fn the_four_paper_cases_are_there() {
    let names: Vec<&str> = flown().0.cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["pinv", "dls", "wdls-w1", "wdls-w2"]);
}

#[test]
fn case_1_pinv_demands_speeds_beyond_the_drives_near_the_singularity() {
    let s = summary("pinv");
    assert!(s.broke_down, "{s:#?}");
    let b = s.breakdown.as_ref().unwrap();
    // It breaks down inside the singular region (|cos q5| < ε = 0.2), not before.
    assert!(b.sigma_hat < 0.2, "broke down at σ̂ = {}", b.sigma_hat);
    assert!(b.time > 1.0, "broke down at t = {}", b.time);
    // The demand does not just graze the limit: it grows without bound near q5 = π/2.
    assert!(
        s.max_demand_ratio > 100.0,
        "max demand / limit = {}",
        s.max_demand_ratio
    );
}

#[test]
fn case_2_dls_crosses_with_bounded_speeds_and_a_clear_y0_deviation() {
    let s = summary("dls");
    assert!(!s.broke_down, "{:?}", s.breakdown);
    assert!(crosses_the_wrist_singularity(s), "{:?}", s.joint_range[4]);
    assert!(s.max_demand_ratio < 1.0, "{}", s.max_demand_ratio);
    assert_eq!(s.scaled_steps, 0, "the solver never had to scale δq");
    // A clear deviation in y0 (centimetres, where the weighted W2 case keeps millimetres).
    assert!(s.max_y0_error > 0.01, "max y0 error {}", s.max_y0_error);
    assert!(s.max_y0_error > 3.0 * summary("wdls-w2").max_y0_error);
}

#[test]
fn case_3_loses_y0_far_more_than_case_4() {
    let (w1, w2) = (summary("wdls-w1"), summary("wdls-w2"));
    let ratio = w1.max_y0_error / w2.max_y0_error;
    // The paper: 0.54 m against 0.03 m (18×); ikd's run: about 0.64 m against 4 mm.
    assert!(ratio > 10.0, "y0 error ratio case 3 / case 4 = {ratio}");
    assert!(
        w1.max_y0_error > 0.3,
        "case 3 max y0 error {}",
        w1.max_y0_error
    );
    assert!(
        w2.max_y0_error < 0.03,
        "case 4 max y0 error {}",
        w2.max_y0_error
    );
}

#[test]
fn case_4_gives_up_omega_y_instead() {
    let (w1, w2) = (summary("wdls-w1"), summary("wdls-w2"));
    assert!(
        error(w2, "ang y tool") > error(w1, "ang y tool"),
        "ω_y error: case 4 {} vs case 3 {}",
        error(w2, "ang y tool"),
        error(w1, "ang y tool")
    );
}

#[test]
fn cases_3_and_4_cross_the_singularity_continuously() {
    for case in ["wdls-w1", "wdls-w2"] {
        let s = summary(case);
        assert!(!s.broke_down, "{case}: {:?}", s.breakdown);
        assert!(
            crosses_the_wrist_singularity(s),
            "{case}: {:?}",
            s.joint_range[4]
        );
        assert_eq!(
            s.singularity_crossings,
            Some(1),
            "{case}: det J changes sign once"
        );
        // No jump: between two periods the step's joint rate changes by under 10 % of the
        // fastest joint speed of the run (a discontinuity is a jump of the order of the speed).
        assert!(
            s.max_step_rate_jump < 0.1 * s.max_joint_speed,
            "{case}: jump {} vs speed {}",
            s.max_step_rate_jump,
            s.max_joint_speed
        );
    }
    // The measure does see a discontinuity: the pseudo-inverse's rate flips sign at once.
    let pinv = summary("pinv");
    assert!(
        pinv.max_step_rate_jump > pinv.max_joint_speed,
        "{}",
        pinv.max_step_rate_jump
    );
}

#[test]
fn degenerate_direction_couples_y0_and_omega_y_as_the_paper_says() {
    // u5 = (0, a, 0, ±√(1−a²), 0): only y0 and ω_y. W1 turns it towards y0, W2 onto ω_y.
    for case in ["dls", "wdls-w1", "wdls-w2"] {
        let u = &summary(case).degenerate_direction_at_min_sigma;
        for r in [0, 2, 4] {
            assert!(u[r].abs() < 0.05, "{case}: u = {u:?}");
        }
    }
    let a = |case| summary(case).degenerate_direction_at_min_sigma[1].abs();
    assert!(
        a("wdls-w1") > a("dls") && a("dls") > a("wdls-w2"),
        "{} {} {}",
        a("wdls-w1"),
        a("dls"),
        a("wdls-w2")
    );
    assert!(a("wdls-w2") < 0.01);
}

/// α (the paper's eq. 14) at the crossing: |ũₘ| on y₀ of W J where σ̂ is smallest.
fn alpha(case: &str) -> f64 {
    summary(case)
        .coupling
        .as_ref()
        .expect("the scenario names y0")
        .alpha
}

#[test]
fn the_weightings_turn_alpha_at_the_crossing_as_the_paper_says() {
    // The paper: 0.064 with W = I, 0.54 with W1, 0.0006 with W2. W1 turns the degenerate
    // direction towards y0, W2 away from it.
    let identity = alpha("dls");
    assert!(alpha("wdls-w1") > 5.0 * identity, "{}", alpha("wdls-w1"));
    assert!(alpha("wdls-w2") < identity / 10.0, "{}", alpha("wdls-w2"));
    // ikd's wrist zero is calibrated towards the paper's 0.064 (0.34 uncalibrated); the paper's
    // value itself costs its qualitative results in this model (robots/tr400/tr400.urdf).
    assert!(
        identity > 0.064 && identity < 2.5 * 0.064,
        "α(W = I) = {identity}, the paper's 0.064"
    );
}

/// The paper's α = 0.064 is reached with the wrist zero alone (robots/tr400-alpha), and in this
/// model it costs two of the paper's qualitative results: why robots/tr400 stops at 0.14.
#[test]
fn the_papers_alpha_costs_two_of_its_qualitative_results() {
    let text = common::text("tr400-paper");
    let edited = text.replace("robot = \"tr400\"", "robot = \"tr400-alpha\"");
    assert_ne!(edited, text);
    let scenario = common::load_text("tr400-alpha", &edited).unwrap();
    let (_, runs) = common::fly_loaded(scenario);
    let s = |case| &common::find(&runs, case).summary;
    let a = |case| s(case).coupling.as_ref().unwrap().alpha;
    let identity = a("dls");
    assert!(
        (identity - 0.064).abs() < 0.05 * 0.064,
        "α(W = I) = {identity}, the paper's 0.064"
    );
    assert!(a("wdls-w1") > 5.0 * identity && a("wdls-w2") < identity / 10.0);
    // What is lost: DLS's y0 deviation is no longer clear against W2's, and W1 gives up more
    // ω_y than W2 (its degenerate direction is still mostly ω_y).
    assert!(
        s("dls").max_y0_error < 3.0 * s("wdls-w2").max_y0_error,
        "{} vs {}",
        s("dls").max_y0_error,
        s("wdls-w2").max_y0_error
    );
    assert!(
        error(s("wdls-w1"), "ang y tool") > error(s("wdls-w2"), "ang y tool"),
        "ω_y error: W1 {} vs W2 {}",
        error(s("wdls-w1"), "ang y tool"),
        error(s("wdls-w2"), "ang y tool")
    );
}

#[test]
fn the_weighting_alone_turns_the_degenerate_direction() {
    // At the singularity the degenerate direction of W J is W⁻¹u₀ normalised, u₀ being J's:
    // with u₀ = (0, a, 0, b, 0), W1 makes it (0, a/w, 0, b, 0) and W2 (0, a, 0, b/w, 0).
    for (case, row) in [("wdls-w1", 1), ("wdls-w2", 3)] {
        let c = summary(case).coupling.as_ref().unwrap();
        let (a, w) = (c.alpha_unweighted, c.weights[row]);
        let b = (1.0 - a * a).sqrt();
        let (a, b) = if row == 1 { (a / w, b) } else { (a, b / w) };
        let predicted = a / (a * a + b * b).sqrt();
        assert!(
            (c.alpha - predicted).abs() < 0.02 * predicted,
            "{case}: α = {} but W⁻¹u₀ gives {predicted} (α of J {}, w {w})",
            c.alpha,
            c.alpha_unweighted
        );
    }
    // W = I: the solver's direction is J's own.
    let c = summary("dls").coupling.as_ref().unwrap();
    assert!((c.alpha - c.alpha_unweighted).abs() < 1e-6, "{c:?}");
}

#[test]
fn the_paper_comparison_is_computed_from_the_run() {
    let rows = |case: &str| &summary(case).paper;
    let quantities =
        |case: &str| -> Vec<&str> { rows(case).iter().map(|c| c.quantity.as_str()).collect() };
    assert_eq!(quantities("pinv"), ["breakdown"]);
    assert_eq!(quantities("dls"), ["α", "max y₀ error (m)"]);
    assert_eq!(
        quantities("wdls-w1"),
        ["α", "max y₀ error (m)", "time of max y₀ error (s)"]
    );
    assert_eq!(quantities("wdls-w2"), ["α", "max y₀ error (m)"]);
    for case in ["pinv", "dls", "wdls-w1", "wdls-w2"] {
        let s = summary(case);
        for c in &s.paper {
            let ikd = match c.quantity.as_str() {
                "α" => s.coupling.as_ref().unwrap().alpha,
                "max y₀ error (m)" => s.max_y0_error,
                "time of max y₀ error (s)" => s.max_y0_error_time,
                "breakdown" => s.breakdown.as_ref().unwrap().time,
                other => panic!("{other}"),
            };
            assert_eq!(c.ikd, Some(ikd), "{case}: {c:?}");
            match c.paper.number() {
                Some(p) => assert_eq!(c.relative_difference, Some((ikd - p) / p)),
                None => assert_eq!(c.relative_difference, None, "{case}: {c:?}"),
            }
        }
    }
    // The time of the largest y0 error is where the deviation is largest.
    let s = summary("wdls-w1");
    let run = common::find(&flown().1, "wdls-w1");
    let at = run
        .log
        .samples
        .iter()
        .find(|x| x.t == s.max_y0_error_time)
        .unwrap();
    assert!(((at.pose.position.y - at.position_reference[1]).abs() - s.max_y0_error).abs() < 1e-15);
}

#[test]
fn published_values_are_checked_when_the_scenario_loads() {
    let text = common::text("tr400-paper");
    for (name, edited, needle) in [
        (
            "no-coupling",
            text.replace("[paper]\ncoupling = \"lin y base\"\n", ""),
            "`case[1].paper.alpha`: needs `[paper] coupling`",
        ),
        (
            "bad-coupling",
            text.replace("coupling = \"lin y base\"", "coupling = \"lin w base\""),
            "`paper.coupling`: 'lin w base' is not a task component",
        ),
        (
            "alpha-above-1",
            text.replace("alpha = 0.54,", "alpha = 5.4,"),
            "`case[2].paper.alpha`: α is a component of a unit vector",
        ),
        (
            "unknown-key",
            text.replace("alpha = 0.54,", "beta = 0.54,"),
            "unknown field `beta`",
        ),
    ] {
        assert_ne!(edited, text, "{name}: the edit applies");
        let e = common::load_text(&format!("tr400-paper-{name}"), &edited).unwrap_err();
        assert!(e.to_string().contains(needle), "{name}: {e}");
    }
}

#[test]
fn integrated_task_error_matches_the_forward_kinematics() {
    // Two independent measures of the y0 deviation: ∫(ẏ − J_y q̇) dt and FK against the
    // reference. They agree to a fraction of a millimetre.
    for run in &flown().1 {
        let s = &run.summary;
        let integrated = error(s, "lin y base");
        assert!(
            (integrated - s.max_y0_error).abs() < 5e-4,
            "{}: {integrated} vs {}",
            s.case,
            s.max_y0_error
        );
    }
}
