//! `ikd serve --zenoh` and remote clients over Zenoh on loopback (127.0.0.1, peer mode,
//! explicit endpoints, no multicast scouting): two servers in namespaces of their own, as two
//! machines would be, and one remote client that discovers and steps both, equal to the
//! local IPC answers; pose solves; refusals of bad payloads and versions; a stopped and a
//! killed server reported within the client's timeout. Built only with the feature `zenoh`
//! (the test command enables it).
#![cfg(feature = "zenoh")]

mod service_support;

use ikd_client::wire::codes::status;
use ikd_client::wire::{payload_bytes, payload_from_bytes, StepRequest, StepResponse};
use ikd_client::zenoh::Wait;
use ikd_client::{list_remote_instances, pose_request, step_request, Client, ClientError};
use ikd_client::{RemoteOptions, WaitStrategy};
use ikd_model::ChainData;
use service_support::*;
use std::time::{Duration, Instant};

/// The remote clients' timeout.
const REMOTE_TIMEOUT: Duration = Duration::from_secs(2);

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A Zenoh peer configuration on loopback: listening on `listen`, connecting to `connect`.
fn zenoh_config(listen: Option<u16>, connect: &[u16]) -> String {
    let endpoints = |ports: &[u16]| {
        ports
            .iter()
            .map(|p| format!("\"tcp/127.0.0.1:{p}\""))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "{{ mode: \"peer\", listen: {{ endpoints: [{}] }}, connect: {{ endpoints: [{}] }}, \
         scouting: {{ multicast: {{ enabled: false }} }} }}",
        endpoints(listen.as_slice()),
        endpoints(connect)
    )
}

/// One served cell: a sandbox of its own (its own iceoryx2 namespace), `ikd serve --zenoh`.
struct Cell {
    sandbox: Sandbox,
    server: Server,
    port: u16,
}

