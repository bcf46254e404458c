//! The singular-region policy: δq is continuous at σ̂ = ε, damping and weighting act only
//! inside, and the TR400's degenerate direction has the paper's form.

mod common;

use common::*;
use ikd_solver::{SigmaHat, StepSettings};
use std::f64::consts::FRAC_PI_2;

fn step_at(
    solver: &ikd_solver::Solver,
    settings: &StepSettings,
    q5: f64,
) -> ikd_solver::StepReport {
    let q = [0.0, -0.1, 0.1, -0.1, q5];
    let dx = [0.0, 0.0, 0.0, 0.0007, 0.0017];
    step(solver, &mut solver.workspace(), &q, &dx, settings)
}

#[test]
fn step_is_continuous_across_the_region_boundary() {
    let robot = profile("tr400");
    let solver = unlimited(robot.solver());
    let settings = *robot.defaults();
    let boundary = settings.epsilon.acos(); // |cos q5| = ε
    for delta in [1e-4, 1e-6, 1e-8] {
        let outside = step_at(&solver, &settings, boundary - delta);
        let inside = step_at(&solver, &settings, boundary + delta);
        assert!(!outside.in_singular_region && inside.in_singular_region);
        let jump = max_abs_diff(outside.dq(), inside.dq());
        // The laws are √(1 − (σ̂/ε)²): continuous with an O(√δ) modulus at the boundary.
        assert!(jump < 0.05 * delta.sqrt(), "δ = {delta}: jump {jump}");
        // depth ≈ 2 sin(q5) δ / ε ≈ 9.8 δ here.
        assert!(
            inside.lambda < 0.15 * (10.0 * delta).sqrt(),
            "λ = {}",
            inside.lambda
        );
    }
}

#[test]
fn exact_estimator_is_continuous_across_its_boundary_too() {
    let robot = profile("tr400");
    let solver = unlimited(robot.solver());
    let mut settings = *robot.defaults();
    settings.sigma_hat = SigmaHat::Exact;
    // Walk q5 towards π/2 in fine steps; δq may only change by a small amount per step,
    // including the step where σ̂ crosses ε.
    let mut previous: Option<ikd_solver::StepReport> = None;
    let mut crossed = false;
    let steps = 20_000;
    for i in 0..=steps {
        let q5 = 1.0 + (FRAC_PI_2 - 1.0) * f64::from(i) / f64::from(steps);
        let report = step_at(&solver, &settings, q5);
        if let Some(p) = previous {
            crossed |= p.in_singular_region != report.in_singular_region;
            let change = max_abs_diff(p.dq(), report.dq());
            assert!(change < 2e-4, "q5 = {q5}: δq changed by {change}");
        }
        previous = Some(report);
    }
    assert!(crossed, "the walk never entered the singular region");
}

#[test]
fn outside_the_region_the_step_is_exact() {
    let robot = profile("tr400");
    let report = step_at(robot.solver(), robot.defaults(), 1.0);
    assert!(!report.in_singular_region);
    assert_eq!(report.lambda, 0.0);
    assert!(report.weights().iter().all(|w| *w == 1.0));
    assert!(report.task_error().iter().all(|e| e.abs() < 1e-15));
}

#[test]
fn at_the_singularity_damping_and_weighting_are_at_their_extremes() {
    let robot = profile("tr400");
    let report = step_at(robot.solver(), robot.defaults(), FRAC_PI_2);
    assert!(report.in_singular_region);
    assert!((report.lambda - 0.15).abs() < 1e-9);
    assert!((report.weights()[3] - 0.01).abs() < 1e-9);
    assert!(report.dq().iter().all(|d| d.is_finite() && d.abs() < 0.01));
}

#[test]
fn tr400_degenerate_direction_couples_y0_and_omega_y() {
    let robot = profile("tr400");
    let mut settings = *robot.defaults();
    settings.mode = ikd_solver::Mode::Dls; // W = I: the paper's u₅ = (0, a, 0, √(1−a²), 0)
    let report = step_at(robot.solver(), &settings, FRAC_PI_2);
    let u = report.degenerate_direction();
    assert!(
        u[0].abs() < 1e-9 && u[2].abs() < 1e-9 && u[4].abs() < 1e-9,
        "u₅ = {u:?}"
    );
    let a = u[1];
    assert!(a.abs() < 0.3, "a = {a}");
    assert!((u[3].abs() - (1.0 - a * a).sqrt()).abs() < 1e-9);
    assert!(report.singular_values()[4] < 1e-9);
}
