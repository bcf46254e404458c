//! `ikd serve` answering real clients: concurrent steps on several instances equal the
//! in-process solver bit for bit, `ikd call` prints like `ikd solve`, refusals carry their
//! status, and a flood of garbage leaves the server serving.

mod service_support;

use ikd_client::wire::codes::{overrides, status};
use ikd_client::wire::StepRequest;
use ikd_client::{step_request, WaitStrategy};
use ikd_codec::report_from_response;
use ikd_profile::Robot;
use ikd_solver::{StepInput, StepReport};
use service_support::*;
use std::time::Duration;

/// One answered step: what was asked, and what came back.
struct Exchange {
    instance_seq: u64,
    q: Vec<f64>,
    dx: Vec<f64>,
    report: StepReport,
}

/// Steps `instance` `steps` times along the trajectory its own answers give (q += dq).
fn fly(
    sandbox: &Sandbox,
    instance: &str,
    q0: &[f64],
    dx: &[f64],
    steps: usize,
    wait: WaitStrategy,
) -> Vec<Exchange> {
    let mut client = ikd_client::Client::connect(instance, sandbox.options(wait)).unwrap();
    let mut q = q0.to_vec();
    (0..steps)
        .map(|_| {
            let resp = client.step(&step_request(&q, dx).unwrap()).unwrap();
            let report = report_from_response(&resp);
            let asked = q.clone();
            for (qj, dqj) in q.iter_mut().zip(report.dq()) {
                *qj += dqj;
            }
            Exchange {
                instance_seq: resp.instance_seq,
                q: asked,
                dx: dx.to_vec(),
                report,
            }
        })
        .collect()
}

/// Replays an instance's steps in the order the server computed them (its solver warm-starts
/// from the previous step) and checks every report bit for bit.
fn assert_replay_matches(robot: &Robot, mut exchanges: Vec<Exchange>) {
    exchanges.sort_by_key(|e| e.instance_seq);
    let mut ws = robot.solver().workspace();
    for e in &exchanges {
        let input = StepInput {
            q: &e.q,
            dx: &e.dx,
            dt: robot.dt(),
        };
        let expected = robot
            .solver()
            .step(&mut ws, &input, robot.defaults())
            .unwrap();
        assert_eq!(
            &e.report,
            expected,
            "step #{} of {}",
            e.instance_seq,
            robot.name()
        );
    }
}

/// The numbers of the array `key` in a JSON text, parsed exactly (serde_json's own float
/// parsing may be off by an ulp; its printing is exact).
fn json_floats(json: &str, key: &str) -> Vec<f64> {
    let start = json.find(&format!("\"{key}\":[")).expect("the key") + key.len() + 4;
    let end = start + json[start..].find(']').expect("the array's end");
    json[start..end]
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect()
}

#[test]
fn concurrent_clients_on_three_instances_match_the_solver_and_ikd_call_matches_ikd_solve() {
    let sandbox = Sandbox::new();
    let _server = sandbox.serve(&["left=tr400", "right=tr400", "arm=irb2000", "probe=tr400"]);
    let steps = 300;
    let (left, right, arm, calls) = std::thread::scope(|s| {
        let sb = &sandbox;
        let left_a = s.spawn(move || {
            fly(
                sb,
                "left",
                &TR400_Q,
                &TR400_DX,
                steps,
                WaitStrategy::default(),
            )
        });
        let left_b = s.spawn(move || {
            fly(
                sb,
                "left",
                &TR400_Q,
                &[0.001, 0.0, -0.001, 0.0, 0.0],
                steps,
                WaitStrategy::Event,
            )
        });
        let right =
            s.spawn(move || fly(sb, "right", &TR400_Q, &TR400_DX, steps, WaitStrategy::Spin));
        let arm = s.spawn(move || fly(sb, "arm", &IRB_Q, &IRB_DX, steps, WaitStrategy::default()));
        // `ikd call` processes, one after another, on an instance nobody else steps.
        let calls = s.spawn(move || {
            (0..4)
                .map(|i| {
                    let mut q = TR400_Q;
                    q[4] += 0.1 * f64::from(i);
                    let q_arg = q.map(|x| x.to_string()).join(",");
                    let out = sb
                        .ikd(&[
                            "call",
                            "probe",
                            "--q",
                            &q_arg,
                            "--dx",
                            "0,0,0,0.0007,0.0017",
                            "--json",
                        ])
                        .output()
                        .unwrap();
                    assert!(
                        out.status.success(),
                        "{}",
                        String::from_utf8_lossy(&out.stderr)
                    );
                    (q, String::from_utf8(out.stdout).unwrap())
                })
                .collect::<Vec<_>>()
        });
        let mut left = left_a.join().unwrap();
        left.extend(left_b.join().unwrap());
        (
            left,
            right.join().unwrap(),
            arm.join().unwrap(),
            calls.join().unwrap(),
        )
    });
    let tr400 = sandbox.robot("tr400");
    assert_replay_matches(&tr400, left);
    assert_replay_matches(&tr400, right);
    assert_replay_matches(&sandbox.robot("irb2000"), arm);

    // The probe's server-side workspace saw exactly these calls, in this order; an in-process
    // `ikd solve` starts cold each time, so compare with a replay, then the printing itself.
    let mut ws = tr400.solver().workspace();
    for (q, printed) in calls {
        let input = StepInput {
            q: &q,
            dx: &TR400_DX,
            dt: tr400.dt(),
        };
        let expected = tr400
            .solver()
            .step(&mut ws, &input, tr400.defaults())
            .unwrap();
        assert_eq!(json_floats(&printed, "dq"), expected.dq(), "{printed}");
    }
}

