//! Pose solves over IPC against real `ikd serve` processes: a served solve reaches its target
//! within the joint limits and equals the in-process solve bit for bit; bad requests get their
//! statuses; a full queue answers busy; steps keep being answered while pose solves run.
//! (Protocol faults the client library never sends, a wrong version or wake code, are
//! `ikd-service`'s unit tests of the same answer.)

mod service_support;

use ikd_client::wire::codes::{status, stop};
use ikd_client::wire::PoseRequest;
use ikd_client::{pose_request, ClientError, ClientOptions, WaitStrategy};
use ikd_codec::pose_report_from_response;
use ikd_model::{ChainData, Pose};
use ikd_profile::Robot;
use service_support::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

/// A budget no solve of these tests reaches (granted with `--pose-max-ms`): the solves end
/// converged or out of restarts, never by the clock, so a served one can equal one in process.
const UNHURRIED_MS: f64 = 20_000.0;
const SERVE_UNHURRIED: [&str; 2] = ["--pose-max-ms", "20000"];

/// Joint positions spread over the ranges (a fixed sequence: the test is repeatable).
fn joint_samples(robot: &Robot, count: usize) -> Vec<Vec<f64>> {
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut unit = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..count)
        .map(|_| {
            robot
                .solver()
                .limits()
                .joints()
                .iter()
                .map(|limit| {
                    let (lower, upper) = limit.position.unwrap_or((-3.0, 3.0));
                    // Away from the bounds, where every target has room around it.
                    lower + (0.15 + 0.7 * unit()) * (upper - lower)
                })
                .collect()
        })
        .collect()
}

fn fk(robot: &Robot, q: &[f64]) -> Pose {
    let chain = robot.chain();
    chain.forward_kinematics(q, &mut ChainData::new(chain))
}

/// A pose request for `target` that only restarts and convergence end.
fn unhurried(target: &Pose, seed: Option<&[f64]>) -> PoseRequest {
    let mut req = pose_request(
        [target.position.x, target.position.y, target.position.z],
        target.rotation_rows(),
        seed,
    )
    .unwrap();
    req.timeout_ms = UNHURRIED_MS;
    req.max_restarts = 40;
    req
}

/// The same request solved in this process, from a fresh workspace with the profile's settings.
fn in_process(robot: &Robot, req: &PoseRequest) -> ikd_solver::PoseReport {
    let target = ikd_codec::pose_target(req);
    let n = req.n_joints as usize;
    let request = ikd_solver::PoseRequest {
        target: &target,
        seed: (n > 0).then(|| &req.seed[..n]),
        options: ikd_codec::pose_options(req, Duration::from_secs_f64(UNHURRIED_MS / 1e3)),
    };
    let solver = robot.solver();
    *solver
        .solve_pose(&mut solver.pose_workspace(), &request, robot.defaults())
        .unwrap()
}

