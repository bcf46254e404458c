//! Processes dying and competing: a killed server is reported within the client's timeout
//! and the same client resumes after a restart; a killed client disturbs nobody; a second
//! server for an instance is refused; SIGTERM shuts the server down cleanly.

mod service_support;

use ikd_client::{step_request, ClientError, WaitStrategy};
use service_support::*;
use std::process::Stdio;
use std::time::{Duration, Instant};

/// Slack on top of the client timeout for a failing call (scheduling on a loaded machine).
const SLACK: Duration = Duration::from_millis(300);

#[test]
fn a_killed_server_is_an_error_within_the_timeout_and_a_restart_resumes_the_same_client() {
    let sandbox = Sandbox::new();
    let mut server = sandbox.serve(&["left=tr400"]);
    let req = step_request(&TR400_Q, &TR400_DX).unwrap();
    for wait in [
        WaitStrategy::default(),
        WaitStrategy::Spin,
        WaitStrategy::Event,
    ] {
        let mut client = ikd_client::Client::connect("left", sandbox.options(wait)).unwrap();
        for _ in 0..100 {
            client.step(&req).unwrap();
        }
        server.kill();
        let start = Instant::now();
        let err = client.step(&req).unwrap_err();
        assert!(
            start.elapsed() <= CLIENT_TIMEOUT + SLACK,
            "{wait:?}: {err} after {:?}",
            start.elapsed()
        );
        assert!(
            matches!(
                err,
                ClientError::Timeout { .. } | ClientError::NoServer { .. }
            ),
            "{err}"
        );
        // Still down: every further call fails within the timeout too.
        let start = Instant::now();
        assert!(client.step(&req).is_err());
        assert!(start.elapsed() <= CLIENT_TIMEOUT + SLACK);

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
    assert!(ikd_client::Client::connect("other", sandbox.options(WaitStrategy::Event)).is_err());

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
        let start = Instant::now();
        assert!(client.step(&req).is_err());
        assert!(start.elapsed() <= CLIENT_TIMEOUT + SLACK);
    }
}
