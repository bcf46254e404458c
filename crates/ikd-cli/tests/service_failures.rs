//! Processes dying and competing: a call to a killed server fails as a lost connection and
//! returns (within a bound loose enough for a loaded machine), and the same client resumes
//! after a restart; a killed client disturbs nobody; a second
//! server for an instance is refused; SIGTERM shuts the server down cleanly.

mod service_support;

use ikd_client::wire::StepRequest;
use ikd_client::{step_request, Client, ClientError, WaitStrategy};
use service_support::*;
use std::process::Stdio;
use std::time::{Duration, Instant};

/// The longest a failing call may take: it gives up after the client timeout, but on a loaded
/// 2-core machine a debug build may be descheduled for a good while on top of that, so the
/// bound is loose enough for scheduling never to cross it and tight enough to catch a call
/// that waits for a response that never comes.
const GIVES_UP_WITHIN: Duration = CLIENT_TIMEOUT.saturating_mul(10);

/// A step to a server that is gone: it fails as a lost connection (so the client reconnects on
/// a later call) and returns, within [`GIVES_UP_WITHIN`].
fn fails_as_lost(client: &mut Client, req: &StepRequest) -> ClientError {
    let start = Instant::now();
    let err = client.step(req).unwrap_err();
    assert!(
        start.elapsed() <= GIVES_UP_WITHIN,
        "{err} after {:?}",
        start.elapsed()
    );
    assert!(err.is_connection_lost(), "{err}");
    err
}

#[test]
fn a_killed_server_is_a_lost_connection_and_a_restart_resumes_the_same_client() {
    let sandbox = Sandbox::new();
    let mut server = sandbox.serve(&["left=tr400"]);
    let req = step_request(&TR400_Q, &TR400_DX).unwrap();
    for wait in [
        WaitStrategy::default(),
        WaitStrategy::Spin,
        WaitStrategy::Event,
    ] {
        let mut client = Client::connect("left", sandbox.options(wait)).unwrap();
        for _ in 0..100 {
            client.step(&req).unwrap();
        }
        server.kill();
        let err = fails_as_lost(&mut client, &req);
        assert!(
            matches!(
                err,
                ClientError::Timeout { .. } | ClientError::NoServer { .. }
            ),
            "{wait:?}: {err}"
        );
        // Still down: every further call fails and returns too.
        fails_as_lost(&mut client, &req);

        server = sandbox.serve(&["left=tr400"]);
        if let Err(failures) = step_until_ok(&mut client, &req, 20) {
            panic!("{wait:?}: the client did not resume: {failures:?}");
        }
        for _ in 0..100 {
            client.step(&req).unwrap();
        }
    }
}

#[test]
fn a_client_killed_mid_request_leaves_the_server_and_the_others_serving() {
    let sandbox = Sandbox::new();
    let mut server = sandbox.serve(&["left=tr400", "right=tr400"]);
    let mut bystander = sandbox.client("right");
    let req = step_request(&TR400_Q, &TR400_DX).unwrap();
    for wait in ["spin", "event", "hybrid"] {
        // `ikd ping` with a huge count is a client that is always mid-request.
        let mut pinger = sandbox
            .ikd(&["ping", "left", "--count", "100000000", "--wait", wait])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(300));
        bystander.step(&req).unwrap();
        pinger.kill().unwrap();
        pinger.wait().unwrap();
        for _ in 0..50 {
            bystander.step(&req).unwrap();
        }
        let mut same_instance = sandbox.client("left");
        same_instance.step(&req).unwrap();
    }
    assert!(server.is_running());
}

/// A client killed while attached (its boards and ports left behind) is let go by the server
/// once the server's own dead-node cleanup, on its background thread, has removed the dead
/// process's ports: nobody else in the namespace creates a node or opens a service meanwhile,
/// which would clean up too.
#[test]
fn a_killed_clients_attachment_is_released_by_the_servers_cleanup() {
    let sandbox = Sandbox::new();
    let mut server = sandbox.spawn_serve_with(&["left=tr400"], &["--cleanup-ms", "200"]);
    server.wait_until_serving(&sandbox, "left");
    let mut pinger = sandbox
        .ikd(&["ping", "left", "--count", "100000000", "--wait", "spin"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(10);
    while !server.log().contains("client attached") {
        assert!(
            Instant::now() < deadline,
            "never attached:\n{}",
            server.log()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    pinger.kill().unwrap();
    pinger.wait().unwrap();
    while !server.log().contains("client detached") {
        assert!(
            Instant::now() < deadline,
            "never detached:\n{}",
            server.log()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(server.is_running());
}

#[test]
fn a_second_server_for_an_instance_is_refused_and_the_first_keeps_serving() {
    let sandbox = Sandbox::new();
    let mut first = sandbox.serve(&["left=tr400"]);
    let mut client = sandbox.client("left");
    let req = step_request(&TR400_Q, &TR400_DX).unwrap();
    client.step(&req).unwrap();

    let mut second = sandbox.spawn_serve(&["other=tr400", "left=tr400"]);
    let status = second
        .wait_exit(START_TIMEOUT)
        .expect("the second server gives up");
    assert!(!status.success());
    std::thread::sleep(Duration::from_millis(100)); // let the stderr reader catch up
    let log = second.log();
    assert!(
        log.contains("instance 'left' is already served by another process"),
        "{log}"
    );
    // It served nothing, not even the instance nobody else serves.
    assert!(Client::connect("other", sandbox.options(WaitStrategy::Event)).is_err());

    for _ in 0..100 {
        client.step(&req).unwrap();
    }
    assert!(first.is_running());
}

#[test]
fn sigterm_shuts_the_server_down_cleanly() {
    let sandbox = Sandbox::new();
    for idle in [true, false] {
        let mut server = sandbox.serve(&["left=tr400"]);
        let mut client = sandbox.client("left");
        let req = step_request(&TR400_Q, &TR400_DX).unwrap();
        client.step(&req).unwrap();
        let load = (!idle).then(|| {
            sandbox
                .ikd(&["ping", "left", "--count", "100000000", "--wait", "spin"])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .unwrap()
        });
        std::thread::sleep(Duration::from_millis(200));
        server.terminate();
        let status = server
            .wait_exit(Duration::from_secs(5))
            .expect("the server exits after SIGTERM");
        assert!(status.success(), "{status:?}\n{}", server.log());
        assert!(server.log().contains("shutting down"), "{}", server.log());
        if let Some(mut pinger) = load {
            // Its server gone, the pinger fails within its timeout and exits.
            let status =
                wait_exit(&mut pinger, Duration::from_secs(5)).expect("the pinger gives up");
            assert!(!status.success());
        }
        fails_as_lost(&mut client, &req);
    }
}
