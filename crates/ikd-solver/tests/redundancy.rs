//! Joint weights and null-space objectives: off, the step is the plain one bit for bit; the
//! null-space part leaves the task alone outside the singular region; limit avoidance keeps
//! a redundant arm off a limit that plain DLS runs into; a square task has no null space.

mod common;

use common::*;
use ikd_solver::{
    Posture, Redundancy, SolveError, StepInput, StepReport, StepSettings, MAX_JOINTS,
};

fn bits(r: &StepReport) -> Vec<u64> {
    r.dq.iter()
        .chain(&r.singular_values)
        .chain(&r.achieved_dx)
        .chain(&r.degenerate_direction)
        .chain([&r.lambda, &r.condition_number])
        .map(|x| x.to_bits())
        .collect()
}

fn with(settings: &StepSettings, redundancy: Redundancy) -> StepSettings {
    StepSettings {
        redundancy,
        ..*settings
    }
}

/// Every objective on, with a posture and weights that differ per joint.
fn everything(n: usize) -> Redundancy {
    let mut weights = [1.0; MAX_JOINTS];
    let mut q_rest = [0.0; MAX_JOINTS];
    for j in 0..n {
        weights[j] = 0.3 + 0.2 * j as f64;
        q_rest[j] = 0.1 * j as f64 - 0.2;
    }
    Redundancy {
        joint_weights: Some(weights),
        limit_avoidance: 2.0,
        posture: Some(Posture { q_rest, gain: 3.0 }),
    }
}

#[test]
fn unit_joint_weights_give_the_plain_step_bit_for_bit() {
    for robot in all_robots() {
        let solver = robot.solver();
        let plain = *robot.defaults();
        let unit = with(
            &plain,
            Redundancy {
                joint_weights: Some([1.0; MAX_JOINTS]),
                ..Redundancy::NONE
            },
        );
        let (mut a, mut b) = (solver.workspace(), solver.workspace());
        let mut rng = rng(21);
        for _ in 0..300 {
            let (q, dx) = random_input(solver, 0.02, &mut rng);
            let x = step(solver, &mut a, &q, &dx, &plain);
            let y = step(solver, &mut b, &q, &dx, &unit);
            assert_eq!(bits(&x), bits(&y), "{}", robot.name());
            assert_eq!(x.dq_task, x.dq);
            assert_eq!(x.dq_null, [0.0; MAX_JOINTS]);
        }
    }
}

/// Outside the singular region J δq_null = 0 to round-off (relative to |J| |δq_null|), with
/// and without joint weights; and δq = δq_task + δq_null.
#[test]
fn the_null_space_part_leaves_the_task_alone_outside_the_region() {
    for robot in all_robots() {
        let solver = robot.solver();
        let (m, n) = (solver.rows(), solver.joints());
        for redundancy in [
            Redundancy {
                joint_weights: None,
                ..everything(n)
            },
            everything(n),
        ] {
            let settings = with(robot.defaults(), redundancy);
            let mut ws = solver.workspace();
            let mut rng = rng(4);
            let mut checked = 0;
            for _ in 0..300 {
                let (q, dx) = random_input(solver, 0.001, &mut rng);
                let report = step(solver, &mut ws, &q, &dx, &settings);
                if report.in_singular_region || report.clipped || report.scaled {
                    continue;
                }
                checked += 1;
                let j = ws.task_jacobian();
                let norm_j = (0..n)
                    .map(|c| (0..m).map(|r| j[(r, c)].powi(2)).sum::<f64>())
                    .sum::<f64>()
                    .sqrt();
                let null = report.dq_null();
                let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
                let norm_null = norm(null);
                // Relative to what the step moves: |J| (|δq_task| + |δq_null|).
                let scale = norm_j * (norm(report.dq_task()) + norm_null);
                for r in 0..m {
                    let moved: f64 = (0..n).map(|c| j[(r, c)] * null[c]).sum();
                    assert!(
                        moved.abs() <= 1e-12 * scale,
                        "{}: row {r} moved by {moved:e} (|J| {norm_j}, |dq_null| {norm_null:e})",
                        robot.name()
                    );
                }
                for ((d, t), z) in report.dq().iter().zip(report.dq_task()).zip(null) {
                    assert_eq!(*d, t + z);
                }
                if m == n {
                    // A square task at full rank has no null space.
                    assert!(norm_null <= 1e-12, "{}: {norm_null:e}", robot.name());
                } else {
                    assert!(norm_null > 0.0, "{}", robot.name());
                }
            }
            assert!(
                checked >= 100,
                "{}: only {checked} steps outside the region",
                robot.name()
            );
        }
    }
}

