//! The server loop and the Rust client in one process (server on its own thread), each test
//! in its own iceoryx2 namespace.

mod support;

use ikd_client::{step_request, Client, ClientError, ClientOptions, Namespace, WaitStrategy};
use ikd_service::{serve, InstanceSpec, ServeConfig, ServeError};
use ikd_solver::{Overrides, StepInput};
use ikd_wire::codes::status;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};
use support::{tr400, Running};

fn namespace() -> Namespace {
    Namespace::unique("ikdsvc").unwrap()
}

fn config(ns: &Namespace, names: &[&str]) -> ServeConfig {
    let robot = tr400();
    let instances = names
        .iter()
        .map(|n| InstanceSpec {
            name: n.to_string(),
            robot: Arc::clone(&robot),
        })
        .collect();
    let mut c = ServeConfig::new(instances);
    c.iceoryx = Some(ns.config().clone());
    c
}

fn options(ns: &Namespace, wait: WaitStrategy) -> ClientOptions {
    ClientOptions {
        timeout: Duration::from_secs(2),
        wait,
        iceoryx: Some(ns.config().clone()),
    }
}

const Q: [f64; 5] = [0.0, -0.1, 0.1, -0.1, std::f64::consts::FRAC_PI_2 - 0.4];
const DX: [f64; 5] = [0.0, 0.0, 0.0, 0.0007, 0.0017];

#[test]
fn steps_equal_the_in_process_solver_for_every_wait_strategy() {
    let ns = namespace();
    let server = Running::start(config(&ns, &["left", "right"]));
    let robot = tr400();
    let mut ws = robot.solver().workspace();
    for wait in [
        WaitStrategy::Spin,
        WaitStrategy::Event,
        WaitStrategy::default(),
    ] {
        let mut client = Client::connect("right", options(&ns, wait)).unwrap();
        let mut q = Q;
        for _ in 0..50 {
            let resp = client.step(&step_request(&q, &DX).unwrap()).unwrap();
            let input = StepInput {
                q: &q,
                dx: &DX,
                dt: robot.dt(),
            };
            let expected = *robot
                .solver()
                .step(&mut ws, &input, robot.defaults())
                .unwrap();
            assert_eq!(ikd_codec::report_from_response(&resp), expected);
            for (qj, dqj) in q.iter_mut().zip(expected.dq()) {
                *qj += dqj;
            }
        }
    }
    let reports = server.stop();
    assert_eq!(reports[1].name, "right");
    assert_eq!(reports[1].stats.ok(), 150);
}

#[test]
fn overrides_reach_the_solver() {
    let ns = namespace();
    let _server = Running::start(config(&ns, &["left"]));
    let robot = tr400();
    let mut ws = robot.solver().workspace();
    let o = Overrides {
        mode: Some(ikd_solver::Mode::Dls),
        lambda: Some(0.05),
        ..Default::default()
    };
    let mut req = step_request(&Q, &DX).unwrap();
    ikd_codec::encode_overrides(&o, &mut req);
    req.dt = 0.02;
    let mut client = Client::connect("left", options(&ns, WaitStrategy::default())).unwrap();
    let resp = client.step(&req).unwrap();
    let settings = o.apply(robot.defaults()).unwrap();
    let input = StepInput {
        q: &Q,
        dx: &DX,
        dt: 0.02,
    };
    let expected = *robot.solver().step(&mut ws, &input, &settings).unwrap();
    assert_eq!(ikd_codec::report_from_response(&resp), expected);
    assert_eq!(resp.lambda, 0.05);
}

