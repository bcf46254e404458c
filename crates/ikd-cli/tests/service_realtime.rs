//! `ikd serve`'s real-time options on a real process: with `--rt-priority`, `--cpu` and
//! `--lock-memory` the serving thread runs under SCHED_FIFO on that CPU with its memory
//! locked, and answers steps; bad values are refused with one line before anything is served.
//! Where the OS refuses real-time priority (no root, CAP_SYS_NICE or rtprio limit), the
//! serving test says so on the terminal ("SKIPPED …") and passes: it tests ikd, not the
//! machine's permissions (CI machines may refuse too).

mod service_support;
mod skip;

use ikd_client::step_request;
use service_support::*;
use std::time::{Duration, Instant};

/// A field of `/proc/<pid>/task/<pid>/status` (the main thread, which serves).
fn thread_status(pid: u32, key: &str) -> String {
    let text = std::fs::read_to_string(format!("/proc/{pid}/task/{pid}/status")).unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix(key))
        .unwrap_or_else(|| panic!("no {key} in the status of {pid}"))
        .trim()
        .to_string()
}

/// Scheduling policy and real-time priority of the main thread (`/proc/<pid>/stat` fields 41
/// and 40; the command name in parentheses may hold spaces, so count after its end).
fn policy_and_priority(pid: u32) -> (u32, u32) {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/task/{pid}/stat")).unwrap();
    let fields: Vec<&str> = stat[stat.rfind(')').unwrap() + 2..].split(' ').collect();
    // fields[0] is field 3 (state).
    (fields[38].parse().unwrap(), fields[37].parse().unwrap())
}

#[test]
fn a_realtime_server_runs_under_sched_fifo_on_its_cpu_and_answers() {
    let sandbox = Sandbox::new();
    let mut server = sandbox.spawn_serve_with(
        &["rt=tr400"],
        &["--rt-priority", "10", "--cpu", "0", "--lock-memory"],
    );
    // Either it serves, or it exits at once saying why the OS refused.
    let refused = (0..100).find_map(|_| {
        if server.is_running() && !server.log().contains("serving") {
            std::thread::sleep(Duration::from_millis(100));
            return None;
        }
        Some(!server.is_running())
    });
    if refused == Some(true) {
        let log = server.log();
        assert!(
            log.contains("was refused"),
            "exited without saying why: {log}"
        );
        skip::skipped(
            "the real-time server",
            &format!("the OS refuses real-time settings here: {}", log.trim()),
        );
        return;
    }
    server.wait_until_serving(&sandbox, "rt");
    let mut client = sandbox.client("rt");
    let req = step_request(&TR400_Q, &TR400_DX).unwrap();
    for _ in 0..100 {
        client.step(&req).unwrap();
    }
    let pid = server.pid();
    const SCHED_FIFO: u32 = 1;
    assert_eq!(policy_and_priority(pid), (SCHED_FIFO, 10));
    assert_eq!(thread_status(pid, "Cpus_allowed_list:"), "0");
    let locked = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let locked_kb: u64 = locked
        .lines()
        .find_map(|l| l.strip_prefix("VmLck:"))
        .and_then(|v| v.trim().trim_end_matches(" kB").parse().ok())
        .unwrap();
    assert!(locked_kb > 0, "VmLck 0 with --lock-memory");
}

/// A refused `ikd serve`: non-zero exit, nothing served, one line on stderr naming `needle`.
fn refused_with(options: &[&str], needle: &str) {
    let sandbox = Sandbox::new();
    let mut server = sandbox.spawn_serve_with(&["a=tr400"], options);
    let status = server
        .wait_exit(START_TIMEOUT)
        .unwrap_or_else(|| panic!("{options:?} was not refused"));
    assert!(!status.success(), "{options:?} succeeded");
    // The log is read on its own thread, which may still be at the last line.
    let deadline = Instant::now() + Duration::from_secs(5);
    while server.log().is_empty() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(10));
    }
    let log = server.log();
    assert!(!log.contains("serving"), "{options:?} served first: {log}");
    let lines: Vec<&str> = log.lines().collect();
    assert_eq!(lines.len(), 1, "{options:?}: {log}");
    assert!(lines[0].contains(needle), "{options:?}: {log}");
}

#[test]
fn bad_realtime_values_are_refused_before_anything_is_served() {
    for (options, needle) in [
        (&["--rt-priority", "0"][..], "0 is not in 1..=99"),
        (&["--rt-priority", "100"], "100 is not in 1..=99"),
        (&["--rt-priority", "-5"], "-5 is not in 1..=99"),
        (&["--rt-priority", "high"], "--rt-priority"),
        (&["--cpu", "-1"], "-1 is not in 0..=65535"),
        (&["--cpu", "x"], "--cpu"),
        // More CPUs than any machine this runs on has (the CPU set's size is 1024).
        (
            &["--cpu", "4096"],
            "cpu 4096 is not one this process may run on",
        ),
    ] {
        refused_with(options, needle);
    }
}