#[test]
fn a_served_pose_solve_reaches_its_target_and_equals_the_in_process_one() {
    let sandbox = Sandbox::new();
    let server = sandbox.spawn_serve_with(&["arm=irb2000", "left=tr400"], &SERVE_UNHURRIED);
    server.wait_until_serving(&sandbox, "arm");
    server.wait_until_serving(&sandbox, "left");
    for (instance, profile) in [("arm", "irb2000"), ("left", "tr400")] {
        let robot = sandbox.robot(profile);
        let mut client = sandbox.client(instance);
        let samples = joint_samples(&robot, 6);
        for (i, q) in samples.iter().enumerate() {
            let target = fk(&robot, q);
            // Half from the middle of the ranges, half from a seed near the answer.
            let seed: Vec<f64> = q.iter().map(|qj| qj + 0.2).collect();
            let req = unhurried(&target, (i % 2 == 1).then_some(seed.as_slice()));
            let resp = client
                .ik(&req)
                .unwrap_or_else(|e| panic!("{instance} #{i}: {e}"));
            let served = pose_report_from_response(&resp).expect("a stop reason");
            let expected = in_process(&robot, &req);
            assert_eq!(
                (served.q, served.stop, served.iterations, served.restarts),
                (
                    expected.q,
                    expected.stop,
                    expected.iterations,
                    expected.restarts
                ),
                "{instance} #{i}: the served solve differs from the in-process one"
            );
            assert_eq!(
                (
                    served.position_error.to_bits(),
                    served.rotation_error.to_bits()
                ),
                (
                    expected.position_error.to_bits(),
                    expected.rotation_error.to_bits()
                )
            );
            assert!(
                resp.converged == 1 && resp.stop == stop::CONVERGED,
                "{instance} #{i}"
            );
            let solved = fk(&robot, served.q());
            let position = (solved.position - target.position).norm();
            assert!(
                position <= req.tolerance * (1.0 + 1e-9),
                "{instance} #{i}: tip {position} m from the target"
            );
            if robot.solver().rows() == 6 {
                let cos = ((solved.rotation.transpose() * target.rotation).trace() - 1.0) / 2.0;
                let angle = cos.clamp(-1.0, 1.0).acos();
                assert!(
                    angle <= 2.0 * req.tolerance,
                    "{instance} #{i}: {angle} rad off"
                );
            }
            robot
                .solver()
                .limits()
                .check_position(served.q())
                .unwrap_or_else(|e| panic!("{instance} #{i}: {e}"));
            // Asked again, the same answer.
            let again = client.ik(&req).unwrap();
            assert_eq!((again.q, again.iterations), (resp.q, resp.iterations));
        }
    }
}