/// The redundancy overrides (joint weights, limit avoidance, posture) reach the solver, and
/// the answer's task and null-space parts are the in-process step's.
#[test]
fn redundancy_overrides_reach_the_solver() {
    let ns = namespace();
    let mut config = config(&ns, &[]);
    let robot = support::profile("panda");
    config.instances.push(InstanceSpec {
        name: "arm".to_string(),
        robot: Arc::clone(&robot),
    });
    let _server = Running::start(config);
    let q = [0.1, -0.3, 0.2, -2.2, 0.1, 2.0, 0.8];
    let dx = [0.001, -0.002, 0.0015, 0.002, -0.001, 0.003];
    let mut weights = [1.0; ikd_solver::MAX_JOINTS];
    weights[4..7].fill(0.5);
    let mut q_rest = [0.0; ikd_solver::MAX_JOINTS];
    q_rest[3] = -1.5;
    let o = Overrides {
        joint_weights: Some(weights),
        limit_avoidance: Some(2.0),
        posture: Some(ikd_solver::Posture { q_rest, gain: 3.0 }),
        ..Default::default()
    };
    let mut req = step_request(&q, &dx).unwrap();
    ikd_codec::encode_overrides(&o, &mut req);
    let mut client = Client::connect("arm", options(&ns, WaitStrategy::default())).unwrap();
    let resp = client.step(&req).unwrap();
    let settings = o.apply(robot.defaults()).unwrap();
    let input = StepInput {
        q: &q,
        dx: &dx,
        dt: robot.dt(),
    };
    let mut ws = robot.solver().workspace();
    let expected = *robot.solver().step(&mut ws, &input, &settings).unwrap();
    let report = ikd_codec::report_from_response(&resp);
    assert_eq!(report, expected);
    assert!(report.dq_null().iter().any(|&x| x != 0.0));
    assert_eq!(report.joint_weights()[4], 0.5);
}

#[test]
fn refusals_carry_their_status_and_the_server_keeps_serving() {
    let ns = namespace();
    let _server = Running::start(config(&ns, &["left"]));
    let mut client = Client::connect("left", options(&ns, WaitStrategy::default())).unwrap();
    let good = step_request(&Q, &DX).unwrap();
    let mut cases: Vec<(StepRequest_, u32)> = Vec::new();
    type StepRequest_ = ikd_wire::StepRequest;
    let mut bad = |f: &dyn Fn(&mut StepRequest_), code| {
        let mut r = good;
        f(&mut r);
        cases.push((r, code));
    };
    bad(&|r| r.n_joints = 6, status::WRONG_JOINT_COUNT);
    bad(&|r| r.n_rows = 6, status::WRONG_TASK_SIZE);
    bad(&|r| r.q[2] = f64::NAN, status::NON_FINITE);
    bad(&|r| r.dx[0] = f64::INFINITY, status::NON_FINITE);
    // Finite, but the step overflows: refused, never a NaN δq with status ok.
    bad(&|r| r.dx[..5].fill(1e308), status::NON_FINITE);
    bad(&|r| r.mode = 9, status::UNKNOWN_MODE);
    bad(&|r| r.q[4] = 7.0, status::OUT_OF_RANGE);
    bad(
        &|r| {
            r.overrides = ikd_wire::codes::overrides::LAMBDA;
            r.lambda = -1.0
        },
        status::INVALID_SETTING,
    );
    for (req, code) in cases {
        let err = client.step(&req).unwrap_err();
        assert_eq!(err.status(), Some(code), "{err}");
    }
    assert!(client.step(&good).is_ok());
}

#[test]
fn discovery_lists_the_instances() {
    let ns = namespace();
    let _server = Running::start(config(&ns, &["left", "right"]));
    let client = Client::connect("left", options(&ns, WaitStrategy::default())).unwrap();
    let d = client.describe().unwrap();
    assert_eq!((d.name.as_str(), d.profile.as_str()), ("left", "tr400"));
    assert_eq!(d.task[3], "ang y tool");
    assert_eq!(d.joints.len(), 5);
    let urdf_names = ["joint_1", "joint_2", "joint_3", "joint_4", "joint_5"];
    assert_eq!(d.joint_names, urdf_names);
    let all = ikd_client::list_instances(&options(&ns, WaitStrategy::Event)).unwrap();
    let names: Vec<_> = all.iter().map(|d| d.name.as_str()).collect();
    assert_eq!(names, ["left", "right"]);
}

