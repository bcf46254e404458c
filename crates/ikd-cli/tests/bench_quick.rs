//! `ikd bench --quick --json`, one section per test (`--only`): the real binary starts its own
//! server and client processes. Checks the shape and sanity of the results (every number
//! positive, quantiles in order, ikd and the peer agreeing, files written), never how fast
//! anything was: speed is measured by the suite, not asserted by a test on a shared machine.
//! A section the machine does not allow is reported on the terminal ("SKIPPED …"); under CI
//! the Python section may not be skipped (`tests/run-all.sh` makes its venv before `cargo
//! test`). The sections that run processes take turns (`PROCESSES`): on two cores a busy-poll
//! client of one would starve the servers of another.

mod skip;

use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;
use std::sync::Mutex;

/// Held by the tests whose section runs servers and clients.
static PROCESSES: Mutex<()> = Mutex::new(());

fn repo() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// A fresh output folder, removed when dropped.
struct OutDir(PathBuf);

impl Drop for OutDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn positive(v: &Value, key: &str) -> f64 {
    let x = v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"));
    assert!(x > 0.0 && x.is_finite(), "{key} = {x} in {v}");
    x
}

fn list<'a>(results: &'a Value, key: &str) -> &'a Vec<Value> {
    results[key]
        .as_array()
        .unwrap_or_else(|| panic!("no list '{key}'"))
}

/// Runs `ikd bench --quick --json --only SECTION` into a fresh folder; returns its results
/// (after checking the files every run writes) and the folder.
fn bench(section: &str) -> (Value, OutDir) {
    let out = OutDir(
        std::env::temp_dir().join(format!("ikd-bench-quick-{section}-{}", std::process::id())),
    );
    let output = Command::new(env!("CARGO_BIN_EXE_ikd"))
        .args([
            "bench",
            "--quick",
            "--json",
            "--duration",
            "0.3",
            "--only",
            section,
        ])
        .arg("--out")
        .arg(&out.0)
        .arg("--robots")
        .arg(repo().join("robots"))
        .output()
        .expect("ikd runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "ikd bench --only {section} failed: {stderr}"
    );
    let results: Value = serde_json::from_slice(&output.stdout).expect("one JSON object on stdout");
    let machine = &results["machine"];
    positive(machine, "cores");
    assert!(!machine["cpu_model"].as_str().unwrap().is_empty());
    assert!(!list(&results, "targets").is_empty());
    written(&out, &["results.json", "results.md"]);
    (results, out)
}

fn written(out: &OutDir, files: &[&str]) {
    for file in files {
        let path = out.0.join(file);
        assert!(
            path.is_file() && std::fs::metadata(&path).unwrap().len() > 0,
            "{file} not written"
        );
    }
}

#[test]
fn inproc_section_has_every_robot_and_agrees_with_the_peer() {
    let (results, _out) = bench("inproc");
    let step = list(&results, "step");
    let robots: Vec<&str> = step.iter().map(|s| s["robot"].as_str().unwrap()).collect();
    for robot in ["tr400", "irb2000", "arm7_continuous"] {
        assert!(
            robots.contains(&robot),
            "no in-process result for {robot}: {robots:?}"
        );
    }
    // The corpus arms, where the corpus can be had (CI installs it).
    match results["step_corpus_skipped"].as_str() {
        None => {
            for robot in ["UR5", "Panda"] {
                assert!(robots.contains(&robot), "no result for {robot}: {robots:?}");
            }
        }
        Some(why) => {
            assert!(
                std::env::var_os("CI").is_none(),
                "CI steps the corpus arms: {why}"
            );
            eprintln!("SKIPPED: the corpus arms: {why}");
        }
    }
    for s in step {
        let median = positive(s, "median_ns");
        assert!(positive(s, "p99_ns") >= median, "{s}");
        positive(s, "peer_median_ns");
        positive(s, "speedup_vs_peer");
        positive(&s["floor_step"], "p50_ns");
        positive(s, "step_over_floor");
        let alone = positive(&s["step_alone"], "p50_ns");
        assert!(positive(&s["step_alone"], "p99_ns") >= alone, "{s}");
        // KDL's row: every 6-D base-axes task, where this build has KDL (CI's has).
        match (&s["kdl_step"], s["kdl_missing"].as_str()) {
            (serde_json::Value::Null, Some(why)) => {
                let five_rows = s["shape"].as_str().unwrap().starts_with("5x");
                assert!(
                    five_rows || std::env::var_os("CI").is_none(),
                    "CI has the KDL peer: {why}"
                );
            }
            (kdl, None) => {
                positive(kdl, "p50_ns");
                positive(s, "speedup_vs_kdl");
            }
            other => panic!("a KDL row and a reason it is missing: {other:?}"),
        }
        if let Some(d) = s["agreement"]["kdl_dq_max_rel_outside_region"].as_f64() {
            assert!(d < 1e-9, "KDL's δq outside the region: {s}");
        }
        for stage in ["jacobian", "svd", "policy"] {
            positive(&s["stages"][stage], "p50_ns");
        }
        let agreement = &s["agreement"];
        assert!(
            agreement["jacobian_max_abs"].as_f64().unwrap() < 1e-9,
            "{s}"
        );
        assert!(agreement["dq_max_rel"].as_f64().unwrap() < 1e-6, "{s}");
        assert!(
            agreement["staged_dq_max_abs"].as_f64().unwrap() < 1e-9,
            "{s}"
        );
    }
}

