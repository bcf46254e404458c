//! Pose IK: every converged q reaches its target within the tolerance under ikd's forward
//! kinematics and under the independent reference (a plain product of the joints'
//! transforms), stays within the joint ranges (continuous joints wrapped), and the same
//! request gives the same answer. Targets are FK of uniform random joint positions, so each
//! is reachable; the method is asked to find nearly all of them.

mod common;

use common::*;
use ikd_model::check::reference_pose;
use ikd_model::{ChainData, Motion, Pose};
use ikd_profile::Robot;
use ikd_solver::{
    PoseOptions, PoseReport, PoseRequest, PoseStop, PoseWorkspace, SolveError, Solver, StepSettings,
};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use std::time::Duration;

/// A budget no debug build on a busy machine runs into: the tests check answers, not speed
/// (`ikd bench --ik` measures that), and want the same answer on every run.
const GENEROUS: PoseOptions = PoseOptions {
    tolerance: 1e-5,
    timeout: Duration::from_secs(10),
    max_restarts: 200,
    max_iterations: 100,
};

/// Uniform random joint positions over the whole ranges (continuous joints: (−π, π]).
fn uniform_q(solver: &Solver, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let limits = solver.limits().joints();
    let range = |l: &ikd_solver::JointLimit| l.position.unwrap_or((-PI, PI));
    limits
        .iter()
        .map(|l| {
            let (lo, hi) = range(l);
            rng.random_range(lo..=hi)
        })
        .collect()
}

fn fk(solver: &Solver, q: &[f64]) -> Pose {
    solver
        .chain()
        .forward_kinematics(q, &mut ChainData::new(solver.chain()))
}

/// The position and rotation errors from `pose` to `target` over the task's components.
fn task_errors(solver: &Solver, pose: &Pose, target: &Pose) -> (f64, f64) {
    let twist = pose.error_to(target);
    let mut error = vec![0.0; solver.rows()];
    solver
        .task()
        .project_twist(&twist, &pose.rotation, &mut error);
    let (mut p, mut r) = (0.0f64, 0.0f64);
    for (e, c) in error.iter().zip(solver.task().components()) {
        match c.motion {
            Motion::Linear => p += e * e,
            Motion::Angular => r += e * e,
        }
    }
    (p.sqrt(), r.sqrt())
}

/// One solve of `target` with the robot's default settings.
fn solve(
    robot: &Robot,
    ws: &mut PoseWorkspace,
    target: &Pose,
    seed: Option<&[f64]>,
    options: PoseOptions,
) -> PoseReport {
    let request = PoseRequest {
        target,
        seed,
        options,
    };
    *robot
        .solver()
        .solve_pose(ws, &request, robot.defaults())
        .unwrap()
}