#[test]
fn a_second_server_for_an_instance_is_refused() {
    let ns = namespace();
    let _server = Running::start(config(&ns, &["left"]));
    let shutdown = AtomicBool::new(false);
    let err = serve(config(&ns, &["other", "left"]), &shutdown).unwrap_err();
    assert!(
        matches!(&err, ServeError::AlreadyServed { instance, .. } if instance == "left"),
        "{err}"
    );
    let mut client = Client::connect("left", options(&ns, WaitStrategy::default())).unwrap();
    assert!(client.step(&step_request(&Q, &DX).unwrap()).is_ok());
}

#[test]
fn a_missing_server_is_reported_at_once() {
    let ns = namespace();
    // A timeout six times the bound below: a connect that waited for it, rather than finding
    // at once that no server is there, misses the bound by more than any scheduling delay of
    // a loaded machine, which a bound near the timeout would not tell apart.
    let mut opts = options(&ns, WaitStrategy::default());
    opts.timeout = Duration::from_secs(60);
    let start = Instant::now();
    let err = Client::connect("nobody", opts).err().unwrap();
    assert!(matches!(err, ClientError::NoServer { .. }), "{err}");
    assert!(
        start.elapsed() < Duration::from_secs(10),
        "{err} after {:?}",
        start.elapsed()
    );
}

/// A client speaking protocol version 2 through bare iceoryx2 ports, to send what the
/// client library never sends: unannounced requests, bad attach requests, boards of the wrong
/// type.
mod raw {
    use iceoryx2::port::notifier::Notifier;
    use iceoryx2::port::reader::EntryHandle;
    use iceoryx2::port::writer::EntryHandleMut;
    use iceoryx2::prelude::*;
    use iceoryx2::service::port_factory::{blackboard, event};
    use ikd_client::Namespace;
    use ikd_wire::{
        AttachRequest, AttachResponse, Boards, Endpoint, StepRequest, StepResponse, BOARD_KEY,
    };
    use std::time::{Duration, Instant};

    type Board = blackboard::PortFactory<ipc::Service, u64>;

    /// The boards of one reply tag, with the ports a client holds on them.
    pub struct RawBoards {
        pub request: EntryHandleMut<ipc::Service, u64, StepRequest>,
        pub reply: EntryHandle<ipc::Service, u64, StepResponse>,
        _writer: iceoryx2::port::writer::Writer<ipc::Service, u64>,
        _reader: iceoryx2::port::reader::Reader<ipc::Service, u64>,
        _boards: [Board; 2],
    }

    pub struct RawClient {
        names: Endpoint,
        notifier: Notifier<ipc::Service>,
        _request_ready: event::PortFactory<ipc::Service>,
        /// Dropped last: every port above belongs to it.
        pub node: Node<ipc::Service>,
    }