impl Cell {
    fn start(cell: &str, instances: &[&str]) -> Self {
        let sandbox = Sandbox::new();
        let port = free_port();
        let config = sandbox.ns.dir().join("zenoh.json5");
        std::fs::write(&config, zenoh_config(Some(port), &[])).unwrap();
        let config = config.display().to_string();
        let server = sandbox.spawn_serve_with(
            instances,
            &["--zenoh", "--zenoh-config", &config, "--zenoh-cell", cell],
        );
        let deadline = Instant::now() + START_TIMEOUT;
        while !server.log().contains("serving remotely") {
            assert!(
                Instant::now() < deadline,
                "the bridge did not start:\n{}",
                server.log()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        Self {
            sandbox,
            server,
            port,
        }
    }
}

fn remote_options(cells: &[&Cell]) -> RemoteOptions {
    let ports: Vec<u16> = cells.iter().map(|c| c.port).collect();
    RemoteOptions {
        timeout: REMOTE_TIMEOUT,
        zenoh: ikd_client::zenoh::Config::from_json5(&zenoh_config(None, &ports)).unwrap(),
    }
}

#[test]
fn a_remote_client_discovers_two_servers_and_steps_each_as_the_local_clients_do() {
    let a = Cell::start("cell-a", &["left=tr400"]);
    let b = Cell::start("cell-b", &["right=irb2000"]);
    let options = remote_options(&[&a, &b]);

    let found = list_remote_instances(&options).unwrap();
    let listed: Vec<(String, String, usize)> = found
        .iter()
        .map(|r| {
            (
                r.address(),
                r.description.profile.clone(),
                r.description.joints.len(),
            )
        })
        .collect();
    assert_eq!(
        listed,
        [
            ("cell-a/left".to_string(), "tr400".to_string(), 5),
            ("cell-b/right".to_string(), "irb2000".to_string(), 6)
        ]
    );
    assert_eq!(found[0].description.server_pid, a.server.pid());
    // The CLI lists the same.
    let config = a.sandbox.ns.dir().join("client.json5");
    std::fs::write(&config, zenoh_config(None, &[a.port, b.port])).unwrap();
    let config = config.display().to_string();
    let output = a
        .sandbox
        .ikd(&["instances", "--zenoh", "--zenoh-config", &config, "--json"])
        .output()
        .unwrap();
    assert!(output.status.success(), "{output:?}");
    let listed: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let addresses: Vec<&str> = listed
        .as_array()
        .unwrap()
        .iter()
        .map(|entry| entry["address"].as_str().unwrap())
        .collect();
    assert_eq!(addresses, ["cell-a/left", "cell-b/right"]);

    for (cell, address, q, dx) in [
        (&a, "left", &TR400_Q[..], &TR400_DX[..]),
        (&b, "cell-b/right", &IRB_Q[..], &IRB_DX[..]),
    ] {
        let name = address.rsplit('/').next().unwrap();
        let mut remote = Client::connect_remote(address, &options).unwrap();
        let mut local = Client::connect(name, cell.sandbox.options(WaitStrategy::Event)).unwrap();
        assert_eq!(remote.describe().unwrap(), local.describe().unwrap());
        let request = step_request(q, dx).unwrap();
        for _ in 0..3 {
            let remote_dq = remote.step(&request).unwrap().dq;
            let local_dq = local.step(&request).unwrap().dq;
            // Each step warm-starts from the instance's previous one: equal to rounding.
            for (r, l) in remote_dq.iter().zip(&local_dq) {
                assert!(
                    (r - l).abs() <= 1e-12 * (1.0 + l.abs()),
                    "{address}: {r} vs {l}"
                );
            }
            assert!(remote_dq[..q.len()].iter().any(|&v| v != 0.0));
        }
        // A refusal travels as the server wrote it.
        let wrong = step_request(&q[1..], dx).unwrap();
        match remote.step(&wrong) {
            Err(ClientError::Rejected { status: code, .. }) => {
                assert_eq!(code, status::WRONG_JOINT_COUNT)
            }
            other => panic!("{address}: a wrong joint count gave {other:?}"),
        }
    }

    // A pose solve: the tip pose of a known configuration, from the default seed.
    let mut remote = Client::connect_remote("cell-b/right", &options).unwrap();
    let robot = b.sandbox.robot("irb2000");
    let chain = robot.chain();
    let tip = chain.forward_kinematics(&IRB_Q, &mut ChainData::new(chain));
    let position = [tip.position.x, tip.position.y, tip.position.z];
    let mut request = pose_request(position, tip.rotation_rows(), None).unwrap();
    // A debug build on a loaded machine: time enough for the restarts this target may need.
    request.timeout_ms = 1000.0;
    let answer = remote.ik(&request).unwrap();
    assert_eq!(answer.converged, 1, "{answer:?}");
    assert!(answer.position_error <= 1e-5 && answer.rotation_error <= 1e-5);

    // Both names of one instance, and the unknown ones.
    assert_eq!(
        Client::connect_remote("cell-a/left", &options)
            .unwrap()
            .instance(),
        "cell-a/left"
    );
    for missing in ["nosuch", "cell-b/left", "cell-c/left"] {
        match Client::connect_remote(missing, &options) {
            Err(ClientError::NoServer { .. }) => {}
            Err(other) => panic!("{missing}: {other}"),
            Ok(_) => panic!("{missing}: connected"),
        }
    }
    assert!(Client::connect_remote("bad/name/x", &options).is_err());
}

#[test]
fn bad_payloads_get_an_error_reply_and_another_version_its_status() {
    let a = Cell::start("cell-a", &["left=tr400"]);
    let options = remote_options(&[&a]);
    // A client of its own, so that the test sends what no ikd client would.
    let session = ikd_client::zenoh::open(options.zenoh.clone())
        .wait()
        .unwrap();
    // Wait until the bridge's declarations have reached this session.
    Client::connect_remote("cell-a/left", &options).unwrap();
    let ask = |key: &str, payload: &[u8]| {
        let replies = session
            .get(key)
            .payload(payload)
            .timeout(REMOTE_TIMEOUT)
            .wait()
            .unwrap();
        let reply = replies.recv().expect("an answer");
        match reply.result() {
            Ok(sample) => Ok(sample.payload().to_bytes().into_owned()),
            Err(error) => Err(String::from_utf8_lossy(&error.payload().to_bytes()).into_owned()),
        }
    };
    let request = step_request(&TR400_Q, &TR400_DX).unwrap();
    let bytes = payload_bytes(&request);
    for short in [&bytes[..0], &bytes[..10], &bytes[..bytes.len() - 1]] {
        let why = ask("ikd/cell-a/left/step", short).unwrap_err();
        assert!(why.contains("bytes"), "{why}");
    }
    let why = ask("ikd/cell-a/left/ik", &bytes[..17]).unwrap_err();
    assert!(why.contains("PoseRequest"), "{why}");
    let why = ask("ikd/cell-a/nosuch/step", bytes).unwrap_err();
    assert!(why.contains("no instance"), "{why}");

    let mut other_version = request;
    other_version.version = 99;
    other_version.seq = 41;
    let answer = ask("ikd/cell-a/left/step", payload_bytes(&other_version)).unwrap();
    let response: StepResponse = payload_from_bytes(&answer).unwrap();
    assert_eq!(response.status, status::BAD_VERSION);
    assert_eq!(response.seq, 41);
    assert!(
        response.detail_str().contains("99"),
        "{}",
        response.detail_str()
    );

    // Garbage values in a well-sized payload are the server's to refuse, as locally.
    let mut garbage: StepRequest = request;
    garbage.q[0] = f64::NAN;
    let answer = ask("ikd/cell-a/left/step", payload_bytes(&garbage)).unwrap();
    let response: StepResponse = payload_from_bytes(&answer).unwrap();
    assert_eq!(response.status, status::NON_FINITE);
    // And the instance still serves.
    let answer = ask("ikd/cell-a/left/step", payload_bytes(&request)).unwrap();
    assert_eq!(
        payload_from_bytes::<StepResponse>(&answer).unwrap().status,
        status::OK
    );
}

#[test]
fn a_killed_server_is_reported_within_the_timeout_and_the_other_cell_keeps_serving() {
    let mut a = Cell::start("cell-a", &["left=tr400"]);
    let b = Cell::start("cell-b", &["right=irb2000"]);
    let options = remote_options(&[&a, &b]);
    let mut left = Client::connect_remote("cell-a/left", &options).unwrap();
    let mut right = Client::connect_remote("cell-b/right", &options).unwrap();
    let left_request = step_request(&TR400_Q, &TR400_DX).unwrap();
    let right_request = step_request(&IRB_Q, &IRB_DX).unwrap();
    left.step(&left_request).unwrap();
    right.step(&right_request).unwrap();

    // A stopped server (its bridge stopped with it, its connection up) times out, and
    // answers again once it continues.
    signal(a.server.pid(), "STOP");
    let start = Instant::now();
    let stopped = left.step(&left_request);
    let took = start.elapsed();
    signal(a.server.pid(), "CONT");
    match stopped {
        Err(ClientError::Timeout { .. }) => assert!(
            took <= REMOTE_TIMEOUT + Duration::from_millis(500),
            "reported after {took:?}"
        ),
        other => panic!("a step to a stopped server gave {other:?}"),
    }
    step_until_ok(&mut left, &left_request, 5).expect("the continued server answers");

    a.server.kill();
    let start = Instant::now();
    match left.step(&left_request) {
        Err(e @ (ClientError::Timeout { .. } | ClientError::NoServer { .. })) => {
            let took = start.elapsed();
            assert!(
                took <= REMOTE_TIMEOUT + Duration::from_millis(500),
                "reported after {took:?}: {e}"
            );
        }
        other => panic!("a step to a killed server gave {other:?}"),
    }
    right.step(&right_request).unwrap();
}

#[test]
fn a_bad_zenoh_configuration_or_cell_name_is_a_one_line_error() {
    let sandbox = Sandbox::new();
    let missing = sandbox.ns.dir().join("no-such-zenoh.json5");
    let missing = missing.display().to_string();
    let garbled = sandbox.ns.dir().join("garbled.json5");
    std::fs::write(&garbled, "{ mode: ").unwrap();
    let garbled = garbled.display().to_string();
    let cases: [(&[&str], &str); 4] = [
        (
            &[
                "call",
                "left",
                "--zenoh",
                "--zenoh-config",
                &missing,
                "--q",
                "0",
                "--dx",
                "0",
            ],
            "no-such-zenoh.json5",
        ),
        (
            &["ping", "left", "--zenoh", "--zenoh-config", &garbled],
            "garbled.json5",
        ),
        (
            &[
                "serve",
                "--instance",
                "left=tr400",
                "--zenoh",
                "--zenoh-cell",
                "a/b",
            ],
            "cell name 'a/b' is invalid",
        ),
        (
            &[
                "serve",
                "--instance",
                "left=tr400",
                "--zenoh",
                "--zenoh-config",
                &missing,
            ],
            "no-such-zenoh.json5",
        ),
    ];
    for (args, expected) in cases {
        let output = sandbox.ikd(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("ikd: ")).collect();
        assert_eq!(errors.len(), 1, "{args:?}: {stderr}");
    }
}