/// Checks one converged report against its target: ranges, wrap, both forward kinematics.
fn check_solution(robot: &Robot, target: &Pose, report: &PoseReport, tolerance: f64) {
    let solver = robot.solver();
    // The solver's errors are those to the orthonormalised target (1e-16 away).
    let target = &target.orthonormalized();
    let q = report.q();
    for (j, (&x, limit)) in q.iter().zip(solver.limits().joints()).enumerate() {
        match limit.position {
            Some((lo, hi)) => assert!(
                (lo..=hi).contains(&x),
                "{}: q[{j}] = {x} outside [{lo}, {hi}]",
                robot.name()
            ),
            None => assert!(
                x > -PI && x <= PI,
                "{}: continuous q[{j}] = {x} not wrapped",
                robot.name()
            ),
        }
    }
    let (position, rotation) = task_errors(solver, &fk(solver, q), target);
    assert!(
        position <= tolerance && rotation <= tolerance,
        "{}: ikd FK of q is {position:e} m, {rotation:e} rad from the target",
        robot.name()
    );
    assert_eq!(
        (report.position_error, report.rotation_error),
        (position, rotation)
    );
    let reference = reference_pose(solver.chain(), q);
    let reference = Pose {
        position: reference.translation.vector,
        rotation: *reference.rotation.to_rotation_matrix().matrix(),
    };
    let (position, rotation) = task_errors(solver, &reference, target);
    assert!(
        position <= tolerance + 1e-9 && rotation <= tolerance + 1e-9,
        "{}: the reference FK of q is {position:e} m, {rotation:e} rad from the target",
        robot.name()
    );
    if solver.rows() == 6 {
        // The angle between the rotations by the trace formula, with no quaternion in it.
        let product = reference.rotation.transpose() * target.rotation;
        let angle = ((product.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
        assert!(
            angle <= tolerance + 1e-7,
            "{}: trace angle {angle:e}",
            robot.name()
        );
        let offset = (reference.position - target.position).norm();
        assert!(offset <= tolerance + 1e-9);
    }
}

#[test]
fn converged_solutions_reach_random_reachable_targets_within_the_ranges() {
    for robot in all_robots() {
        let solver = robot.solver();
        let mut ws = solver.pose_workspace();
        let mut rng = rng(11);
        let targets = 200;
        let mut converged = 0;
        for _ in 0..targets {
            let target = fk(solver, &uniform_q(solver, &mut rng));
            let report = solve(&robot, &mut ws, &target, None, GENEROUS);
            if report.converged() {
                converged += 1;
                check_solution(&robot, &target, &report, GENEROUS.tolerance);
            }
        }
        assert!(
            converged >= targets * 99 / 100,
            "{}: {converged} of {targets} reachable targets found",
            robot.name()
        );
    }
}

#[test]
fn the_same_request_gives_the_same_answer() {
    for robot in all_robots() {
        let solver = robot.solver();
        let mut rng = rng(5);
        for _ in 0..20 {
            let target = fk(solver, &uniform_q(solver, &mut rng));
            let seed = uniform_q(solver, &mut rng);
            let request = PoseRequest {
                target: &target,
                seed: Some(&seed),
                options: GENEROUS,
            };
            let first = *solver
                .solve_pose(&mut solver.pose_workspace(), &request, robot.defaults())
                .unwrap();
            // A workspace that solved something else first: no state carries over.
            let mut used = solver.pose_workspace();
            let other = fk(solver, &uniform_q(solver, &mut rng));
            let warm_up = PoseRequest {
                target: &other,
                seed: None,
                options: GENEROUS,
            };
            solver
                .solve_pose(&mut used, &warm_up, robot.defaults())
                .unwrap();
            let second = *solver
                .solve_pose(&mut used, &request, robot.defaults())
                .unwrap();
            let bits = |r: &PoseReport| r.q().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&first), bits(&second), "{}", robot.name());
            assert_eq!(
                (first.stop, first.iterations, first.restarts),
                (second.stop, second.iterations, second.restarts)
            );
        }
    }
}

/// Targets whose joint positions put joints on their bounds are found from the mid-range
/// seed without a restart about as often as any targets: the arm comes to rest on a bound
/// with the other joints doing the rest. An arm that froze at the first bound it met (KDL
/// NR_JL clamps q each iteration) would fail most of them.
#[test]
fn joints_on_their_bounds_do_not_freeze_the_arm() {
    let robot = profile("irb2000");
    let solver = robot.solver();
    let mut ws = solver.pose_workspace();
    let mut rng = rng(3);
    let options = PoseOptions {
        max_restarts: 0,
        ..GENEROUS
    };
    let targets = 200;
    let mut found = |on_bounds: bool, rng: &mut ChaCha8Rng| {
        let mut converged = 0;
        for _ in 0..targets {
            let mut q = uniform_q(solver, rng);
            if on_bounds {
                // The shoulder and the elbow each on one of their bounds.
                for j in [1, 2] {
                    let (lo, hi) = solver.limits().joints()[j].position.unwrap();
                    q[j] = if rng.random_bool(0.5) { lo } else { hi };
                }
            }
            let target = fk(solver, &q);
            let report = solve(&robot, &mut ws, &target, None, options);
            if report.converged() {
                converged += 1;
                check_solution(&robot, &target, &report, options.tolerance);
            }
        }
        converged
    };
    let anywhere = found(false, &mut rng);
    let on_bounds = found(true, &mut rng);
    assert!(
        on_bounds * 10 >= anywhere * 9 && on_bounds >= targets / 2,
        "without a restart: {on_bounds} of {targets} targets with joints on their bounds, \
         {anywhere} of {targets} anywhere"
    );
}

/// The TR400 reaches the tip pose of each q by its first attempt (no restart), from `seed`.
fn tr400_reaches_without_a_restart(qs: &[[f64; 5]], seed: Option<&[f64]>) {
    let robot = profile("tr400");
    let solver = robot.solver();
    let mut ws = solver.pose_workspace();
    let options = PoseOptions {
        max_restarts: 0,
        ..GENEROUS
    };
    for q in qs {
        let target = fk(solver, q);
        let report = solve(&robot, &mut ws, &target, seed, options);
        assert!(report.converged(), "q = {q:?}: {report:?}");
        check_solution(&robot, &target, &report, options.tolerance);
    }
}