    fn create<T: ZeroCopySend + Copy + 'static>(
        node: &Node<ipc::Service>,
        name: &str,
        zero: T,
    ) -> Board {
        node.service_builder(&ServiceName::new(name).unwrap())
            .blackboard_creator::<u64>()
            .add::<T>(BOARD_KEY, zero)
            .create()
            .unwrap()
    }

    impl RawClient {
        pub fn open(ns: &Namespace, instance: &str) -> Self {
            let node = NodeBuilder::new()
                .config(ns.config())
                .create::<ipc::Service>()
                .unwrap();
            let names = Endpoint::step(instance).unwrap();
            let request_ready = node
                .service_builder(&ServiceName::new(&names.request_ready).unwrap())
                .event()
                .open()
                .unwrap();
            Self {
                notifier: request_ready.notifier_builder().create().unwrap(),
                _request_ready: request_ready,
                names,
                node,
            }
        }

        /// Creates the boards of `tag` as a client must.
        pub fn boards(&self, instance: &str, tag: u64) -> RawBoards {
            let names = Boards::of(instance, tag);
            let requests = create(&self.node, &names.request, StepRequest::zeroed());
            let replies = create(&self.node, &names.reply, StepResponse::zeroed());
            let writer = requests.writer_builder().create().unwrap();
            let reader = replies.reader_builder().create().unwrap();
            RawBoards {
                request: writer.entry::<StepRequest>(&BOARD_KEY).unwrap(),
                reply: reader.entry::<StepResponse>(&BOARD_KEY).unwrap(),
                _writer: writer,
                _reader: reader,
                _boards: [requests, replies],
            }
        }

        /// Creates `tag`'s boards with a `u64` on the request board instead of a request.
        pub fn wrong_request_board(&self, instance: &str, tag: u64) -> [Board; 2] {
            let names = Boards::of(instance, tag);
            [
                create(&self.node, &names.request, 0u64),
                create(&self.node, &names.reply, StepResponse::zeroed()),
            ]
        }

        pub fn notify(&self) {
            self.notifier
                .notify_with_custom_event_id(EventId::new(self.names.request_id))
                .unwrap();
        }

        /// Sends `req` to the attach service (announced or not) and polls for the answer.
        pub fn attach(&self, req: AttachRequest, announced: bool) -> AttachResponse {
            let attach = self
                .node
                .service_builder(&ServiceName::new(&self.names.rpc).unwrap())
                .request_response::<AttachRequest, AttachResponse>()
                .open()
                .unwrap();
            let port = attach.client_builder().create().unwrap();
            let pending = port.send_copy(req).unwrap();
            assert_eq!(pending.number_of_server_connections(), 1);
            if announced {
                self.notify();
            }
            let deadline = Instant::now() + Duration::from_secs(5);
            loop {
                if let Some(response) = pending.receive().unwrap() {
                    return *response.payload();
                }
                assert!(Instant::now() < deadline, "attach never answered");
                std::thread::sleep(Duration::from_millis(1));
            }
        }
    }

    impl RawBoards {
        /// Polls the reply board until it holds the answer to `seq`.
        pub fn reply_to(&self, seq: u64) -> StepResponse {
            let deadline = Instant::now() + Duration::from_secs(5);
            loop {
                let response = *self.reply.get();
                if response.seq == seq {
                    return response;
                }
                assert!(Instant::now() < deadline, "step {seq} never answered");
                std::thread::sleep(Duration::from_millis(1));
            }
        }
    }
}

fn attach_request(reply_tag: u64) -> ikd_wire::AttachRequest {
    ikd_wire::AttachRequest {
        version: ikd_wire::PROTOCOL_VERSION,
        wake: 0,
        reply_tag,
    }
}

/// Requests with no request-ready notification (as if it were lost): only the server's
/// periodic sweep can find them. An attach request and then a step on the client's boards
/// must both be answered whether the server sleeps between requests or keeps polling (then it
/// polls only the endpoints it expects requests from, and this one is not among them).
#[test]
fn a_request_whose_notification_is_lost_is_answered_by_the_sweep() {
    for spin in [Duration::ZERO, Duration::from_secs(60)] {
        let ns = namespace();
        let mut c = config(&ns, &["left", "right"]);
        c.spin = spin;
        c.sweep_interval = Duration::from_millis(10);
        let _server = Running::start(c);
        // Keeps a polling server polling, on the other endpoint.
        let mut busy = Client::connect("right", options(&ns, WaitStrategy::Spin)).unwrap();
        busy.step(&step_request(&Q, &DX).unwrap()).unwrap();
        let raw = raw::RawClient::open(&ns, "left");
        let tag = 0x7e57_0000_0001;
        let boards = raw.boards("left", tag);
        let attached = raw.attach(attach_request(tag), false);
        assert_eq!(attached.status, status::OK, "{}", attached.detail_str());
        let mut req = step_request(&Q, &DX).unwrap();
        req.seq = 7;
        req.reply_tag = tag;
        boards.request.update_with_copy(req);
        let response = boards.reply_to(7);
        assert_eq!(response.status, status::OK, "spin {spin:?}");
    }
}