/// A 7-joint arm holds its tip still (a 6-row task: one spare degree of freedom) while a
/// posture target far along its self-motion pulls its null space: the posture alone drives a
/// joint into its bound, as plain DLS drives joints into theirs along a task; with limit
/// avoidance as well no joint reaches one, and the tip still does not move.
#[test]
fn limit_avoidance_keeps_a_redundant_arm_off_a_limit() {
    let robot = fixture("arm7_continuous.urdf");
    let solver = robot.solver();
    let n = solver.joints();
    let limits = solver.limits().joints();
    let start = [0.0, 0.3, 0.0, -1.2, 0.0, 1.5, 0.4];
    let dx = vec![0.0; solver.rows()];
    let posture_settings = |q_rest: [f64; MAX_JOINTS], limit_avoidance: f64| {
        with(
            robot.defaults(),
            Redundancy {
                joint_weights: None,
                limit_avoidance,
                posture: Some(Posture { q_rest, gain: 5.0 }),
            },
        )
    };
    // The self-motion direction at the start: the null-space part of a pull towards +1.
    let mut probe = [0.0; MAX_JOINTS];
    for (p, s) in probe[..n].iter_mut().zip(&start) {
        *p = s + 1.0;
    }
    let input = StepInput {
        q: &start,
        dx: &dx,
        dt: DT,
    };
    let report = *solver
        .step(
            &mut solver.workspace(),
            &input,
            &posture_settings(probe, 0.0),
        )
        .unwrap();
    let null = report.dq_null();
    let norm = null.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut q_rest = [0.0; MAX_JOINTS];
    for ((rest, s), d) in q_rest[..n].iter_mut().zip(&start).zip(null) {
        *rest = s + 20.0 * d / norm;
    }
    let run = |limit_avoidance: f64| {
        let settings = posture_settings(q_rest, limit_avoidance);
        let mut ws = solver.workspace();
        let mut q = start.to_vec();
        let (mut closest, mut clipped, mut worst_task) = (f64::INFINITY, 0, 0.0f64);
        for _ in 0..3000 {
            let report = *solver
                .step(
                    &mut ws,
                    &StepInput {
                        q: &q,
                        dx: &dx,
                        dt: DT,
                    },
                    &settings,
                )
                .unwrap();
            clipped += usize::from(report.clipped);
            worst_task = report
                .achieved_dx()
                .iter()
                .fold(worst_task, |w, x| w.max(x.abs()));
            for (q, d) in q.iter_mut().zip(report.dq()) {
                *q += d;
            }
            for (q, limit) in q.iter().zip(limits) {
                if let Some((lower, upper)) = limit.position {
                    closest = closest.min((q - lower).min(upper - q) / (upper - lower));
                }
            }
        }
        (closest, clipped, worst_task)
    };
    let (closest, clipped, _) = run(0.0);
    assert!(
        clipped > 0 && closest < 1e-9,
        "the posture alone: {clipped} clips, {closest} of a range from a bound"
    );
    let (closest, clipped, worst_task) = run(1.0);
    assert_eq!(clipped, 0, "with limit avoidance");
    assert!(
        closest > 0.01,
        "with limit avoidance: {closest} of a range from a bound"
    );
    assert!(
        worst_task < 1e-6,
        "the tip moved by {worst_task:e} per step"
    );
}

#[test]
fn bad_redundancy_settings_are_refused() {
    let robot = fixture("arm7_continuous.urdf");
    let solver = robot.solver();
    let q = [0.0, 0.3, 0.0, -1.2, 0.0, 1.5, 0.4];
    let dx = [0.0; 6];
    let refuse = |redundancy: Redundancy| {
        let settings = with(robot.defaults(), redundancy);
        let input = StepInput {
            q: &q,
            dx: &dx,
            dt: DT,
        };
        solver
            .step(&mut solver.workspace(), &input, &settings)
            .map(|_| ())
            .unwrap_err()
    };
    let mut weights = [1.0; MAX_JOINTS];
    weights[2] = 0.0;
    let e = refuse(Redundancy {
        joint_weights: Some(weights),
        ..Redundancy::NONE
    });
    assert!(
        matches!(
            e,
            SolveError::InvalidSetting {
                setting: "joint_weights",
                index: Some(2),
                ..
            }
        ),
        "{e}"
    );
    weights[2] = f64::NAN;
    let e = refuse(Redundancy {
        joint_weights: Some(weights),
        ..Redundancy::NONE
    });
    assert!(
        matches!(
            e,
            SolveError::NonFinite {
                what: "joint_weights",
                index: Some(2),
                ..
            }
        ),
        "{e}"
    );
    let e = refuse(Redundancy {
        limit_avoidance: -1.0,
        ..Redundancy::NONE
    });
    assert!(
        matches!(
            e,
            SolveError::InvalidSetting {
                setting: "limit_avoidance",
                ..
            }
        ),
        "{e}"
    );
    let posture = Some(Posture {
        q_rest: [0.0; MAX_JOINTS],
        gain: -2.0,
    });
    let e = refuse(Redundancy {
        posture,
        ..Redundancy::NONE
    });
    assert!(
        matches!(
            e,
            SolveError::InvalidSetting {
                setting: "posture_gain",
                ..
            }
        ),
        "{e}"
    );
}