/// What a pose request with one field spoiled is answered.
fn refusal(client: &mut ikd_client::Client, req: &PoseRequest) -> (u32, String) {
    match client.ik(req) {
        Err(ClientError::Rejected { status, detail }) => (status, detail),
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn bad_pose_requests_get_their_status_and_leave_the_server_serving() {
    let sandbox = Sandbox::new();
    let server = sandbox.serve(&["left=tr400"]);
    let robot = sandbox.robot("tr400");
    let mut client = sandbox.client("left");
    let good = unhurried(&fk(&robot, &TR400_Q), None);
    let spoilt = |f: &dyn Fn(&mut PoseRequest)| {
        let mut req = good;
        f(&mut req);
        req
    };
    let cases: Vec<(PoseRequest, u32, &str)> = vec![
        (
            spoilt(&|r| r.position[1] = f64::NAN),
            status::NON_FINITE,
            "position",
        ),
        (
            spoilt(&|r| r.rotation[4] = f64::INFINITY),
            status::NON_FINITE,
            "rotation",
        ),
        (
            spoilt(&|r| r.rotation[0] = 2.0),
            status::INVALID_SETTING,
            "rotation",
        ),
        (
            spoilt(&|r| r.n_joints = 3),
            status::WRONG_JOINT_COUNT,
            "n_joints is 3",
        ),
        (
            spoilt(&|r| r.n_joints = 99),
            status::WRONG_JOINT_COUNT,
            "n_joints is 99",
        ),
        (
            spoilt(&|r| {
                r.n_joints = 5;
                r.seed[..5].copy_from_slice(&TR400_Q);
                r.seed[1] = 2.0;
            }),
            status::OUT_OF_RANGE,
            "outside its range",
        ),
        (
            spoilt(&|r| {
                r.n_joints = 5;
                r.seed[2] = f64::NAN;
            }),
            status::NON_FINITE,
            "seed",
        ),
        (
            spoilt(&|r| r.tolerance = 0.0),
            status::INVALID_SETTING,
            "tolerance",
        ),
        (
            spoilt(&|r| r.tolerance = -1e-3),
            status::INVALID_SETTING,
            "tolerance",
        ),
        (
            spoilt(&|r| r.timeout_ms = 0.0),
            status::INVALID_SETTING,
            "timeout_ms",
        ),
        (
            spoilt(&|r| r.timeout_ms = f64::NAN),
            status::NON_FINITE,
            "timeout_ms",
        ),
        (
            spoilt(&|r| r.max_iterations = 0),
            status::INVALID_SETTING,
            "max_iterations",
        ),
    ];
    for (req, code, words) in &cases {
        let (got, detail) = refusal(&mut client, req);
        assert_eq!(
            status::name(got),
            status::name(*code),
            "{words}: detail {detail:?}"
        );
        assert!(detail.contains(words), "{detail:?} does not name {words}");
        assert!(!detail.contains('\n'), "{detail:?}");
    }
    // Still serving poses and steps.
    assert_eq!(client.ik(&good).unwrap().stop, stop::CONVERGED);
    client
        .step(&ikd_client::step_request(&TR400_Q, &TR400_DX).unwrap())
        .unwrap();
    drop(server);
}

/// A target no TR400 reaches: its solves run until their budget is spent.
fn unreachable(budget_ms: f64) -> PoseRequest {
    let mut req = pose_request(
        [10.0, 0.0, 0.0],
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        None,
    )
    .unwrap();
    req.timeout_ms = budget_ms;
    req
}

fn patient(sandbox: &Sandbox) -> ClientOptions {
    ClientOptions {
        timeout: Duration::from_secs(10),
        ..sandbox.options(WaitStrategy::default())
    }
}

#[test]
fn a_full_pose_queue_answers_busy() {
    let sandbox = Sandbox::new();
    let server = sandbox.spawn_serve_with(
        &["left=tr400"],
        &["--pose-workers", "1", "--pose-queue", "1"],
    );
    server.wait_until_serving(&sandbox, "left");
    // One solving, one queued: of four clients asking at once, at least two are turned away.
    let busy = AtomicUsize::new(0);
    let solved = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..4 {
            scope.spawn(|| {
                let mut client = ikd_client::Client::connect("left", patient(&sandbox)).unwrap();
                match client.ik(&unreachable(400.0)) {
                    Ok(resp) => {
                        assert_eq!(resp.stop, stop::TIMED_OUT);
                        solved.fetch_add(1, Ordering::Relaxed);
                    }
                    Err(ClientError::Rejected {
                        status: code,
                        detail,
                    }) => {
                        assert_eq!(code, status::BUSY, "{detail}");
                        assert!(detail.contains("1 pose requests are waiting"), "{detail}");
                        busy.fetch_add(1, Ordering::Relaxed);
                    }
                    Err(e) => panic!("{e}"),
                }
            });
        }
    });
    let (busy, solved) = (busy.into_inner(), solved.into_inner());
    assert_eq!(busy + solved, 4);
    assert!(busy >= 1 && solved >= 1, "busy {busy}, solved {solved}");
    drop(server);
}

#[test]
fn steps_are_answered_while_pose_solves_run() {
    let sandbox = Sandbox::new();
    let server = sandbox.serve(&["left=tr400", "right=tr400"]);
    let stop_posing = AtomicBool::new(false);
    let posed = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        scope.spawn(|| {
            let mut client = ikd_client::Client::connect("right", patient(&sandbox)).unwrap();
            while !stop_posing.load(Ordering::Relaxed) {
                let resp = client.ik(&unreachable(50.0)).unwrap();
                assert_eq!(resp.stop, stop::TIMED_OUT);
                posed.fetch_add(1, Ordering::Relaxed);
            }
        });
        let mut client = sandbox.client("left");
        let req = ikd_client::step_request(&TR400_Q, &TR400_DX).unwrap();
        // Until several pose solves have run (at least 1.5 s), one step a millisecond.
        let start = std::time::Instant::now();
        let mut steps = 0;
        while posed.load(Ordering::Relaxed) < 4 || start.elapsed() < Duration::from_millis(1500) {
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "pose solves did not run"
            );
            client
                .step(&req)
                .unwrap_or_else(|e| panic!("step {steps} while pose solves ran: {e}"));
            steps += 1;
            std::thread::sleep(Duration::from_millis(1));
        }
        stop_posing.store(true, Ordering::Relaxed);
    });
    assert!(posed.into_inner() >= 4);
    drop(server);
}