/// A step request is answered once per `seq`, and only for a `seq` beyond the last answered
/// (docs/protocol.md): rewriting an old one is not a new step. A wake code beyond 2 is
/// refused (invalid_setting), the refusal written without a notification.
#[test]
fn each_seq_is_answered_once_and_an_unknown_wake_is_refused() {
    let ns = namespace();
    let mut c = config(&ns, &["left"]);
    c.sweep_interval = Duration::from_millis(10);
    let _server = Running::start(c);
    let raw = raw::RawClient::open(&ns, "left");
    let tag = 0x5e9_0000_0001;
    let boards = raw.boards("left", tag);
    assert_eq!(raw.attach(attach_request(tag), true).status, status::OK);
    let step = |seq: u64, wake: u32| {
        let mut req = step_request(&Q, &DX).unwrap();
        req.seq = seq;
        req.wake = wake;
        req.reply_tag = tag;
        boards.request.update_with_copy(req);
        raw.notify();
    };
    step(5, 0);
    let five = boards.reply_to(5);
    assert_eq!(five.status, status::OK);
    // Lower and equal seqs: the reply board keeps the answer to 5 through several sweeps.
    for old in [3, 5, 0] {
        step(old, 0);
        std::thread::sleep(Duration::from_millis(60));
        let reply = *boards.reply.get();
        assert_eq!(
            (reply.seq, reply.instance_seq),
            (5, five.instance_seq),
            "seq {old}"
        );
    }
    step(6, 7);
    let refused = boards.reply_to(6);
    assert_eq!(refused.status, status::INVALID_SETTING);
    assert!(
        refused.detail_str().contains("wake 7 is not"),
        "{}",
        refused.detail_str()
    );
    step(7, 0);
    assert_eq!(boards.reply_to(7).status, status::OK);
}

/// Every bad attach request gets its status and a detail, and the server keeps serving: a
/// wrong version (bad_version), reply tag 0, boards that do not exist or hold another type
/// (no_boards). Attaching twice under one tag is fine (a lost answer may be asked for again).
#[test]
fn bad_attach_requests_are_refused_with_their_status() {
    let ns = namespace();
    let _server = Running::start(config(&ns, &["left"]));
    let raw = raw::RawClient::open(&ns, "left");
    let refused = |req: ikd_wire::AttachRequest, expected: u32, says: &str| {
        let response = raw.attach(req, true);
        assert_eq!(
            (response.status, response.version, response.reply_tag),
            (expected, ikd_wire::PROTOCOL_VERSION, req.reply_tag)
        );
        let detail = response.detail_str();
        assert!(detail.contains(says), "{detail:?} should mention {says:?}");
    };
    let _boards = raw.boards("left", 0x10);
    let mut old = attach_request(0x10);
    old.version = 1;
    refused(old, status::BAD_VERSION, "version is 1");
    refused(attach_request(0), status::NO_BOARDS, "must not be 0");
    let mut loud = attach_request(0x10);
    loud.wake = 3;
    refused(loud, status::INVALID_SETTING, "wake 3 is not");
    // The detail says which board and what is wrong with it first (it is cut at 96 bytes).
    refused(
        attach_request(0x11),
        status::NO_BOARDS,
        "the request board: DoesNotExist",
    );
    let _wrong = raw.wrong_request_board("left", 0x12);
    refused(
        attach_request(0x12),
        status::NO_BOARDS,
        "entry 0 (StepRequest)",
    );

    for _ in 0..2 {
        assert_eq!(raw.attach(attach_request(0x10), true).status, status::OK);
    }
    let mut client = Client::connect("left", options(&ns, WaitStrategy::default())).unwrap();
    assert!(client.step(&step_request(&Q, &DX).unwrap()).is_ok());
}

/// An instance serves at most `max_clients` attached clients: one more is refused with
/// too_many_clients (the client library reports the status), and once a client has gone a
/// newcomer is attached in its place.
#[test]
fn attached_clients_are_limited_and_a_departed_one_makes_room() {
    let ns = namespace();
    let mut c = config(&ns, &["left"]);
    c.limits.max_clients = 2;
    let _server = Running::start(c);
    let opts = options(&ns, WaitStrategy::default());
    let mut first = Client::connect("left", opts.clone()).unwrap();
    let raw = raw::RawClient::open(&ns, "left");
    let boards = raw.boards("left", 0x20);
    assert_eq!(raw.attach(attach_request(0x20), true).status, status::OK);
    let _third_boards = raw.boards("left", 0x21);
    let full = raw.attach(attach_request(0x21), true);
    assert_eq!(full.status, status::TOO_MANY_CLIENTS);
    assert!(
        full.detail_str().contains("2 clients"),
        "{}",
        full.detail_str()
    );

    drop(boards);
    let mut third = Client::connect("left", opts).unwrap();
    assert!(third.step(&step_request(&Q, &DX).unwrap()).is_ok());
    assert!(first.step(&step_request(&Q, &DX).unwrap()).is_ok());
}