#[test]
fn ipc_section_has_every_wait_and_ordered_quantiles() {
    let _turn = PROCESSES.lock().unwrap_or_else(|e| e.into_inner());
    let (results, out) = bench("ipc");
    written(&out, &["latency.svg"]);
    let ipc = list(&results, "ipc");
    for wait in ["busy-poll", "event", "hybrid"] {
        assert!(
            ipc.iter()
                .any(|i| i["wait"].as_str().unwrap().starts_with(wait)),
            "no {wait} result"
        );
    }
    for i in ipc {
        let p50 = positive(i, "p50_ns");
        let p99 = positive(i, "p99_ns");
        let p999 = positive(i, "p999_ns");
        assert!(p50 <= p99 && p99 <= p999, "{i}");
        positive(&i["solve"], "p50_ns");
        assert_eq!(i["errors"], 0, "{i}");
    }
    // The C++ client beside the Rust one (the workspace's `cargo test` builds the library it
    // needs, so under CI it may not be skipped).
    let cpp = list(&results, "cpp");
    match results["cpp_skipped"].as_str() {
        Some(why) => {
            assert!(cpp.is_empty() && !why.is_empty(), "{why}");
            skip::skipped_outside_ci("the bench's C++ client rows", why);
        }
        None => {
            assert_eq!(cpp.len(), 3, "one row per wait mode");
            for c in cpp {
                assert!(
                    positive(&c["rtt"], "p50_ns") <= positive(&c["rtt"], "p99_ns"),
                    "{c}"
                );
                positive(&c["rust"], "p50_ns");
                assert!(c["ratio_p50"].as_f64().is_some_and(|r| r > 0.0), "{c}");
                assert_eq!(c["errors"], 0, "{c}");
            }
        }
    }
}

