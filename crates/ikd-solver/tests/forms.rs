//! The SVD form of (weighted) DLS against independent closed forms: the normal equations
//! `δq = J̃ᵀ(J̃J̃ᵀ + λ²I)⁻¹ W δx`, the pseudo-inverse for λ = 0, and the invariance of δq under
//! W far from singularities.

mod common;

use common::*;
use faer::linalg::solvers::Solve;
use faer::Mat;
use ikd_solver::{LambdaRule, Mode, SigmaHat, StepSettings, WeightRule, MAX_TASK_ROWS};

fn settings(mode: Mode, lambda: f64, weights: [f64; MAX_TASK_ROWS]) -> StepSettings {
    StepSettings {
        mode,
        lambda: LambdaRule::Fixed(lambda),
        weights: WeightRule::Fixed(weights),
        epsilon: 0.1,
        sigma_hat: SigmaHat::Exact,
        rank_tolerance: StepSettings::DEFAULT_RANK_TOLERANCE,
        redundancy: ikd_solver::Redundancy::NONE,
    }
}

/// `J̃ᵀ (J̃ J̃ᵀ + λ² I)⁻¹ W δx` with J̃ = W J, by an m×m LU solve.
fn normal_equations(j: faer::MatRef<'_, f64>, w: &[f64], lambda: f64, dx: &[f64]) -> Vec<f64> {
    let (m, n) = (j.nrows(), j.ncols());
    let jw = Mat::from_fn(m, n, |r, c| w[r] * j[(r, c)]);
    let a = &jw * jw.transpose() + Mat::<f64>::identity(m, m) * (lambda * lambda);
    let rhs = Mat::from_fn(m, 1, |r, _| w[r] * dx[r]);
    let y = a.partial_piv_lu().solve(&rhs);
    let dq = jw.transpose() * y;
    (0..n).map(|i| dq[(i, 0)]).collect()
}

fn norm(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[test]
fn svd_form_equals_normal_equations() {
    let mut rng = rng(1);
    for robot in all_robots() {
        let solver = unlimited(robot.solver());
        let mut ws = solver.workspace();
        let m = solver.rows();
        for _ in 0..200 {
            let (q, dx) = random_input(&solver, 0.01, &mut rng);
            let lambda = rand::Rng::random_range(&mut rng, 0.01..0.5);
            let mut w = [1.0; MAX_TASK_ROWS];
            w[..m].copy_from_slice(
                &random_vec(m, 1.0, &mut rng)
                    .iter()
                    .map(|x| 0.05 + x.abs())
                    .collect::<Vec<_>>(),
            );
            for (mode, weights) in [(Mode::Dls, [1.0; MAX_TASK_ROWS]), (Mode::Wdls, w)] {
                let report = step(&solver, &mut ws, &q, &dx, &settings(mode, lambda, weights));
                let expected = normal_equations(ws.task_jacobian(), &weights[..m], lambda, &dx);
                let tol = 1e-10 * norm(&expected).max(1e-3);
                assert!(
                    max_abs_diff(report.dq(), &expected) < tol,
                    "{} {mode:?}: svd {:?} vs normal {:?}",
                    robot.name(),
                    report.dq(),
                    expected
                );
            }
        }
    }
}

#[test]
fn zero_damping_is_the_pseudo_inverse_away_from_singularities() {
    let mut rng = rng(2);
    for robot in all_robots() {
        let solver = unlimited(robot.solver());
        let mut ws = solver.workspace();
        let (m, n) = (solver.rows(), solver.joints());
        let mut checked = 0;
        while checked < 100 {
            let (q, dx) = random_input(&solver, 0.01, &mut rng);
            let pinv = settings(Mode::Pinv, 0.0, [1.0; 6]);
            let report = step(&solver, &mut ws, &q, &dx, &pinv);
            if report.condition_number > 1e4 {
                continue; // near a singularity: not this test's concern
            }
            // Full-rank pseudo-inverse: Jᵀ(JJᵀ)⁻¹ when m ≤ n, (JᵀJ)⁻¹Jᵀ when m > n.
            let j = ws.task_jacobian().to_owned();
            let b = Mat::from_fn(m, 1, |r, _| dx[r]);
            let expected = if m <= n {
                j.transpose() * (&j * j.transpose()).partial_piv_lu().solve(&b)
            } else {
                (j.transpose() * &j)
                    .partial_piv_lu()
                    .solve(&(j.transpose() * &b))
            };
            let expected: Vec<f64> = (0..n).map(|i| expected[(i, 0)]).collect();
            assert!(
                max_abs_diff(report.dq(), &expected) < 1e-9 * norm(&expected).max(1e-3),
                "{}: pinv {:?} vs closed form {expected:?}",
                robot.name(),
                report.dq()
            );
            // DLS with λ = 0 is the same solution.
            let dls = step(
                &solver,
                &mut ws,
                &q,
                &dx,
                &settings(Mode::Dls, 0.0, [1.0; 6]),
            );
            assert_eq!(dls.dq(), report.dq());
            checked += 1;
        }
    }
}

#[test]
fn weighting_has_no_effect_far_from_singularities() {
    let mut rng = rng(3);
    for robot in all_robots() {
        let solver = unlimited(robot.solver());
        let mut ws = solver.workspace();
        let m = solver.rows();
        if m > solver.joints() {
            continue; // an over-determined task is a weighted least-squares fit: W matters
        }
        let mut checked = 0;
        while checked < 100 {
            let (q, dx) = random_input(&solver, 0.01, &mut rng);
            let plain = step(
                &solver,
                &mut ws,
                &q,
                &dx,
                &settings(Mode::Dls, 1e-5, [1.0; 6]),
            );
            if plain.singular_values()[plain.rank_bound() - 1] < 0.05 {
                continue;
            }
            let mut w = [1.0; MAX_TASK_ROWS];
            for x in w[..m].iter_mut() {
                *x = rand::Rng::random_range(&mut rng, 0.3..3.0);
            }
            let weighted = step(&solver, &mut ws, &q, &dx, &settings(Mode::Wdls, 1e-5, w));
            // δq moves by O(λ²/σ̃²): far below the step itself.
            assert!(
                max_abs_diff(plain.dq(), weighted.dq()) < 1e-6 * norm(plain.dq()),
                "{}: W changed δq: {:?} vs {:?}",
                robot.name(),
                plain.dq(),
                weighted.dq()
            );
            checked += 1;
        }
    }
}

#[test]
fn achieved_increment_and_error_add_up_to_the_request() {
    let robot = profile("tr400");
    let solver = robot.solver();
    let mut ws = solver.workspace();
    let q = [0.0, -0.1, 0.1, -0.1, std::f64::consts::FRAC_PI_2 - 0.05];
    let dx = [0.0, 0.0, 0.0, 0.0007, 0.0017];
    let report = step(solver, &mut ws, &q, &dx, robot.defaults());
    assert!(report.in_singular_region);
    for ((achieved, error), requested) in
        report.achieved_dx().iter().zip(report.task_error()).zip(dx)
    {
        assert!((achieved + error - requested).abs() < 1e-15);
    }
    // W₂ gives up ω_y, not y₀.
    assert!(report.task_error[3].abs() > 10.0 * report.task_error[1].abs());
}
