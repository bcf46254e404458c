//! `Solver::step` is its public stages in order: running them one by one gives the step's
//! report bit for bit, step after step (the warm-started SVDs carry state from one step to the
//! next, so the two histories must stay identical too), in every mode, inside and outside the
//! singular region, with both SVD methods.

mod common;

use common::*;
use ikd_solver::{
    LambdaRule, Mode, SigmaHat, StepReport, StepSettings, SvdMethod, WeightRule, MAX_TASK_ROWS,
};

/// Every number and flag of a report, as bits (so that 0.0 and −0.0 differ).
fn bits(r: &StepReport) -> Vec<u64> {
    let floats =
        r.dq.iter()
            .chain(&r.singular_values)
            .chain(&r.weights)
            .chain(&r.achieved_dx)
            .chain(&r.task_error)
            .chain(&r.degenerate_direction)
            .chain([
                &r.lambda,
                &r.sigma_hat,
                &r.condition_number,
                &r.velocity_scale,
            ]);
    floats
        .map(|x| x.to_bits())
        .chain([
            r.joints as u64,
            r.rows as u64,
            u64::from(r.in_singular_region),
            u64::from(r.scaled),
            u64::from(r.clipped),
            u64::from(r.clipped_joints),
        ])
        .collect()
}

/// The robot's defaults and one variant per mode and rule, the region ones with the exact σ̂
/// and a wide region so that many steps are inside it (and the region weight varies W).
fn variants(defaults: StepSettings, rows: usize) -> Vec<StepSettings> {
    let mut variable = [false; MAX_TASK_ROWS];
    variable[rows - 1] = true;
    let mut fixed = [1.0; MAX_TASK_ROWS];
    fixed[0] = 0.3;
    fixed[rows - 1] = 2.0;
    let region = StepSettings {
        lambda: LambdaRule::Region { lambda_max: 0.1 },
        sigma_hat: SigmaHat::Exact,
        epsilon: 0.5,
        ..defaults
    };
    vec![
        defaults,
        StepSettings {
            mode: Mode::Pinv,
            ..defaults
        },
        StepSettings {
            mode: Mode::Dls,
            lambda: LambdaRule::Fixed(0.05),
            ..defaults
        },
        StepSettings {
            mode: Mode::Dls,
            ..region
        },
        StepSettings {
            mode: Mode::Wdls,
            weights: WeightRule::Fixed(fixed),
            ..region
        },
        StepSettings {
            mode: Mode::Wdls,
            weights: WeightRule::Region {
                w_min: 0.05,
                variable,
            },
            ..region
        },
    ]
}

#[test]
fn the_stages_one_by_one_give_step_bit_for_bit() {
    let (mut in_region, mut reweighted, mut limited, mut total) = (0, 0, 0, 0);
    for robot in all_robots() {
        let solver = robot.solver();
        let (m, n) = (solver.rows(), solver.joints());
        for method in [SvdMethod::Warm, SvdMethod::Faer] {
            for settings in variants(*robot.defaults(), m) {
                let mut stepped = solver.workspace();
                let mut staged = solver.workspace();
                stepped.set_svd_method(method);
                staged.set_svd_method(method);
                let mut rng = rng(31);
                // Jumps between random configurations, then every joint swept through its
                // range in small steps (through the singular values, and against the limits).
                let mut inputs: Vec<(Vec<f64>, Vec<f64>)> = (0..100)
                    .map(|_| random_input(solver, 0.05, &mut rng))
                    .collect();
                let centre = random_q(solver, &mut rng);
                for j in 0..n {
                    let (lo, hi) = solver.limits().joints()[j].position.unwrap_or((-3.0, 3.0));
                    for i in 0..100 {
                        let mut q = centre.clone();
                        q[j] = lo + (hi - lo) * (f64::from(i) + 0.5) / 100.0;
                        inputs.push((q, random_vec(m, 0.05, &mut rng)));
                    }
                }
                for (i, (q, dx)) in inputs.iter().enumerate() {
                    let expected = step(solver, &mut stepped, q, dx, &settings);
                    let got = staged_step(solver, &mut staged, q, dx, &settings);
                    assert_eq!(
                        bits(&got),
                        bits(&expected),
                        "{} {method:?} {settings:?}, input {i}: stages {got:?}, step {expected:?}",
                        robot.name()
                    );
                    total += 1;
                    in_region += usize::from(expected.in_singular_region);
                    reweighted += usize::from(*expected.weights() != settings.base_weights(m)[..m]);
                    limited += usize::from(expected.scaled || expected.clipped);
                }
            }
        }
    }
    // The comparison covers every branch of the stages, not only the plain one.
    assert!(
        in_region > total / 20 && reweighted > total / 50 && limited > 0,
        "{total} steps: {in_region} in the region, {reweighted} reweighted, {limited} limited"
    );
}