#[test]
fn multi_section_has_every_level_and_placement() {
    let _turn = PROCESSES.lock().unwrap_or_else(|e| e.into_inner());
    let (results, out) = bench("multi");
    written(&out, &["scaling.svg"]);
    let multi = list(&results, "multi");
    let mut placements: Vec<&str> = multi
        .iter()
        .map(|m| m["placement"].as_str().unwrap())
        .collect();
    placements.dedup();
    assert!(placements.contains(&"shared"), "{placements:?}");
    for placement in &placements {
        let levels: Vec<u64> = multi
            .iter()
            .filter(|m| m["placement"] == *placement)
            .map(|m| m["instances"].as_u64().unwrap())
            .collect();
        assert_eq!(levels, [1, 4, 16, 64], "{placement}");
    }
    // The real-time rows run where the OS allows SCHED_FIFO (and two CPUs are at hand), and
    // otherwise say why not: never neither.
    match results["multi_realtime_skipped"].as_str() {
        Some(why) => {
            assert!(!why.is_empty() && !placements.contains(&"rt-pinned"));
            skip::skipped("the bench's real-time many-robot rows", why);
        }
        None => assert!(placements.contains(&"rt-pinned"), "{placements:?}"),
    }
    let md = std::fs::read_to_string(out.0.join("results.md")).unwrap();
    assert!(md.contains("| rt-pinned |"), "no real-time row or reason");
    for m in multi {
        for key in ["spin_us", "anticipate_us"] {
            assert!(m["polling"][key].is_u64(), "{m}");
        }
        positive(m, "clients");
        positive(m, "rate_hz");
        positive(m, "achieved_hz");
        positive(m, "p99_ns");
        positive(m, "server_rss_bytes");
        positive(m, "flat_out_steps_per_s");
        assert!(m["deadline_misses"].is_u64(), "{m}");
        assert_eq!(m["errors"], 0, "{m}");
        assert_eq!(m["unreachable"], serde_json::json!([]), "{m}");
        // Misses are counted against every scheduled tick, completed or skipped.
        let (scheduled, steps) = (m["scheduled"].as_u64(), m["steps"].as_u64());
        assert!(scheduled >= steps && steps > Some(0), "{m}");
        assert!(scheduled >= m["deadline_misses"].as_u64(), "{m}");
    }

    let aligned = list(&results, "multi_aligned");
    let aligned_placements: Vec<&str> = aligned
        .iter()
        .map(|m| m["placement"].as_str().unwrap())
        .collect();
    // A quick run has the extra rows in the first placement only.
    assert_eq!(aligned_placements, ["shared"], "one aligned row, shared");
    for m in aligned {
        assert_eq!(m["ticks"], "aligned", "{m}");
        assert_eq!(m["errors"], 0, "{m}");
    }
    // The echo server's baseline: the largest level again, staggered.
    let echo = list(&results, "multi_echo");
    let echo_placements: Vec<&str> = echo
        .iter()
        .map(|m| m["placement"].as_str().unwrap())
        .collect();
    assert_eq!(echo_placements, ["shared"], "one echo row, shared");
    for m in echo {
        assert_eq!(
            (&m["server"], &m["ticks"]),
            (&"echo".into(), &"staggered".into()),
            "{m}"
        );
        assert_eq!(m["instances"], 64, "{m}");
        assert_eq!(m["errors"], 0, "{m}");
        positive(m, "p99_ns");
    }
    assert!(md.contains("What ikd adds"), "no ikd-minus-echo line");
    // Attach churn beside the largest level: the churning client attached and stepped, and
    // the measured clients kept being served.
    let churn = list(&results, "multi_churn");
    let churn_placements: Vec<&str> = churn
        .iter()
        .map(|m| m["placement"].as_str().unwrap())
        .collect();
    assert_eq!(churn_placements, ["shared"], "one churn row, shared");
    for m in churn {
        assert_eq!(
            (&m["server"], &m["instances"]),
            (&"ikd".into(), &64.into()),
            "{m}"
        );
        let cycles = m["attach_churn"]["cycles"].as_u64().unwrap();
        assert!(cycles > 0, "{m}");
        assert_eq!(m["attach_churn"]["failures"], 0, "{m}");
        assert_eq!(m["errors"], 0, "{m}");
    }
    assert!(md.contains("What churn adds"), "no churn line");
    // Pose solves flat out beside the largest level: the posing client was answered, and the
    // measured clients kept being served.
    let pose = list(&results, "multi_pose");
    let pose_placements: Vec<&str> = pose
        .iter()
        .map(|m| m["placement"].as_str().unwrap())
        .collect();
    assert_eq!(pose_placements, ["shared"], "one pose row, shared");
    for m in pose {
        assert_eq!(
            (&m["server"], &m["instances"]),
            (&"ikd".into(), &64.into()),
            "{m}"
        );
        let solves = m["pose_load"]["solves"].as_u64().unwrap();
        assert!(solves > 0, "{m}");
        assert_eq!(m["pose_load"]["failures"], 0, "{m}");
        assert!(m["attach_churn"].is_null(), "{m}");
        assert_eq!(m["errors"], 0, "{m}");
    }
    assert!(md.contains("What pose solves add"), "no pose line");
    for m in multi {
        assert_eq!(m["server"], "ikd", "{m}");
        assert!(m["attach_churn"].is_null(), "{m}");
        assert!(m["pose_load"].is_null(), "{m}");
    }
}

#[test]
fn python_section_runs_or_says_why_not() {
    let _turn = PROCESSES.lock().unwrap_or_else(|e| e.into_inner());
    let (results, _out) = bench("python");
    // The Python section runs when a Python with iceoryx2 is at hand (the venv that
    // clients/python/setup-venv.sh makes), and otherwise says why not: never neither.
    let python = list(&results, "python");
    match results["python_skipped"].as_str() {
        Some(why) => {
            assert!(python.is_empty() && !why.is_empty(), "{why}");
            skip::skipped_outside_ci("the bench's Python section", why);
        }
        None => {
            assert_eq!(python.len(), 3, "one row per wait mode");
            for p in python {
                let median = positive(&p["step"], "p50_ns");
                assert!(positive(&p["step"], "p99_ns") >= median, "{p}");
                positive(&p["call"], "p50_ns");
            }
        }
    }
}