#[test]
fn ikd_call_prints_exactly_what_ikd_solve_prints() {
    let sandbox = Sandbox::new();
    let _server = sandbox.serve(&["left=tr400"]);
    let q = "0,-0.1,0.1,-0.1,1.5";
    let dx = "0,0,0,0.0007,0.0017";
    // Each call is the first step of its (fresh) instance's workspace: restart per case.
    for extra in [
        &[][..],
        &["--json"],
        &["--mode", "dls", "--lambda", "0.05", "--json"],
    ] {
        let solve = sandbox
            .ikd(&[&["solve", "tr400", "--q", q, "--dx", dx][..], extra].concat())
            .output()
            .unwrap();
        let server = sandbox.serve(&["fresh=tr400"]);
        let call = sandbox
            .ikd(&[&["call", "fresh", "--q", q, "--dx", dx][..], extra].concat())
            .output()
            .unwrap();
        drop(server);
        assert!(
            solve.status.success() && call.status.success(),
            "{}",
            String::from_utf8_lossy(&call.stderr)
        );
        assert_eq!(
            String::from_utf8_lossy(&call.stdout),
            String::from_utf8_lossy(&solve.stdout),
            "{extra:?}"
        );
    }
    // A refusal is one line on stderr naming the status.
    let out = sandbox
        .ikd(&["call", "left", "--q", "0,0,0,0,9", "--dx", dx])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("out_of_range") && stderr.contains("q[4]=9"),
        "{stderr}"
    );
}

#[test]
fn each_bad_input_gets_its_status_and_the_others_are_still_served() {
    let sandbox = Sandbox::new();
    let _server = sandbox.serve(&["left=tr400", "arm=irb2000"]);
    let mut client = sandbox.client("left");
    let good = step_request(&TR400_Q, &TR400_DX).unwrap();
    let with = |f: fn(&mut StepRequest)| {
        let mut r = good;
        f(&mut r);
        r
    };
    let cases = [
        (with(|r| r.n_joints = 6), status::WRONG_JOINT_COUNT),
        (with(|r| r.n_rows = 4), status::WRONG_TASK_SIZE),
        (with(|r| r.q[1] = f64::NAN), status::NON_FINITE),
        (with(|r| r.dx[4] = f64::NEG_INFINITY), status::NON_FINITE),
        (with(|r| r.dt = f64::NAN), status::NON_FINITE),
        (with(|r| r.mode = 4), status::UNKNOWN_MODE),
        (with(|r| r.q[4] = 3.5), status::OUT_OF_RANGE),
        (with(|r| r.dt = -0.01), status::INVALID_SETTING),
        (
            with(|r| {
                r.overrides = overrides::LAMBDA;
                r.lambda = -0.1
            }),
            status::INVALID_SETTING,
        ),
        (
            with(|r| {
                r.overrides = overrides::LAMBDA_MAX;
                r.lambda_max = -1.0
            }),
            status::INVALID_SETTING,
        ),
        (
            with(|r| {
                r.overrides = overrides::EPSILON;
                r.epsilon = 0.0
            }),
            status::INVALID_SETTING,
        ),
        (
            with(|r| {
                r.overrides = overrides::WEIGHTS;
                r.weights = [1.0, 0.0, 1.0, 1.0, 1.0, 1.0]
            }),
            status::INVALID_SETTING,
        ),
        (
            with(|r| {
                r.overrides = overrides::W_MIN;
                r.w_min = 1.5
            }),
            status::INVALID_SETTING,
        ),
        (
            with(|r| {
                r.overrides = overrides::LAMBDA | overrides::LAMBDA_MAX;
                r.lambda = 0.1;
                r.lambda_max = 0.1
            }),
            status::INVALID_SETTING,
        ),
        (with(|r| r.overrides = 1 << 20), status::INVALID_SETTING),
        (
            with(|r| {
                r.overrides = overrides::WEIGHTED;
                r.weighted_mask = 1 << 5
            }),
            status::INVALID_SETTING,
        ),
        (
            with(|r| {
                r.overrides = overrides::LAMBDA;
                r.lambda = f64::INFINITY
            }),
            status::NON_FINITE,
        ),
    ];
    let mut other = sandbox.client("arm");
    let arm_req = step_request(&IRB_Q, &IRB_DX).unwrap();
    for (req, code) in cases {
        let err = client.step(&req).unwrap_err();
        assert_eq!(err.status(), Some(code), "{err}");
        assert!(!err.to_string().is_empty());
        other
            .step(&arm_req)
            .expect("the other instance is served meanwhile");
    }
    client
        .step(&good)
        .expect("a good request after the bad ones");
}