/// A client beyond `max_clients` that waits on events (it holds its attach port and a
/// response-ready listener while attached, as every client of the library does) still gets
/// to ask, and is told too_many_clients: the attach and response-ready services leave room
/// for the ports of more clients than may attach.
#[test]
fn a_client_beyond_max_clients_is_told_too_many_clients() {
    let ns = namespace();
    let mut c = config(&ns, &["left"]);
    c.limits.max_clients = 2;
    let _server = Running::start(c);
    for wait in [WaitStrategy::Event, WaitStrategy::default()] {
        let opts = options(&ns, wait);
        let mut attached: Vec<Client> = (0..2)
            .map(|_| Client::connect("left", opts.clone()).unwrap())
            .collect();
        for client in &mut attached {
            assert!(client.step(&step_request(&Q, &DX).unwrap()).is_ok());
        }
        let err = Client::connect("left", opts.clone())
            .and_then(|mut c| c.step(&step_request(&Q, &DX).unwrap()).map(|_| ()))
            .unwrap_err();
        assert!(
            matches!(&err, ClientError::Unusable { why, .. } if why.contains("too_many_clients")),
            "{err}"
        );
        for client in &mut attached {
            assert!(client.step(&step_request(&Q, &DX).unwrap()).is_ok());
        }
    }
}

/// A controller's steady rate makes the server anticipate its requests; pauses, bursts and
/// irregular gaps must all still be answered (a request outside its expected window is found
/// as any other).
#[test]
fn a_periodic_client_is_answered_through_pauses_and_irregular_gaps() {
    let ns = namespace();
    let server = Running::start(config(&ns, &["left"]));
    let mut client = Client::connect("left", options(&ns, WaitStrategy::default())).unwrap();
    let req = step_request(&Q, &DX).unwrap();
    let gaps_us = [1_000; 30]
        .into_iter()
        .chain([
            20_000, 1_000, 1_000, 1_000, 1_000, 0, 0, 300, 1_700, 1_000, 5_000,
        ])
        .chain([1_000; 10]);
    let mut steps = 0;
    for gap in gaps_us {
        std::thread::sleep(Duration::from_micros(gap));
        client.step(&req).unwrap();
        steps += 1;
    }
    let reports = server.stop();
    assert_eq!(reports[0].stats.ok(), steps);
}

/// An attach is answered in milliseconds (the server opens the client's boards first), which
/// may be longer than a control loop's timeout: a client with a 1 ms timeout must still get
/// back to stepping after its server is replaced, waiting for one attach answer over several
/// calls rather than sending a new attach request on each.
#[test]
fn a_client_with_a_timeout_shorter_than_an_attach_reconnects_to_a_new_server() {
    let ns = namespace();
    let server = Running::start(config(&ns, &["left"]));
    let mut opts = options(&ns, WaitStrategy::default());
    opts.timeout = Duration::from_millis(1);
    let mut client = Client::connect("left", opts).unwrap();
    let req = step_request(&Q, &DX).unwrap();
    // A busy machine may answer the first step later than 1 ms too.
    step_within_seconds(&mut client, &req, "never answered");
    server.stop();
    assert!(matches!(
        client.step(&req),
        Err(ClientError::NoServer { .. } | ClientError::Timeout { .. })
    ));
    let _server = Running::start(config(&ns, &["left"]));
    step_within_seconds(&mut client, &req, "never reconnected");
}

/// Steps until one step succeeds, for at most 10 s (panics with `what` and the failures).
fn step_within_seconds(client: &mut Client, req: &ikd_wire::StepRequest, what: &str) {
    let start = Instant::now();
    let mut failures = Vec::new();
    loop {
        match client.step(req) {
            Ok(_) => return,
            Err(e) => failures.push(e.to_string()),
        }
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "{what}; failures: {failures:?}"
        );
    }
}