#[test]
fn ik_section_has_its_robots_and_every_converged_answer_verifies() {
    let (results, out) = bench("ik");
    let ik = &results["ik"];
    let rows = list(ik, "rows");
    let mut robots: Vec<&str> = rows.iter().map(|r| r["robot"].as_str().unwrap()).collect();
    // The profiles are always at hand; the corpus arms only with the corpus, and a run
    // without it says why (under CI the corpus is required, as by tests/robot_corpus.rs).
    let mut expected = vec!["IRB 2000", "TR400"];
    match ik["corpus_skipped"].as_str() {
        Some(why) => skip::skipped_outside_ci("the bench's IK rows of the corpus arms", why),
        None => expected.extend(["UR5", "Panda"]),
    }
    robots.sort_unstable();
    expected.sort_unstable();
    assert_eq!(robots, expected);
    for row in rows {
        assert_eq!(row["targets"], 100, "{row}");
        let ikd = &row["ikd"];
        // What ikd reports as converged is what ikd's own FK, measured geometrically, and
        // the ranges confirm.
        assert_eq!(ikd["claimed_unverified"], 0, "{row}");
        let successes = positive(ikd, "successes");
        assert!(successes >= ikd["claimed"].as_f64().unwrap(), "{row}");
        assert!(positive(&ikd["time"], "p99_ns") >= positive(&ikd["time"], "p50_ns"));
        positive(ikd, "mean_iterations");
        match row["robot"].as_str().unwrap() {
            // k selects rotation components in base axes only: the TR400's task, free
            // about the tool x axis, has no k equivalent.
            "TR400" => {
                assert!(row["peer"].is_null(), "{row}");
                assert!(row["peer_unavailable"].as_str().unwrap().contains("tool"));
            }
            // The peer solves the same problem: an answer k calls converged passes ikd's
            // check (a wrong frame or range in the harness would fail it).
            _ => {
                let peer = &row["peer"];
                assert_eq!(peer["claimed_unverified"], 0, "{row}");
                positive(peer, "successes");
                positive(row, "peer_vs_ikd_mean");
            }
        }
    }
    let md = std::fs::read_to_string(out.0.join("results.md")).unwrap();
    assert!(md.contains("### Pose IK"), "no IK table");
}

#[test]
fn remote_section_steps_over_zenoh_beside_local_or_says_why_not() {
    let _turn = PROCESSES.lock().unwrap_or_else(|e| e.into_inner());
    let (results, out) = bench("remote");
    let remote = &results["remote"];
    let rows = list(remote, "rows");
    match remote["skipped"].as_str() {
        // A build without the feature `zenoh`; the test command builds with it.
        Some(why) => {
            assert!(rows.is_empty() && !why.is_empty(), "{why}");
            skip::skipped_outside_ci("the bench's remote section", why);
        }
        None => {
            let kinds: Vec<(String, String, String)> = rows
                .iter()
                .filter(|r| r["placement"] == "shared")
                .map(|r| {
                    let text = |k: &str| r[k].as_str().unwrap_or_default().to_string();
                    (text("transport"), text("pacing"), text("beside"))
                })
                .collect();
            let expected = [
                ("zenoh (loopback)", "back-to-back", "alone"),
                ("zenoh echo (loopback, no ikd)", "back-to-back", "alone"),
                ("iceoryx2 (local)", "back-to-back", "alone"),
                ("zenoh (loopback)", "flat out", "alone"),
                ("iceoryx2 (local)", "1000 Hz", "alone"),
                ("iceoryx2 (local)", "1000 Hz", "a remote client flat out"),
                ("zenoh (loopback, lowlatency)", "back-to-back", "alone"),
            ];
            let expected: Vec<(String, String, String)> = expected
                .iter()
                .map(|(a, b, c)| (a.to_string(), b.to_string(), c.to_string()))
                .collect();
            assert_eq!(kinds, expected);
            // Under real-time scheduling, where the machine allows it: the exposure pair again.
            let realtime: Vec<&str> = rows
                .iter()
                .filter(|r| r["placement"] == "rt-pinned")
                .map(|r| r["beside"].as_str().unwrap())
                .collect();
            assert!(
                realtime.is_empty() || realtime == ["alone", "a remote client flat out"],
                "{realtime:?}"
            );
            for r in rows {
                assert_eq!(r["errors"], 0, "{r}");
                let median = positive(&r["rtt"], "p50_ns");
                assert!(positive(&r["rtt"], "p99_ns") >= median, "{r}");
                // Zenoh's own echo solves nothing; every other row's steps are solved.
                match r["transport"].as_str().unwrap().starts_with("zenoh echo") {
                    true => assert_eq!(r["solve"]["count"], 0, "{r}"),
                    false => _ = positive(&r["solve"], "p50_ns"),
                }
                assert!(r["steps_per_s"].as_f64().unwrap() > 0.0, "{r}");
            }
            let md = std::fs::read_to_string(out.0.join("results.md")).unwrap();
            assert!(md.contains("Remote steps over Zenoh"), "no remote table");
        }
    }
}