/// xorshift64*: a small deterministic generator (the flood needs variety, not quality).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    /// A number in [-4, 4), or half the time one of the values that break naive code.
    fn number(&mut self) -> f64 {
        const SPECIAL: [f64; 8] = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            1e308,
            -1e-308,
            f64::MIN_POSITIVE,
        ];
        if self.chance(50) {
            SPECIAL[self.below(SPECIAL.len() as u64) as usize]
        } else {
            (self.next() >> 11) as f64 / (1u64 << 53) as f64 * 8.0 - 4.0
        }
    }
}

/// A request with every field drawn at random (counts mostly right, so that many requests
/// get deep into the checks and some through to the solver).
fn garbage(rng: &mut Rng) -> StepRequest {
    let mut r = StepRequest::zeroed();
    r.n_joints = if rng.chance(80) { 5 } else { rng.next() as u32 };
    r.n_rows = if rng.chance(80) { 5 } else { rng.next() as u32 };
    r.mode = rng.below(6) as u32;
    r.overrides = if rng.chance(70) {
        rng.below(64) as u32
    } else {
        rng.next() as u32
    };
    r.weighted_mask = rng.next() as u32;
    r._pad0 = rng.next() as u32;
    r.dt = if rng.chance(50) { 0.0 } else { rng.number() };
    r.lambda = rng.number();
    r.lambda_max = rng.number();
    r.epsilon = rng.number();
    r.w_min = rng.number();
    r.weights.iter_mut().for_each(|w| *w = rng.number());
    r.dx.iter_mut().for_each(|x| *x = rng.number() * 1e-3);
    r.q.iter_mut().for_each(|x| *x = rng.number() * 0.5);
    r
}

#[test]
fn a_flood_of_random_requests_leaves_the_server_serving() {
    let sandbox = Sandbox::new();
    let mut server = sandbox.serve(&["left=tr400", "right=tr400"]);
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut flood =
        ikd_client::Client::connect("left", sandbox.options(WaitStrategy::Spin)).unwrap();
    let mut answered = [0usize; 2];
    for _ in 0..20_000 {
        match flood.step(&garbage(&mut rng)) {
            Ok(_) => answered[0] += 1,
            Err(e) if e.status().is_some() => answered[1] += 1,
            Err(e) => panic!("the server stopped answering: {e}\n{}", server.log()),
        }
    }
    assert!(answered[0] > 0 && answered[1] > 0, "{answered:?}");
    assert!(server.is_running());
    let mut client = sandbox.client("right");
    client
        .step(&step_request(&TR400_Q, &TR400_DX).unwrap())
        .unwrap();
    flood
        .step(&step_request(&TR400_Q, &TR400_DX).unwrap())
        .unwrap();
    // The summary line counts what the flood did.
    std::thread::sleep(Duration::from_millis(1200));
    assert!(server.log().contains("solve latency"), "{}", server.log());
}