/// The TR400's wrist is singular at cos q5 = 0: targets on the far side of it from the seed
/// and targets exactly on it are reached without a restart.
#[test]
fn iterations_cross_and_reach_singular_configurations() {
    let qs = [1.2, 1.4, PI / 2.0, 1.7, 1.9].map(|q5| [0.2, 0.3, -0.2, 0.1, q5]);
    tr400_reaches_without_a_restart(&qs, Some(&[0.0, 0.0, 0.0, 0.0, 0.6]));
}

/// Deep inside the TR400's singular region (|cos q5| < 0.07) its profile gives the
/// `ang y tool` row little weight; that weighting fades with the damping as the error falls,
/// so these targets are reached by the first attempt from the middle of the ranges. With the
/// full weight, each attempt stalled with the rotation 4e-3 to 4e-2 rad off and was abandoned.
#[test]
fn a_weighted_row_converges_near_the_target_inside_the_singular_region() {
    let qs = [
        [-0.2540, 0.9850, -0.8564, 1.5320, 1.5154],
        [0.3789, -0.1923, -0.3362, -0.5523, -1.5297],
        [-0.8173, 0.3832, -0.2764, 1.2628, 1.5074],
        [0.1242, 0.9194, 0.8512, -1.9336, 1.5880],
    ];
    tr400_reaches_without_a_restart(&qs, None);
}

#[test]
fn unreachable_targets_end_with_the_best_q_when_the_budget_or_the_restarts_run_out() {
    let robot = profile("irb2000");
    let solver = robot.solver();
    let mut ws = solver.pose_workspace();
    let mut target = fk(solver, &[0.1; 6]);
    target.position.x += 10.0;
    let budget = Duration::from_millis(20);
    let options = PoseOptions {
        timeout: budget,
        ..PoseOptions::DEFAULT
    };
    let report = solve(&robot, &mut ws, &target, None, options);
    assert_eq!(report.stop, PoseStop::TimedOut);
    assert!(
        report.elapsed >= budget && report.restarts > 0,
        "{report:?}"
    );
    // The best q: as close as the arm reaches, i.e. the 10 m minus at most its own reach.
    assert!(report.position_error > 7.0 && report.position_error < 10.0);
    let options = PoseOptions {
        max_restarts: 3,
        ..GENEROUS
    };
    let report = solve(&robot, &mut ws, &target, None, options);
    assert_eq!((report.stop, report.restarts), (PoseStop::OutOfRestarts, 3));
    assert!(report.position_error.is_finite() && report.q().iter().all(|x| x.is_finite()));
}

#[test]
fn bad_requests_are_refused_with_the_reason() {
    let robot = profile("irb2000");
    let solver = robot.solver();
    let settings: StepSettings = *robot.defaults();
    let good = fk(solver, &[0.1; 6]);
    let solve = |target: &Pose, seed: Option<&[f64]>, options: PoseOptions| {
        let request = PoseRequest {
            target,
            seed,
            options,
        };
        solver
            .solve_pose(&mut solver.pose_workspace(), &request, &settings)
            .copied()
    };
    let mut nan = good;
    nan.position.y = f64::NAN;
    assert!(matches!(
        solve(&nan, None, GENEROUS),
        Err(SolveError::NonFinite {
            what: "position",
            index: Some(1),
            ..
        })
    ));
    let mut scaled = good;
    scaled.rotation *= 1.01;
    assert!(
        matches!(solve(&scaled, None, GENEROUS), Err(SolveError::NotARotation { defect }) if (defect - 0.0201).abs() < 1e-9)
    );
    let mut mirrored = good;
    mirrored.rotation.set_column(2, &(-good.rotation.column(2)));
    assert!(
        matches!(solve(&mirrored, None, GENEROUS), Err(SolveError::NotARotation { defect }) if defect.is_infinite())
    );
    assert_eq!(
        solve(&good, Some(&[0.0; 5]), GENEROUS),
        Err(SolveError::WrongJointCount {
            expected: 6,
            got: 5
        })
    );
    assert!(matches!(
        solve(&good, Some(&[0.0, 0.0, 9.0, 0.0, 0.0, 0.0]), GENEROUS),
        Err(SolveError::OutOfRange { joint: 2, .. })
    ));
    assert!(matches!(
        solve(
            &good,
            Some(&[0.0, 0.0, 0.0, f64::INFINITY, 0.0, 0.0]),
            GENEROUS
        ),
        Err(SolveError::NonFinite {
            what: "seed",
            index: Some(3),
            ..
        })
    ));
    for (options, setting) in [
        (
            PoseOptions {
                tolerance: 0.0,
                ..GENEROUS
            },
            "tolerance",
        ),
        (
            PoseOptions {
                tolerance: f64::NAN,
                ..GENEROUS
            },
            "tolerance",
        ),
        (
            PoseOptions {
                timeout: Duration::ZERO,
                ..GENEROUS
            },
            "timeout",
        ),
        (
            PoseOptions {
                max_iterations: 0,
                ..GENEROUS
            },
            "max_iterations",
        ),
    ] {
        assert!(
            matches!(solve(&good, None, options), Err(SolveError::InvalidSetting { setting: s, .. }) if s == setting),
            "{setting}"
        );
    }
    // A rotation a hair off orthonormal (six printed decimals) is accepted.
    let mut rounded = good;
    rounded
        .rotation
        .iter_mut()
        .for_each(|x| *x = (*x * 1e6).round() / 1e6);
    assert!(solve(&rounded, None, GENEROUS).unwrap().converged());
}

/// On a redundant arm the null-space objectives choose among the solutions: a posture pull
/// towards the seed ends nearer the seed than the plain iterations, and limit avoidance
/// ends farther from the limits; every answer still reaches its target.
#[test]
fn null_space_objectives_choose_among_the_solutions_of_a_redundant_arm() {
    use ikd_solver::{Posture, Redundancy, MAX_JOINTS};
    let robot = profile("panda");
    let solver = robot.solver();
    let n = solver.joints();
    let limits = solver.limits().joints();
    let mut ws = solver.pose_workspace();
    let mut rng = rng(17);
    let options = PoseOptions {
        max_restarts: 0,
        ..GENEROUS
    };
    let (mut plain_distance, mut posture_distance) = (0.0, 0.0);
    let (mut plain_margin, mut avoiding_margin) = (0.0, 0.0);
    let margin = |q: &[f64]| {
        q.iter()
            .zip(limits)
            .map(|(q, l)| {
                let (lo, hi) = l.position.unwrap();
                (q - lo).min(hi - q) / (hi - lo)
            })
            .fold(f64::INFINITY, f64::min)
    };
    let mut compared = 0;
    for _ in 0..60 {
        let q = random_q(solver, &mut rng);
        let target = fk(solver, &q);
        let seed: Vec<f64> = q
            .iter()
            .zip(limits)
            .map(|(x, l)| {
                let (lo, hi) = l.position.unwrap();
                (x + rng.random_range(-0.3..0.3)).clamp(lo, hi)
            })
            .collect();
        let mut q_rest = [0.0; MAX_JOINTS];
        q_rest[..n].copy_from_slice(&seed);
        let plain = *robot.defaults();
        let toward_seed = StepSettings {
            redundancy: Redundancy {
                posture: Some(Posture { q_rest, gain: 1.0 }),
                ..Redundancy::NONE
            },
            ..plain
        };
        let avoiding = StepSettings {
            redundancy: Redundancy {
                limit_avoidance: 0.05,
                ..Redundancy::NONE
            },
            ..plain
        };
        let request = PoseRequest {
            target: &target,
            seed: Some(&seed),
            options,
        };
        let mut solve = |settings: &StepSettings| {
            let report = *solver.solve_pose(&mut ws, &request, settings).unwrap();
            report.converged().then(|| {
                check_solution(&robot, &target, &report, options.tolerance);
                report.q().to_vec()
            })
        };
        let (a, b, c) = (solve(&plain), solve(&toward_seed), solve(&avoiding));
        let (Some(a), Some(b), Some(c)) = (a, b, c) else {
            continue;
        };
        compared += 1;
        let distance = |q: &[f64]| {
            q.iter()
                .zip(&seed)
                .map(|(x, s)| (x - s).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        plain_distance += distance(&a);
        posture_distance += distance(&b);
        plain_margin += margin(&a);
        avoiding_margin += margin(&c);
    }
    assert!(compared >= 40, "{compared} targets solved by all three");
    assert!(
        posture_distance < plain_distance,
        "mean distance to the seed: {} with the posture, {} without",
        posture_distance / compared as f64,
        plain_distance / compared as f64
    );
    assert!(
        avoiding_margin > plain_margin,
        "mean margin to the limits: {} with limit avoidance, {} without",
        avoiding_margin / compared as f64,
        plain_margin / compared as f64
    );
}
